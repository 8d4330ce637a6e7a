"""The GateMate target (``tools/targets/gatemate.py``): no hard DSP (CC_MULT in CPEs, DSP
capacity 0, which the fit check reads as fabric multipliers), and one small unit through Yosys
and nextpnr-himbaechel-gatemate end to end (one seed, cold: about 20 s)."""

from cubispec.hw.cost import unit_fit
from cubispec.tools.targets import parse_target
from cubispec.tools.targets.gatemate import TARGET as GATEMATE

from tests.util import tiny_synth


def test_device_capacity_and_soft_multipliers():
    assert parse_target("gatemate-ccgm1a1") == (GATEMATE, "CCGM1A1")
    cap = GATEMATE.capacity["CCGM1A1"]
    assert (cap.lut, cap.ff, cap.dsp, cap.bram, cap.bram_bits) == (20480, 40960, 0, 32, 40960)
    assert GATEMATE.synth_commands("t") == ["synth_gatemate -luttree -nomx8 -top t"]
    assert GATEMATE.pnr_args("CCGM1A1", "FBGA324", ()) == ["--device", "CCGM1A1", "--vopt", "allow-unconstrained"]


def test_native_counts():
    rec = GATEMATE.normalise(GATEMATE.native_cells({"CC_L2T4": 3, "CC_LUT2": 2, "CC_ADDF": 4, "CC_DFF": 5,
                                                    "CC_MULT": 2, "CC_BRAM_20K": 3, "CC_IBUF": 1}))
    assert (rec["lut"], rec["carry"], rec["ff"], rec["dsp"], rec["bram"]) == (5, 4, 5, 2, 2)


def test_a_small_unit_places_routes_and_times(tmp_path):
    out, unit = tiny_synth("gatemate-CCGM1A1", tmp_path)
    u = out["unit"]
    r = u.resources
    assert u.target == "gatemate-CCGM1A1" and u.timed
    # the real products become CC_MULT; a wide unit is not refused for DSPs (the device has none)
    assert 1 <= r["native"]["mult"] <= len(unit.multipliers)
    assert 0 < r["ff"] <= unit.register_bits + 8
    assert 5 < u.fmax_mhz < 300 and u.critical_path["segments"]
    assert u.utilization["CPE_FF"]["available"] == GATEMATE.capacity["CCGM1A1"].ff


def test_fabric_multipliers_are_no_dsp_misfit():
    from dataclasses import replace
    from cubispec.hw.cost import plan_scene
    from cubispec.model.scene import load_scene
    from tests.util import ROOT
    s = load_scene(ROOT / "scenes/default.toml")
    p = plan_scene(replace(s, hardware={**s.hardware, "target": "gatemate-CCGM1A1", "dsp": "inferred"}))
    assert unit_fit(p.unit) is None
