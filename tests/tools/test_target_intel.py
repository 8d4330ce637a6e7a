"""The Intel estimate target (``tools/targets/intel.py``): Cyclone V through ``synth_intel_alm``
alone (no open place and route), one small unit synthesised (cold: seconds)."""

from cubispec.tools.targets import parse_target
from cubispec.tools.targets.intel import TARGET as INTEL

from tests.tools._estimate_check import check_estimate
from tests.util import tiny_synth


def test_device_and_synthesis():
    assert parse_target("intel-5ceba4") == (INTEL, "5CEBA4")
    # synth_intel_alm has no -json: the netlist is written by a command of its own
    assert INTEL.synth_commands("t", "n.json") == ["synth_intel_alm -family cyclonev -top t", "write_json n.json"]
    c = INTEL.capacity["5CEBA4"]
    assert (c.lut, c.ff, c.dsp, c.bram) == (2 * 18480, 4 * 18480, 2 * 66, 308)
    rec = INTEL.normalise(INTEL.native_cells({"MISTRAL_MUL18X18": 1, "MISTRAL_MUL9X9": 2, "MISTRAL_MUL27X27": 1,
                                              "MISTRAL_ALUT4": 3, "MISTRAL_ALUT_ARITH": 2, "MISTRAL_FF": 6}))
    # 18 x 18 halves of a block: one, two 9 x 9 (two thirds of a block, rounded up to two halves), a 27 x 27 (two)
    assert (rec["dsp"], rec["lut"], rec["carry"], rec["ff"]) == (1 + 2 + 2, 3, 2, 6)


def test_a_small_unit_is_synthesised_only(tmp_path):
    out, unit = tiny_synth("intel-5CEBA4", tmp_path, baseline=True)
    check_estimate(out, unit, "intel-5CEBA4")
    # every Cyclone V cell it keeps (the IO buffers' too) has a Yosys model: proven on every code
    rec = out["netlist"]
    assert rec["proven"] is True and rec["mismatches"] == 0 and rec["vectors"] == rec["expected_vectors"] > 0, rec
    assert any(m["file"] == "misc_sim.v" for m in rec["models"])
