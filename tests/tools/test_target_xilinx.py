"""The Xilinx estimate target (``tools/targets/xilinx.py``): xc7 and xcup through
``synth_xilinx`` alone (no open place and route), the bare multiplier synthesised."""

import json

from cubispec.tools.targets import parse_target
from cubispec.tools.targets.xilinx import TARGET as XILINX

from cubispec.tools.targets.flow import bare_multiplier_verilog
from cubispec.tools.yowasp import YOSYS, run_tool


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


def test_the_bare_multiplier_maps_to_one_dsp48e1(tmp_path):
    """The family's own baseline through its synthesis commands, one Yosys run (synth_xilinx is the
    slowest Yosys flow here: the flow's two runs of a tiny unit and its baseline took about 110 s on
    two busy cores), counted by the target's parser. The estimate path of the flow is the same for
    every estimate family: tests/tools/test_target_gowin.py and test_target_intel.py run it."""
    (tmp_path / "bare.v").write_text(bare_multiplier_verilog(XILINX.dsp.signed_limb_bits, "bare"))
    (tmp_path / "s.ys").write_text("\n".join(["read_verilog -sv bare.v", *XILINX.synth_commands("bare"),
                                              "tee -q -o stat.json stat -json"]) + "\n")
    run_tool(YOSYS, ["-q", "-s", "s.ys"], tmp_path, "yosys.out")
    cells = json.loads((tmp_path / "stat.json").read_text())["modules"]["\\bare"]["num_cells_by_type"]
    rec = XILINX.normalise(XILINX.native_cells(cells))
    # one signed 18 x 18 product in one DSP48E1 (25 x 18), its registers in the slice or in FDREs, no LUT
    assert rec["dsp"] == rec["native"]["dsp"] == 1 and rec["lut"] == 0 and rec["ff"] <= 72
