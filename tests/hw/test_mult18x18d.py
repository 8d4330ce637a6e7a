# amaranth: UnusedElaboratable=no
"""The ECP5 MULT18X18D limb products (``tools/targets/ecp5.py``, ``hw/vendor.py``, ``dsp = "ecp5"``).

The simulation model against Python integers (Icarus Verilog); the unit
written with the primitives against the golden model, in Amaranth's simulator
(the primitive's Amaranth behaviour) and through Verilator (the Verilog with
the model), under random stalls and resets; the proof failing when the
model's input registers are bypassed; and the Verilog's instances.
"""

import random
import re
import shutil
import subprocess

import pytest

from cubispec.hw.cost import unit_cost
from cubispec.hw.pipeline import pipeline
from cubispec.hw.unit import SpecularUnit
from cubispec.hw.verilog import emit, manifest, verilog_text
from cubispec.model.datapath import DatapathConfig
from cubispec.model.errors import ConfigError
from cubispec.model.unit import UnitSpec
from cubispec.sim.engines import simulate
from cubispec.tools.targets.ecp5 import TARGET as ECP5
from test_rtl import check_results, edge_codes, random_items, scene
from util import check_protocol, drive

#: The MULT18X18D option of the ECP5 target.
MULT = ECP5.vendor_dsp


def _spec(structure_name="direct", names=("n5", "n45", "n1000"), **kw):
    cfg, rom = scene(list(names), DatapathConfig(structure=structure_name))
    return UnitSpec(cfg, rom, 4, dsp="ecp5", **kw)


def test_the_model_multiplies_one_enabled_clock_later(tmp_path):
    """Random 18-bit operands and a random enable, each signedness of A and B:
    P is the product of the operands of the last enabled clock, two's
    complement where SIGNEDA / SIGNEDB is high, by Python's integers."""
    iverilog = shutil.which("iverilog")
    assert iverilog, "Icarus Verilog (iverilog) is not installed: `make test` installs Debian's iverilog"
    rnd = random.Random(11)
    steps = [(rnd.randrange(1 << 18), rnd.randrange(1 << 18), rnd.random() < 0.7) for _ in range(400)]
    steps[:4] = [((1 << 17), (1 << 17), True), ((1 << 18) - 1, (1 << 17) - 1, True), (0, (1 << 17), True),
                 ((1 << 18) - 1, (1 << 18) - 1, True)]
    kinds = [(0, 0), (0, 1), (1, 0), (1, 1)]
    a = ", ".join(f".A{i}(a[{i}])" for i in range(18))
    b = ", ".join(f".B{i}(b[{i}])" for i in range(18))
    c = ", ".join(f".C{i}(1'b0)" for i in range(18))
    units = "".join(
        f"  MULT18X18D #(.REG_INPUTA_CLK(\"CLK0\"), .REG_INPUTB_CLK(\"CLK0\")) u{k} ({a}, {b}, {c},\n    "
        + ", ".join(f".P{i}(p{k}[{i}])" for i in range(36))
        + f",\n    .SIGNEDA(1'b{sa}), .SIGNEDB(1'b{sb}), .SOURCEA(1'b0), .SOURCEB(1'b0), .CLK0(clk), .CLK1(1'b0),\n"
        "    .CLK2(1'b0), .CLK3(1'b0), .CE0(ce), .CE1(1'b0), .CE2(1'b0), .CE3(1'b0), .RST0(1'b0),\n"
        "    .RST1(1'b0), .RST2(1'b0), .RST3(1'b0));\n" for k, (sa, sb) in enumerate(kinds))
    lines = [f"    a = 18'd{x}; b = 18'd{y}; ce = {int(e)}; #1 clk = 1; #1 clk = 0; "
             f"#1 $display(\"%0d %0d %0d %0d\", p0, p1, p2, p3);" for x, y, e in steps]
    (tmp_path / "tb.v").write_text(
        "module tb;\n  reg clk = 0, ce = 0; reg [17:0] a, b; wire [35:0] p0, p1, p2, p3;\n" + units
        + "  initial begin\n" + "\n".join(lines) + "\n  end\nendmodule\n")
    (tmp_path / "model.v").write_text(MULT.sim_model)
    subprocess.run([iverilog, "-g2012", "-o", "tb", "tb.v", "model.v"], cwd=tmp_path, check=True)
    out = subprocess.run(["vvp", "-n", "tb"], cwd=tmp_path, check=True, capture_output=True, text=True).stdout
    got = [[int(v) for v in line.split()] for line in out.splitlines()]

    def value(v, signed_):
        return v - (1 << 18) if signed_ and v >> 17 else v
    held, checked = None, 0
    assert len(got) == len(steps)
    for (x, y, e), row in zip(steps, got):
        if e:
            held = (x, y)
        if held is None:
            continue
        want = [(value(held[0], sa) * value(held[1], sb)) % (1 << 36) for sa, sb in kinds]
        assert row == want, (held, row, want)
        checked += 1
    assert checked == len(steps)
    # the signed corner: -2^17 squared, and an unsigned 18-bit square
    assert got[0][3] == 1 << 34 and got[3][0] == ((1 << 18) - 1) ** 2


@pytest.mark.parametrize("structure_name", ["direct", "horner", "shifted"])
def test_amaranth_behaviour_random_stalls_and_resets(structure_name):
    """The unit with the primitives' Amaranth behaviour: golden under random
    valid, back-pressure and resets; its 18-bit limbs never make it deeper
    than the inferred unit."""
    spec = _spec(structure_name, user_bits=3)
    unit = SpecularUnit(spec)
    assert unit.latency <= pipeline(spec.replace(dsp="inferred")).latency
    items = edge_codes(spec.cfg, spec.rom) + random_items(spec.cfg, spec.rom, 250, seed=8)
    trace = drive(unit, items, p_valid=0.8, p_ready=0.6, resets=[(60, 2)], seed=41)
    check_protocol(unit, trace)
    check_results(unit, items, trace)
    assert any(not c[4] and c[3] for c in trace.cycles)   # the output really stalled


def test_the_verilog_instantiates_one_registered_primitive_per_dsp():
    spec = _spec()
    text = verilog_text(spec)
    instances = re.findall(r"MULT18X18D #\((.*?)\)\s*(\w+)\s*\(", text, re.S)
    assert len(instances) == unit_cost(spec)["dsp18"] > 0
    for params, _ in instances:
        assert '.REG_INPUTA_CLK("CLK0")' in params and '.REG_INPUTB_CLK("CLK0")' in params
    assert "MULT18X18D" not in verilog_text(spec.replace(dsp="inferred"))
    assert "module MULT18X18D" not in text                # the vendor's cell, not the model, is synthesised
    # The operand registers moved into the DSPs: two per instance, out of the fabric count.
    st, st_inf = pipeline(spec), pipeline(spec.replace(dsp="inferred"))
    inside = [w for s in st.stages for _, w in s.inside]
    assert len(inside) == 2 * len(instances) and set(inside) == {MULT.operand_bits}
    assert st.register_bits < st_inf.register_bits and st.latency <= st_inf.latency


def test_emit_writes_the_model_beside_the_unit(tmp_path):
    spec = _spec()
    man = emit(spec, tmp_path / "out", extra={})
    assert man["dsp"] == "ecp5" and man["simulation_models"] == [MULT.sim_model_file]
    assert (tmp_path / "out" / MULT.sim_model_file).read_text() == MULT.sim_model
    assert MULT.sim_model_file in man["written"]
    assert manifest(spec.replace(dsp="inferred"))["simulation_models"] == []


def test_verilator_proof_with_the_model(tmp_path):
    """Every code of every material through the primitives' Verilog and the
    model, with back-pressure, input gaps and resets in mid-stream."""
    spec = _spec("shifted", names=("n5", "n1000"))
    res = simulate(spec, engine="verilator", exhaustive=True, valid_prob=0.8, reset_at=(300, 5000),
                   workers=1, cache_dir=tmp_path)
    assert res.passed and res.mismatches == 0 and res.vectors == res.total == 2 * (spec.cfg.x.max_code + 1)


def test_the_proof_fails_when_the_models_registers_are_bypassed(tmp_path, monkeypatch):
    """A model without input registers (a product one clock early) must fail
    the proof: the simulation uses the model, and the model matters."""
    broken = MULT.sim_model.replace('REG_INPUTA_CLK == "CLK0" ?', '1\'b0 ?')
    assert broken != MULT.sim_model
    monkeypatch.setattr(MULT, "sim_model", broken)
    spec = _spec("direct", names=("n5", "n45"))
    res = simulate(spec, engine="verilator", exhaustive=True, workers=1, cache_dir=tmp_path)
    assert not res.passed and res.mismatches > 0


@pytest.mark.parametrize("depth", [0, 1, 3])
def test_the_primitives_need_the_timed_schedule(depth):
    cfg, rom = scene(["n5"])
    with pytest.raises(ValueError, match=r"dsp = 'ecp5' needs the timed schedule") as e:
        UnitSpec(cfg, rom, depth, dsp="ecp5")
    assert not isinstance(e.value, ConfigError)     # a caller's bug: scenes and flags are checked before
    assert UnitSpec(cfg, rom, 4, dsp="ecp5").at_depth(depth).dsp == "inferred"


def test_bad_dsp_is_refused():
    """The model checks that ``dsp`` is a name; which families have a primitive
    is the target registry's to say, when the unit is built: a unit that
    reaches the hardware with another is a bug of cubispec (scenes are checked
    when planned: tests/cli/test_integration.py)."""
    cfg, rom = scene(["n5"])
    spec = UnitSpec(cfg, rom, 4, dsp="xilinx")
    for build in (pipeline, verilog_text, SpecularUnit):
        with pytest.raises(ValueError, match=r"dsp must be one of 'inferred', 'ecp5', 'ice40', 'nexus', not 'xilinx'") as e:
            build(spec)
        assert not isinstance(e.value, ConfigError)
    for bad in ("no such", "ECP5", "", 5):
        with pytest.raises(ValueError, match=r"dsp must be 'inferred' or the name of an FPGA family, not ") as e:
            UnitSpec(cfg, rom, 4, dsp=bad)
        assert not isinstance(e.value, ConfigError)
