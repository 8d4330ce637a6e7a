"""The Xilinx estimate target (``tools/targets/xilinx.py``): xc7 and xcup through
``synth_xilinx`` alone (no open place and route), the bare multiplier synthesised."""

from cubispec.tools.targets import parse_target
from cubispec.tools.targets.xilinx import TARGET as XILINX

from cubispec.tools.targets import ESTIMATE
from cubispec.tools.targets.flow import synthesize_baseline


def test_devices_and_synthesis():
    assert parse_target("xilinx-xc7a35t") == (XILINX, "xc7a35t")
    assert XILINX.synth_commands("t", device="xc7a35t") == ["synth_xilinx -family xc7 -top t"]
    assert XILINX.synth_commands("t", device="xczu3eg") == ["synth_xilinx -family xcup -top t"]
    c = XILINX.capacity["xc7a35t"]
    assert (c.lut, c.ff, c.dsp, c.bram) == (20800, 41600, 90, 50)
    assert XILINX.dsp.a_bits == 25 and XILINX.dsp.b_bits == 18 and XILINX.dsp.signed
    rec = XILINX.normalise(XILINX.native_cells({"LUT6": 2, "LUT2": 3, "CARRY4": 1, "FDRE": 4, "DSP48E1": 2,
                                                "RAMB18E1": 3, "RAMB36E1": 1}))
    assert (rec["lut"], rec["carry"], rec["ff"], rec["dsp"], rec["bram"]) == (5, 1, 4, 2, 3)


def test_the_bare_multiplier_is_synthesised_only(tmp_path):
    """The family's own baseline, not a whole unit: synth_xilinx is the slowest Yosys flow here
    (a tiny unit and its baseline took about 110 s on two busy cores; the bare multiplier alone
    is a quarter of it), and it shows the DSP48E1 mapping and the estimate's result alike."""
    b = synthesize_baseline(target="xilinx-xc7a35t", cache_dir=tmp_path)
    assert b.target == "xilinx-xc7a35t" and not b.timed and b.estimate == ESTIMATE and b.fmax_mhz is None
    assert b.seeds == () and b.critical_path is None and b.as_dict()["fmax_mhz"] is None
    # one signed 18 x 18 product in one DSP48E1 (25 x 18); Yosys packs its registers there or in FDREs
    assert b.resources["dsp"] == b.resources["native"]["dsp"] == 1 and b.resources["lut"] == 0
