"""cubispec's block RAM models (``tools/targets/_ecp5_dp16kd.py``,
``tools/targets/_nexus_pdp16k.py``) read back what Yosys maps into the block:
ROMs of random words, 9 to 36 bits wide, synthesised with ``synth_ecp5`` and
``synth_nexus``, every word read through the netlist proof's own model files
(``sim.netlist.target_models``) in Verilator and compared with the words
written; a copy of each model with two bytes of a word swapped must fail the
same check, and a width the models do not cover (4 bits) must stop the
simulation, never pass. And the netlist of a segmented unit whose table
Yosys puts in block RAM is proven with them on both families."""

import random
import re
import subprocess

import pytest

from cubispec.analysis.netlist import netlist_proof
from cubispec.model.scene import load_scene, plan
from cubispec.sim.netlist import models_text, target_models, unmodelled_cells
from cubispec.sim.toolchain import verilator_bin, verilator_env
from cubispec.tools.targets.ecp5 import TARGET as ECP5
from cubispec.tools.targets.ice40 import TARGET as ICE40
from cubispec.tools.targets.nexus import TARGET as NEXUS
from cubispec.tools.yowasp import YOSYS, run_tool
from tests.util import TB_MAIN

# (width, depth): one block at 36, 18 and 9 bits, and two blocks of a 20-bit table.
SHAPES = ((36, 512), (18, 1024), (9, 2048), (20, 1000))
CELL = {"ecp5": "DP16KD", "nexus": "PDPSC16K"}
# One pair of a word's bytes (or halves) swapped: what a check that passes it does not check.
SWAPS = {"ecp5": ("slots[{adb[13:5], 1'b1}], slots[{adb[13:5], 1'b0}]",
                  "slots[{adb[13:5], 1'b0}], slots[{adb[13:5], 1'b1}]"),
         "nexus": ("bytes[first + 1], bytes[first]}", "bytes[first], bytes[first + 1]}")}


def _roms(shapes, seed):
    """The Verilog of module ``roms`` (one synchronous ROM of random words per
    shape, all addressed by ``a``) and the words of each."""
    rnd = random.Random(seed)
    words = [[rnd.getrandbits(w) for _ in range(d)] for w, d in shapes]
    ports = ", ".join(f"output reg [{w - 1}:0] d{k}" for k, (w, _) in enumerate(shapes))
    body = []
    for k, ((w, d), ws) in enumerate(zip(shapes, words)):
        bits = (d - 1).bit_length()
        body += [f"  reg [{w - 1}:0] m{k} [0:{d - 1}];", "  initial begin"]
        body += [f"    m{k}[{i}] = {w}'h{v:x};" for i, v in enumerate(ws)]
        body += ["  end", f"  always @(posedge clk) d{k} <= m{k}[a[{bits - 1}:0]];"]
    return f"module roms(input clk, input [11:0] a, {ports});\n" + "\n".join(body) + "\nendmodule\n", words


def _synthesise(tmp_path, fpga, shapes, seed=1):
    """``(words written, netlist)`` of :func:`_roms` through the target's synthesis commands."""
    text, words = _roms(shapes, seed)
    (tmp_path / "roms.v").write_text(text)
    script = ["read_verilog roms.v", *fpga.synth_commands("roms"), "write_verilog -noattr net.v"]
    (tmp_path / "roms.ys").write_text("\n".join(script) + "\n")
    run_tool(YOSYS, ["-q", "-s", "roms.ys"], tmp_path, "yosys.out", "yosys.log")
    return words, (tmp_path / "net.v").read_text()


def _read_back(work, fpga, shapes, netlist):
    """``({a: outputs at address a}, the run)``: the netlist of ``shapes``'
    ROMs read at every address in Verilator, with the netlist proof's models."""
    work.mkdir(exist_ok=True)
    (work / "net.v").write_text(netlist)
    models = [str(p) for p, _ in target_models(fpga, netlist, work)]
    assert unmodelled_cells(netlist, models_text(models)) == []
    last = max(d for _, d in shapes)
    outs = ", ".join(f"d{k}" for k in range(len(shapes)))
    wires = "\n".join(f"  wire [{w - 1}:0] d{k};" for k, (w, _) in enumerate(shapes))
    (work / "tb.sv").write_text(
        f"module tb(input clk);\n  reg [11:0] a = 0;\n{wires}\n"
        f"  roms u(.clk(clk), .a(a), {', '.join(f'.d{k}(d{k})' for k in range(len(shapes)))});\n"
        f"  always @(posedge clk) begin\n    $display(\"%0d{' %0d' * len(shapes)}\", a, {outs});\n"
        f"    if (a == {last}) $finish;\n    a <= a + 1;\n  end\nendmodule\n")
    (work / "main.cpp").write_text(TB_MAIN)
    build = subprocess.run([verilator_bin(), "--cc", "--exe", "--build", "-j", "1", "--output-split", "0",
                            "-Wno-fatal", "-Wno-lint", "-Wno-style", "--top-module", "tb", *models, "net.v",
                            "tb.sv", "main.cpp", "-o", "tb"], cwd=work, env=verilator_env(),
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-3000:]
    run = subprocess.run([str(work / "obj_dir" / "tb")], cwd=work, capture_output=True, text=True)
    # The outputs shown at address a are the words of a - 1: the ROMs are read one edge before.
    rows = {int(r[0]) - 1: [int(v) for v in r[1:]] for r in (line.split() for line in run.stdout.splitlines())
            if r and r[0].isdigit() and int(r[0]) > 0}
    return rows, run


def _all_read(rows, words):
    return all([rows.get(a, [None] * len(words))[k] for a in range(len(ws))] == ws for k, ws in enumerate(words))


@pytest.mark.parametrize("fpga", [ECP5, NEXUS], ids=lambda f: f.family)
def test_every_word_of_each_width_reads_back_and_a_swapped_model_does_not(tmp_path, monkeypatch, fpga):
    words, netlist = _synthesise(tmp_path, fpga, SHAPES)
    name = CELL[fpga.family]
    assert len(re.findall(rf"^\s*{name} #\(", netlist, re.M)) == 5        # each table in block RAM
    rows, _ = _read_back(tmp_path / "model", fpga, SHAPES, netlist)
    for k, ((_, d), ws) in enumerate(zip(SHAPES, words)):
        assert [rows[a][k] for a in range(d)] == ws, (k, SHAPES[k])
    old, new = SWAPS[fpga.family]
    assert old in fpga.cell_additions[name]
    monkeypatch.setattr(type(fpga), "cell_additions", {name: fpga.cell_additions[name].replace(old, new)})
    rows, _ = _read_back(tmp_path / "swapped", fpga, SHAPES, netlist)
    assert not _all_read(rows, words)


@pytest.mark.parametrize("fpga", [ECP5, NEXUS], ids=lambda f: f.family)
def test_a_width_the_model_does_not_cover_stops_the_simulation(tmp_path, fpga):
    shapes = ((4, 2048),)
    _, netlist = _synthesise(tmp_path, fpga, shapes)
    assert re.search(rf"^\s*{CELL[fpga.family]} #\(", netlist, re.M)
    rows, run = _read_back(tmp_path / "model", fpga, shapes, netlist)
    assert run.returncode != 0 and "cubispec's" in run.stdout + run.stderr and not rows


# Four materials of 64 segments: a table of 256 words, 10,552 bits, that Yosys puts in block RAM.
SEGMENTED = """
[datapath]
structure = "segmented"
segments = 64
input_bits = 10
output_bits = 8
coef_frac = 12
product_frac = 12
x2_frac = 6
[hardware]
multiplier_stages = 4
""" + "".join(f'[[material]]\nname = "m{n}"\nn = {n}\n' for n in (5, 20, 45, 60))


@pytest.mark.parametrize("target", ["ecp5-25k", "nexus-LIFCL-40"])
def test_a_segmented_unit_with_its_table_in_block_ram_is_proven(tmp_path, target):
    (tmp_path / "segmented.toml").write_text(SEGMENTED)
    spec = plan(load_scene(tmp_path / "segmented.toml")).unit.replace(target=target)
    record = netlist_proof(spec, target=target, cache_dir=tmp_path)
    name = CELL[target.split("-")[0]]
    assert record["proven"] is True and record["vectors"] == 4 * 1024 and record["mismatches"] == 0
    assert any(f"cubispec's {name}" in m["source"] for m in record["models"])


# 12 bits in a 16-bit-wide block, and 57 in four: the words that do not fill their blocks.
ICE40_SHAPES = ((12, 256), (57, 256), (16, 256))


def test_ice40_tables_that_do_not_fill_their_blocks_read_back(tmp_path):
    # Yosys' own SB_RAM40_4K model; without the flow's setundef step (docs/bugs/yosys-ice40-bram/)
    # the first two read back wrong (5 of 256 and 36 of 256 words right).
    words, netlist = _synthesise(tmp_path, ICE40, ICE40_SHAPES)
    assert re.search(r"\.READ_MODE\(2'h0\)", netlist) and "'bx" not in netlist
    rows, _ = _read_back(tmp_path / "model", ICE40, ICE40_SHAPES, netlist)
    for k, ((_, d), ws) in enumerate(zip(ICE40_SHAPES, words)):
        assert [rows[a][k] for a in range(d)] == ws, ICE40_SHAPES[k]
