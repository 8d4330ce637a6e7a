"""The Nexus target (``tools/targets/nexus.py``): the PDC with the clock on a PCLK pin, the
synthesis whose carry chains nextpnr takes (Yosys issue 4081), the counts in 18 x 18 blocks, and
one small unit through Yosys and nextpnr-nexus end to end, its netlist proven (one seed, cold:
about 20 s)."""

import json
import re

import pytest

from cubispec.model.errors import ConfigError
from cubispec.tools.targets import parse_target
from cubispec.tools.targets.nexus import CLOCK_PIN, DOUT_PINS, TARGET as NEXUS

from cubispec.tools.yowasp import YOSYS, run_tool
from tests.util import tiny_synth


def test_device_and_capacity():
    assert parse_target("nexus-lifcl-40") == (NEXUS, "LIFCL-40")
    assert parse_target("nexus-LFD2NX-40") == (NEXUS, "LFD2NX-40") and NEXUS.default_package_of("LFD2NX-40") == "BG256"
    assert NEXUS.pnr_args("LFD2NX-40", "BG256", ("c.pdc",)) == ["--device", "LFD2NX-40-9BG256C", "--router", "router1",
                                                          "--pdc", "c.pdc"]
    assert "{F4} [get_ports clk]" in NEXUS.constraints("LFD2NX-40", "BG256", 3)["cons.pdc"]
    cap = NEXUS.capacity["LIFCL-40"]
    # nextpnr-nexus' utilization: OXIDE_COMB / OXIDE_FF 32256, MULT18_CORE 56, OXIDE_EBR 84
    assert (cap.lut, cap.ff, cap.dsp, cap.bram) == (32256, 32256, 56, 84)
    assert NEXUS.dsp.a_bits == NEXUS.dsp.b_bits == 18 and NEXUS.dsp.signed


ADDER = "module a(input clk, input [15:0] x, y, output reg [16:0] s);\n  always @(posedge clk) s <= x + y;\nendmodule\n"


def _carry_ins(commands, work):
    """What drives the CIN of each CCU2 after ``commands`` on :data:`ADDER`: the driving cell's type,
    or ``None`` for a CIN left unconnected."""
    (work / "a.v").write_text(ADDER)
    (work / "s.ys").write_text("\n".join(["read_verilog a.v", *commands, "write_json n.json"]) + "\n")
    run_tool(YOSYS, ["-q", "-s", "s.ys"], work, "yosys.out")
    cells = json.loads((work / "n.json").read_text())["modules"]["a"]["cells"].values()
    outputs = {"COUT", "Z", "Q", "F0", "F1", "S0", "S1"}
    driver = {b: c["type"] for c in cells for p, bits in c["connections"].items() if p in outputs for b in bits}
    return [driver[c["connections"]["CIN"][0]] if "CIN" in c["connections"] else None
            for c in cells if c["type"] == "CCU2"]


def test_no_carry_chain_starts_from_a_constant_cell(tmp_path):
    """nextpnr-nexus refuses a CCU2 whose CIN another cell than a CCU2 drives;
    synth_nexus (its abc9) ties a first CIN to VLO, the target's commands leave it unconnected."""
    tied = _carry_ins(["synth_nexus -top a"], tmp_path)
    assert "VLO" in tied                                     # the bug, as Yosys 0.71 has it
    ours = _carry_ins(NEXUS.synth_commands("a"), tmp_path)
    assert len(ours) == len(tied) > 0 and set(ours) <= {"CCU2", None}
    assert "-noccu2" not in " ".join(NEXUS.synth_commands("a")) and "abc -lut 4" in NEXUS.synth_commands("a")
    assert "4081" in NEXUS.note and "router1" in NEXUS.note


def test_the_pdc_puts_the_clock_on_pclk_and_every_pin_once():
    files = NEXUS.constraints("LIFCL-40", "BG400", 9)
    (name, text), = files.items()
    sites = re.findall(r"^ldc_set_location -site \{(\w+)\} \[get_ports \{?([\w\[\]]+)\}?\]$", text, re.M)
    assert len(sites) == 2 + 9 and dict((p, s) for s, p in sites)["clk"] == CLOCK_PIN == "E12"
    assert len({s for s, _ in sites}) == len(sites)
    assert [p for _, p in sites[2:]] == [f"dout[{i}]" for i in range(9)]
    assert NEXUS.pnr_args("LIFCL-40", "BG400", (name,)) == ["--device", "LIFCL-40-9BG400C", "--router", "router1",
                                                           "--pdc", name]
    with pytest.raises(ConfigError, match=f"needs {len(DOUT_PINS) + 1} output pins"):
        NEXUS.constraints("LIFCL-40", "BG400", len(DOUT_PINS) + 1)


def test_blocks_are_counted_in_18x18():
    native = NEXUS.native_cells({"MULT18X18": 2, "MULT9X9": 3, "LUT4": 5, "WIDEFN9": 1, "FD1P3IX": 4,
                                 "FD1P3DX": 1, "IB": 3})
    rec = NEXUS.normalise(native)
    assert (rec["dsp"], rec["lut"], rec["ff"], rec["carry"]) == (2 + 2, 5 + 2, 5, 0)


@pytest.mark.parametrize("cell, kind", [("u.p_MULT18X18_Z/MULT9_CORE_x0_z2", "MULT18X18"),
                                        ("u.p_MULT18X18_Z/REG18_CORE_x2_z1", "MULT18X18"),
                                        ("u.x_MULT18X18_A_LUT4_Z", "LUT4")])
def test_cell_kinds(cell, kind):
    step = {"type": "logic", "from": {"cell": cell, "port": "A0"}, "to": {"cell": cell, "port": "Z"}}
    assert NEXUS.cell_kind(step) == kind


def test_a_small_unit_places_routes_and_times(tmp_path):
    out, unit = tiny_synth("nexus-LIFCL-40", tmp_path)
    u = out["unit"]
    r = u.resources
    assert u.target == "nexus-LIFCL-40" and u.timed
    assert r["carry"] > 0                       # its adders are CCU2 chains, which nextpnr placed
    assert 1 <= r["dsp"] <= len(unit.multipliers)
    assert 0 < r["ff"] <= unit.register_bits + 8
    assert 30 < u.fmax_mhz < 400 and u.critical_path["segments"]
    assert u.utilization["MULT18_CORE"]["available"] == NEXUS.capacity["LIFCL-40"].dsp
    # The netlist proven with cubispec's LUT4 in Yosys' library (tools/targets/_nexus_lut4.py).
    rec = out["netlist"]
    assert rec["proven"] is True and rec["mismatches"] == 0 and rec["vectors"] == rec["expected_vectors"] > 0
    assert any("with cubispec's LUT4" in m["source"] for m in rec["models"]), rec["models"]
