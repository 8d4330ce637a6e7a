"""The Gowin estimate target (``tools/targets/gowin.py``): synthesis alone (nextpnr-himbaechel-gowin
does not time the MULT18X18, so no Fmax), per-device Yosys families, one small unit synthesised
(cold: a few seconds)."""

from cubispec.tools.targets import parse_target
from cubispec.tools.targets.gowin import TARGET as GOWIN

from tests.tools._estimate_check import check_estimate
from tests.util import tiny_synth


def test_devices_and_synthesis():
    assert parse_target("gowin-gw1n-9c") == (GOWIN, "GW1N-9C") and parse_target("gowin-GW2A-18")[1] == "GW2A-18"
    assert not GOWIN.timed and GOWIN.pnr is None
    assert GOWIN.synth_commands("t", device="GW1N-9C") == ["synth_gowin -family gw1n -top t"]
    assert GOWIN.synth_commands("t", "n.json", device="GW2A-18") == ["synth_gowin -family gw2a -top t -json n.json"]
    assert (GOWIN.capacity["GW1N-9C"].lut, GOWIN.capacity["GW1N-9C"].dsp) == (8640, 20)
    assert (GOWIN.capacity["GW2A-18"].lut, GOWIN.capacity["GW2A-18"].dsp) == (20736, 48)


def test_a_small_unit_is_synthesised_only(tmp_path):
    out, unit = tiny_synth("gowin-GW1N-9C", tmp_path, baseline=True)
    r = check_estimate(out, unit, "gowin-GW1N-9C")
    assert r["native"]["mult18x18"] + r["native"]["mult9x9"] >= 1
    # Yosys ships only a blackbox of the Gowin multipliers: the record says so, and is no pass
    rec = out["netlist"]
    assert rec["proven"] is None and "no simulation model" in rec["reason"] and "MULT" in rec["reason"], rec
