"""The iCE40 target (``tools/targets/ice40.py``): its devices and packages, capacity, the
``-noflatten`` synthesis (with ``-dsp`` only where the device has SB_MAC16 blocks), and one
small unit through Yosys and nextpnr-ice40 end to end (one seed, cold: about 5 s)."""

import pytest

from cubispec.analysis.netlist import netlist_proof
from cubispec.hw.cost import plan_scene, unit_cost
from cubispec.hw.schedule import dsp_shape
from cubispec.hw.verilog import verilog_text
from cubispec.model.scene import parse_scene
from cubispec.tools.targets import flow, parse_target
from cubispec.tools.targets.flow import DeviceMisfit
from cubispec.tools.targets.ice40 import FABRIC_SHAPE, TARGET as ICE40

from tests.util import operand_registers, tiny_synth

#: Two materials at 14 bits: operands wider than a 12-bit limb, narrower than an SB_MAC16 port.
LIMB_SCENE = ('[datapath]\nstructure = "shifted"\ninput_bits = 14\noutput_bits = 10\n'
              '[hardware]\nmultiplier_stages = 4\n'
              '[[material]]\nname = "dull"\nn = 5\n[[material]]\nname = "shiny"\nn = 45\n')


def test_devices_packages_and_capacity():
    assert parse_target("ice40-up5k") == (ICE40, "up5k") and parse_target("iCE40-HX8K") == (ICE40, "hx8k")
    assert ICE40.default_package_of("up5k") == "sg48" and ICE40.default_package_of("hx8k") == "ct256"
    # The data sheets' counts, as nextpnr-ice40's utilization reports them (ICESTORM_LC, _DSP, _RAM).
    up5k, hx8k = ICE40.capacity["up5k"], ICE40.capacity["hx8k"]
    assert (up5k.lut, up5k.ff, up5k.dsp, up5k.bram, up5k.bram_bits) == (5280, 5280, 8, 30, 4096)
    assert (hx8k.lut, hx8k.dsp, hx8k.bram) == (7680, 0, 32)
    assert ICE40.dsp.a_bits == ICE40.dsp.b_bits == 16 and not ICE40.dsp.signed    # SB_MAC16: either signedness
    assert ICE40.timed and not ICE40.dsp_timed and ICE40.cell_models == ("ice40/cells_sim.v",)


def test_synthesis_keeps_the_hierarchy_and_maps_dsp_only_where_there_is_one():
    up5k = ICE40.synth_commands("t", netlist="n.json", device="up5k")
    hx8k = ICE40.synth_commands("t", device="hx8k")
    # The design's own SB_MAC16s under another type while synth_ice40 -dsp (ice40_dsp) runs.
    # synth_ice40 split around its map_ram step, the block RAM cells' undefined INIT bits set to 0
    # between memory_libmap and brams_map.v (docs/bugs/yosys-ice40-bram/).
    def ram(options):
        return [f"synth_ice40 {options} -run :map_ram",
                "memory_libmap -lib +/ice40/brams.txt -lib +/ice40/spram.txt -no-auto-huge",
                "setundef -zero -params t:$__ICE40_RAM4K_",
                "techmap -map +/ice40/brams_map.v -map +/ice40/spram_map.v", "ice40_braminit"]
    assert up5k == ["read_verilog -lib +/ice40/cells_sim.v", "hierarchy -top t",
                    "rename SB_MAC16 cubispec_SB_MAC16", "chtype -map SB_MAC16 cubispec_SB_MAC16",
                    *ram("-noflatten -dsp -top t"), "synth_ice40 -noflatten -dsp -top t -run map_ffram:",
                    "chtype -map cubispec_SB_MAC16 SB_MAC16", "delete cubispec_SB_MAC16", "write_json n.json"]
    assert hx8k == [*ram("-noflatten -top t"), "synth_ice40 -noflatten -top t -run map_ffram:"]
    assert ICE40.pnr_args("up5k", "sg48", ()) == ["--up5k", "--package", "sg48"]


def test_a_device_without_sb_mac16_builds_soft_12_bit_limbs_and_its_netlist_is_the_unit(tmp_path):
    up5k, hx8k = (plan_scene(parse_scene(LIMB_SCENE, "limbs.toml"), target=t).unit
                  for t in ("ice40-up5k", "ice40-hx8k"))
    assert dsp_shape(up5k) == ICE40.dsp and dsp_shape(hx8k) == FABRIC_SHAPE
    assert FABRIC_SHAPE.soft and FABRIC_SHAPE.a_bits == FABRIC_SHAPE.b_bits == 12
    # Both measured against the same bare 16 x 16 multiplier.
    assert FABRIC_SHAPE.baseline_bits == ICE40.dsp.baseline_bits == 16
    assert unit_cost(hx8k)["dsp18"] == 0 < unit_cost(up5k)["dsp18"]
    assert max(operand_registers(verilog_text(hx8k))) == 12 < max(operand_registers(verilog_text(up5k))) <= 16
    # Every code of both materials through Yosys' HX8K netlist, with its cell models.
    rec = netlist_proof(hx8k, target="ice40-hx8k", cache_dir=tmp_path, progress=lambda m: None)
    assert rec["proven"] is True and rec["vectors"] == 2 << 14


def test_native_counts_and_record():
    native = ICE40.native_cells({"SB_LUT4": 7, "SB_CARRY": 3, "SB_DFFE": 4, "SB_DFFESR": 2, "SB_MAC16": 1,
                                 "SB_RAM40_4K": 2, "SB_GB": 1})
    rec = ICE40.normalise(native)
    assert (rec["lut"], rec["carry"], rec["ff"], rec["dsp"], rec["bram"]) == (7, 3, 6, 1, 2)
    assert native["other"] == {"SB_GB": 1}


@pytest.mark.parametrize("step, kind", [
    ({"type": "logic", "from": {"cell": "x_SB_MAC16_O_DSP", "port": "A_3"}, "to": {"cell": "c", "port": "O_9"}},
     "SB_MAC16"),
    ({"type": "logic", "from": {"cell": "s_SB_LUT4_O_LC", "port": "CIN"}, "to": {"cell": "c", "port": "COUT"}},
     "SB_CARRY"),
    ({"type": "logic", "from": {"cell": "s_SB_LUT4_O_LC", "port": "I1"}, "to": {"cell": "c", "port": "O"}},
     "SB_LUT4"),
])
def test_cell_kinds(step, kind):
    assert ICE40.cell_kind(step) == kind


def test_a_small_unit_places_routes_and_times(tmp_path):
    out, unit = tiny_synth("ice40-up5k", tmp_path)
    u = out["unit"]
    r = u.resources
    assert u.target == "ice40-up5k" and u.package == "sg48" and u.timed and u.estimate is None
    # x*x and x2*x of the 8-bit input: at most one SB_MAC16 each, none in LUTs beyond the adders
    assert 1 <= r["dsp"] <= len(unit.multipliers) and r["native"]["mac16"] == r["dsp"]
    # SB_MAC16 may take pipeline registers into itself: fewer fabric flip-flops, never more than the pipeline
    assert 0 < r["ff"] <= unit.register_bits + 8 and r["lut"] > 0
    assert 10 < u.fmax_mhz < 300 and u.critical_path["segments"]
    assert u.utilization["ICESTORM_DSP"]["available"] == ICE40.capacity["up5k"].dsp
    assert u.utilization["ICESTORM_LC"]["available"] == ICE40.capacity["up5k"].lut


def test_the_up5k_fabric_is_far_below_its_bare_multiplier(tmp_path):
    """Why no UP5K unit nears 0.95 of its baseline: nextpnr-ice40 gives the
    SB_MAC16 no arc through the multiply, and even a registered 8-bit adder,
    the least a unit adds, is slower than half the bare multiplier."""
    adder = ("module add8(input wire clk, input wire [7:0] a, input wire [7:0] b, output reg [8:0] s);\n"
             "  reg [7:0] a_r, b_r;\n  always @(posedge clk) begin a_r <= a; b_r <= b; s <= a_r + b_r; end\n"
             "endmodule\n")
    opts = dict(target="ice40-up5k", seeds=(1,), cache_dir=tmp_path, progress=lambda m: None)
    add = flow.synthesize(adder, "add8", latency=2, **opts)
    bare = flow.synthesize_baseline(**opts)
    assert add.critical_path["carry_cells"] >= 7 and bare.resources["dsp"] == 1
    assert add.fmax_mhz < 0.6 * bare.fmax_mhz


def test_a_design_that_fills_the_device_in_placement_is_a_misfit(tmp_path):
    """8000 flip-flops and no LUT pass the fit check made after Yosys (LUTs
    only), but each takes one of the HX8K's 7680 logic cells: nextpnr's
    placer fails, and that is the user's misfit (exit 2), not a tool error."""
    v = ("module big(input clk, input din, output [1:0] dout);\n  reg [7999:0] s;\n"
         "  always @(posedge clk) s <= {s[7998:0], din};\n  assign dout = {s[7999], s[4000]};\nendmodule\n")
    with pytest.raises(DeviceMisfit) as e:
        flow.synthesize(v, "big", target="ice40-hx8k", seeds=(1,), cache_dir=tmp_path, progress=lambda m: None)
    assert str(e.value).startswith("big: nextpnr-ice40 placement needs ")
    assert "ICESTORM_LC cells" in e.value.misfit and "than ice40-hx8k has" in e.value.misfit


@pytest.mark.parametrize("line, misfit", [
    ("ERROR: Failed to expand region (0, 0) |_> (33, 33) of 7794 ICESTORM_LCs",
     "7794 ICESTORM_LC cells, more than ice40-hx8k has"),
    ("ERROR: Unable to place cell 'u.m', no BELs remaining to implement cell type 'ICESTORM_DSP'",
     "more ICESTORM_DSP cells than ice40-hx8k has"),
])
def test_the_placers_words_for_a_full_device(line, misfit):
    e = flow.SynthError("nextpnr-ice40 failed (exit status 125)", ["Info: placing", line])
    assert flow._pnr_misfit(e, ICE40, "hx8k") == (f"nextpnr-ice40 placement needs {misfit}; "
                                                  "try fewer materials or narrower widths")
    assert flow._pnr_misfit(flow.SynthError("nextpnr-ice40 failed", ["ERROR: Failed to route arc 0.0"]),
                            ICE40, "hx8k") is None
