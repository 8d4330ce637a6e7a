"""The netlist proof (sim/netlist.py, the proof's netlist hook, flow.unit_netlist): a real ECP5 netlist
of a small two-material unit passes, through ``cubispec sim --netlist`` under another top-module name
too; one planted fault each (a LUT's INIT, a carry-in tied to 1, two DSP operand bits swapped) fails
and names a vector; a netlist with other ports is refused in one line (exit 2)."""

import re

import pytest

from cubispec.hw.verilog import verilog_text
from cubispec.model.errors import ConfigError
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.netlist import (harness_design, models_text, netlist_modules, prove_netlist, target_models,
                                  unmodelled_cells)
from cubispec.tools.targets import TARGETS, flow
from cubispec.tools.targets.ecp5 import TARGET as ECP5
from cubispec.tools.targets.flow import parse_ports

from tests.util import run_main

# Two materials (so i_material is a port), eight input bits: 512 vectors.
SMALL = """
[datapath]
input_bits = 8
output_bits = 8
x2_frac = 8
x3_frac = 8
coef_frac = 6
product_frac = 8

[hardware]
multiplier_stages = 4
clock_mhz = 50
dsp = "ecp5"

[[material]]
name = "dull"
n = 5

[[material]]
name = "shiny"
n = 45
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    work = tmp_path_factory.mktemp("netlist")
    scene = work / "small.toml"
    scene.write_text(SMALL)
    p = plan(parse_scene(SMALL, str(scene)))
    text = verilog_text(p.unit)
    net = flow.unit_netlist(text, "specular", target="ecp5-25k", cache_dir=work / "synth")
    models = [m for m, _ in target_models(ECP5, net.read_text(), work)]
    return p, text, scene, net, models, work


def _prove(small, netlist_text, name):
    p, text, _, _, models, work = small
    path = work / f"{name}.v"
    path.write_text(netlist_text)
    sub = work / name
    sub.mkdir()
    res, _ = prove_netlist(p.unit, text, path, models, work=sub)
    return res


def _instances(text, cell):
    """``(start, end)`` of every instance of ``cell`` in a Yosys netlist (``CELL #( ... );``)."""
    return [(m.start(), text.index(");\n", m.end()) + 3) for m in re.finditer(rf"^\s*{cell} #\(", text, re.M)]


def test_the_real_netlist_is_the_unit(small):
    p, text, _, net, models, _ = small
    netlist = net.read_text()
    # It is a netlist of cells: no behavioural arithmetic left, the vendor multiplier kept.
    _, used = netlist_modules(netlist)
    assert {"LUT4", "CCU2C", "TRELLIS_FF", "MULT18X18D"} <= used["specular"]
    res = _prove(small, netlist, "real")
    assert res.passed and res.exhaustive
    assert res.vectors == res.total == 2 * 256 and res.mismatches == 0
    assert res.resets >= 1 and res.backpressure


def test_a_wrong_lut_init_fails_and_names_a_vector(small):
    netlist = small[3].read_text()
    # A LUT that computes an output bit of o_y: its INIT complemented.
    m = re.search(r"LUT4 #\(\n\s*\.INIT\(16'h([0-9a-f]{4})\)\n\s*\) o_y_\w*", netlist)
    assert m is not None
    wrong = f"{0xFFFF ^ int(m.group(1), 16):04x}"
    planted = netlist[:m.start(1)] + wrong + netlist[m.end(1):]
    res = _prove(small, planted, "lut")
    assert not res.passed and res.mismatches > 0
    fm = res.first_mismatch
    assert fm is not None and fm.expected != fm.got and 0 <= fm.material < 2


def test_a_carry_in_tied_to_one_fails(small):
    netlist = small[3].read_text()
    # The first carry cell whose CIN is a net (the carry of the cell below it): tied to 1 instead.
    m = re.search(r"\.CIN\(([A-Za-z_\\][^)]*)\)", netlist)
    assert m is not None
    planted = netlist[:m.start(1)] + "1'h1" + netlist[m.end(1):]
    res = _prove(small, planted, "carry")
    assert not res.passed and res.first_mismatch is not None


def test_two_swapped_dsp_operand_bits_fail(small):
    netlist = small[3].read_text()
    for lo, hi in _instances(netlist, "MULT18X18D"):
        inst = netlist[lo:hi]
        a = {int(k): v for k, v in re.findall(r"\.A(\d+)\(([^)]*)\)", inst)}
        if a[0] != a[1]:
            break
    else:
        pytest.fail("no MULT18X18D with two different operand bits A0, A1")
    swapped = inst.replace(f".A0({a[0]})", "\0").replace(f".A1({a[1]})", f".A1({a[0]})").replace("\0", f".A0({a[1]})")
    assert swapped != inst
    res = _prove(small, netlist[:lo] + swapped + netlist[hi:], "dsp")
    assert not res.passed and res.first_mismatch is not None


def test_sim_netlist_cli_proves_another_top_name_and_refuses_other_ports(small):
    p, text, scene, net, _, work = small
    renamed = re.sub(r"^module specular\(", "module vendor_top(", net.read_text(), flags=re.M)
    (work / "renamed.v").write_text(renamed)
    res = run_main(["sim", scene, "--netlist", work / "renamed.v", "--exhaustive", "--workers", "1"])
    assert res.escaped is None and res.returncode == 0, res.stderr
    assert "PASS" in res.stdout and "512 vectors" in res.stdout and "'vendor_top'" in res.stderr
    # Ports that are not the unit's: one line, exit 2, nothing simulated.
    other = re.sub(r"\bi_material\b", "i_mat", renamed)
    (work / "other.v").write_text(other)
    res = run_main(["sim", scene, "--netlist", work / "other.v", "--exhaustive"])
    assert res.escaped is None and res.returncode == 2
    lines = [line for line in res.stderr.strip().splitlines() if not line.startswith("[cubispec]")]
    assert len(lines) == 1 and "does not have the unit's ports" in lines[0] and "i_material" in lines[0]
    # --netlist is an exhaustive proof.
    res = run_main(["sim", scene, "--netlist", work / "renamed.v"])
    assert res.returncode == 2 and res.escaped is None


def test_harness_design_refusals(small, tmp_path):
    _, text, _, net, _, _ = small
    ports = parse_ports(text, "specular")
    with pytest.raises(ConfigError, match="no module"):
        harness_design("// nothing\n", ports, "", tmp_path)
    # A cell no model defines.
    with pytest.raises(ConfigError, match="no simulation model: LUT4"):
        harness_design(net.read_text(), ports, "module CCU2C(); endmodule\nmodule TRELLIS_FF(); endmodule\n"
                       "module MULT18X18D(); endmodule\nmodule PFUMX(); endmodule\nmodule L6MUX21(); endmodule\n",
                       tmp_path)


def test_a_blackbox_model_is_no_model(tmp_path):
    """ECP5's DP16KD is only a ``(* blackbox *)`` in Yosys' cells_sim.v: a
    netlist with a block RAM has no model of it (its outputs would read zero),
    while the cells the file does model count."""
    shipped = models_text([p for p, _ in target_models(ECP5, "", tmp_path)])
    netlist = ("module top(input a, output y, output z);\n  DP16KD ram (.CLKA(a), .DOA0(z));\n"
               "  LUT4 #(.INIT(16'h5555)) lut (.A(a), .B(1'b0), .C(1'b0), .D(1'b0), .Z(y));\nendmodule\n")
    assert unmodelled_cells(netlist, shipped) == ["DP16KD"]
    assert unmodelled_cells(netlist, shipped.replace("(* blackbox *)", "")) == []   # the attribute decides


def test_statements_are_not_cells():
    """Another tool's netlist may keep behaviour: ``if (``, ``for (``,
    ``case (`` and a task call are statements, not instances of cells named
    ``i``, ``fo`` or ``cas``; the one real cell (with its name glued to
    its ports, and one with parameters) is found."""
    netlist = ("module top(input clk, input [1:0] a, output reg [3:0] y);\n  integer i;\n"
               "  always @(posedge clk) begin\n    if (a[0]) y <= 0;\n    for (i = 0; i < 2; i = i + 1) y[i] <= a[i];\n"
               "    case (a)\n      2'd1: y <= 1;\n    endcase\n    casez (a)\n      2'b1?: y <= 2;\n    endcase\n"
               "  end\n  CELL u(.A(a[0]));\n  OTHER #(.W(2)) v (.A(a[1]));\nendmodule\n")
    assert netlist_modules(netlist)[1] == {"top": {"CELL", "OTHER"}}
    assert unmodelled_cells(netlist, "module OTHER(input A); endmodule\n") == ["CELL"]


@pytest.mark.parametrize("family, added", [("ecp5", True), ("nexus", False), ("ice40", False)])
def test_the_vendor_model_only_for_a_cell_yosys_does_not_simulate(family, added, tmp_path):
    """ECP5's MULT18X18D is only a blackbox in Yosys' library: cubispec's model
    simulates it. Nexus' MULT18X18 and iCE40's SB_MAC16 are modelled there, and
    Verilator keeps the first of two modules of one name: ours, after Yosys',
    would be listed as a model and never run."""
    fpga = TARGETS[family]
    name = fpga.vendor_dsp.name
    files = [p.name for p, _ in target_models(fpga, f"  {name} #(.X(1)) u (.A(a));\n", tmp_path)]
    assert (fpga.vendor_dsp.sim_model_file in files) == added
    assert fpga.vendor_dsp.sim_model_file not in [p.name for p, _ in target_models(fpga, "", tmp_path)]
    shipped = models_text([p for p, _ in target_models(fpga, f"  {name} u ();\n", tmp_path)])
    assert unmodelled_cells(f"module t();\n  {name} u ();\nendmodule\n", shipped) == []


@pytest.mark.parametrize("guarded", [True, False], ids=["as-synthesised", "without-the-guard"])
def test_ice40_vendor_mode_netlist_is_the_unit_only_with_the_guard(guarded, tmp_path, monkeypatch):
    # Yosys' ice40_dsp rewrites the registers of an SB_MAC16 the design
    # instantiates (docs/bugs/yosys-ice40-dsp/); ICE40.synth_commands hides
    # them from it. The proof must pass with the guard and fail without it.
    from cubispec.tools.targets.ice40 import ICE40, TARGET as ICE40_TARGET
    if not guarded:
        monkeypatch.setattr(ICE40, "synth_commands", lambda self, top, netlist=None, device=None:
                            [f"synth_ice40 -noflatten -dsp -top {top}"])
    text_scene = SMALL.replace('dsp = "ecp5"', 'dsp = "ice40"\ntarget = "ice40-up5k"')
    p = plan(parse_scene(text_scene, "small-ice40.toml"))
    text = verilog_text(p.unit)
    net = flow.unit_netlist(text, "specular", target="ice40-up5k", cache_dir=tmp_path / "synth")
    netlist = net.read_text()
    macs = [netlist[lo:hi] for lo, hi in _instances(netlist, "SB_MAC16")]
    assert macs
    models = [m for m, _ in target_models(ICE40_TARGET, netlist, tmp_path)]
    (tmp_path / "proof").mkdir()
    res, _ = prove_netlist(p.unit, text, net, models, work=tmp_path / "proof")
    assert res.exhaustive and res.vectors == res.total == 2 * 256
    if guarded:
        assert all(".A_REG(1'h1)" in m and ".B_REG(1'h1)" in m for m in macs)
        assert res.passed and res.mismatches == 0
    else:
        assert any(".A_REG(1'h0)" in m for m in macs)
        assert not res.passed and res.mismatches > 0
