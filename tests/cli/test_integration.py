"""The integration commands end to end: ``verilog`` with --name, --ports and
--testbench, ``generate`` without a scene file, every shipped scene, and a
description and help text for every subcommand and argument."""

import json
import shutil
import subprocess

import pytest
from amaranth.hdl import Fragment

from cubispec.cli.main import build_parser
from cubispec.hw.cost import plan_scene
from cubispec.hw.pipeline import pipeline
from cubispec.model.scene import load_scene, plan
from util import run_main

SMALL = """
[datapath]
input_bits = 9
output_bits = 8
[hardware]
multiplier_stages = 1
user_bits = 4
[[material]]
name = "a"
n = 5
[[material]]
name = "b"
n = 45
"""


def one_line_error(res):
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    return lines[0]


def icarus_passes(out, top_file, n):
    build = subprocess.run([shutil.which("iverilog"), "-g2012", "-o", "tb", "testbench.v", top_file], cwd=out,
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run(["vvp", "-n", "tb"], cwd=out, capture_output=True, text=True)
    assert run.returncode == 0 and f"PASS {n} vectors" in run.stdout, run.stdout + run.stderr


def test_verilog_name_ports_testbench(cli, tmp_path):
    scene = tmp_path / "small.toml"
    scene.write_text(SMALL)
    out = tmp_path / "rtl"
    res = cli("verilog", scene, "-o", out, "--name", "shade", "--ports", "axis", "--testbench")
    assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["shade.json", "shade.v", "shade.veo", "testbench.v", "vectors.hex"]
    data = json.loads((out / "shade.json").read_text())
    assert data["top"] == "shade" and data["port_style"] == "axis" and data["user_bits"] == 4
    assert "m_axis_tuser" in data["ports"] and "module shade(aclk, aresetn," in (out / "shade.v").read_text()
    icarus_passes(out, "shade.v", 2 * 512)
    # Writing again over its own output is allowed, with fewer files too.
    res = cli("verilog", scene, "-o", out, "--name", "shade")
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["shade.json", "shade.v"]


def test_generate_names_exponents_apart_in_the_seventh_digit(tmp_path):
    # Both were "n45", and the written scene refused its own duplicate name
    # (found by tests/cli/test_fuzz.py).
    out = tmp_path / "gen"
    res = run_main(["generate", "--n", "45", "--n", "45.0000001", "--n", "60.5", "--input-bits", "10", "-o", out])
    assert res.returncode == 0, res.stderr
    assert [m.name for m in load_scene(out / "scene.toml").materials] == ["n45", "n45_0000001", "n60_5"]


@pytest.mark.parametrize("args, needle", [
    (("--name", "module"), "--name: the module name must be a Verilog identifier"),
    (("--name", "3d"), "not '3d'"),
    (("--ports", "avalon"), "--ports: the port style must be one of native, axis, not 'avalon'"),
    (("--vectors", "10"), "--vectors needs --testbench"),
    (("--testbench", "--vectors", "0"), "--vectors must be an integer >= 1"),
    (("--clock", "-5"), "--clock must be a positive number"),
])
def test_verilog_bad_options(cli, root, tmp_path, args, needle):
    out = tmp_path / "rtl"
    line = one_line_error(cli("verilog", root / "scenes" / "default.toml", "-o", out, *args))
    assert needle in line, line
    assert not out.exists()


def test_verilog_with_ecp5_primitives_and_their_model(cli, tmp_path):
    """``dsp = "ecp5"``: the unit instantiates MULT18X18D, the model is
    written beside it, and the testbench passes in Icarus with the model
    (and not without it)."""
    scene = tmp_path / "ecp5.toml"
    scene.write_text(SMALL.replace("multiplier_stages = 1", 'multiplier_stages = 4\ndsp = "ecp5"'))
    out = tmp_path / "rtl"
    res = cli("verilog", scene, "-o", out, "--testbench")
    assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["MULT18X18D_sim.v", "specular.json", "specular.v", "specular.veo", "testbench.v",
                     "vectors.hex"]
    assert "iverilog -g2012 -o tb testbench.v specular.v MULT18X18D_sim.v" in (out / "testbench.v").read_text()
    assert "MULT18X18D #(" in (out / "specular.v").read_text()
    alone = subprocess.run([shutil.which("iverilog"), "-g2012", "-o", "tb", "testbench.v", "specular.v"], cwd=out,
                           capture_output=True, text=True)
    assert alone.returncode != 0 and "MULT18X18D" in alone.stdout + alone.stderr
    build = subprocess.run([shutil.which("iverilog"), "-g2012", "-o", "tb", "testbench.v", "specular.v",
                            "MULT18X18D_sim.v"], cwd=out, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    # Every *.v of the directory is a source: the instantiation template is not one of them (issue 25).
    every = sorted(p.name for p in out.glob("*.v"))
    assert "specular.veo" not in every and len(every) == 3
    build = subprocess.run([shutil.which("iverilog"), "-g2012", "-o", "tb", *every], cwd=out, capture_output=True,
                           text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run(["vvp", "-n", "tb"], cwd=out, capture_output=True, text=True)
    assert run.returncode == 0 and "PASS 1024 vectors" in run.stdout, run.stdout + run.stderr


@pytest.mark.parametrize("hardware, needle", [
    ('multiplier_stages = 2\ndsp = "ecp5"', "hardware.dsp: 'ecp5' needs multiplier_stages = 4"),
    ('dsp = "xilinx"', "hardware.dsp: must be one of 'inferred', 'ecp5', not 'xilinx'"),
])
def test_a_bad_dsp_is_one_line(cli, tmp_path, hardware, needle):
    scene = tmp_path / "bad.toml"
    scene.write_text(SMALL.replace("multiplier_stages = 1", hardware))
    out = tmp_path / "rtl"
    line = one_line_error(cli("verilog", scene, "-o", out))
    assert needle in line, line
    assert not out.exists()


def test_testbench_too_large_for_every_code(cli, tmp_path):
    """24 input bits: every code is 16 M vectors, more than a testbench holds;
    one line that names --vectors, nothing written; with --vectors it works."""
    scene = tmp_path / "wide.toml"
    scene.write_text('[datapath]\ninput_bits = 24\nstructure = "shifted"\n[[material]]\nname = "m"\nn = 10000\n')
    out = tmp_path / "rtl"
    line = one_line_error(cli("verilog", scene, "-o", out, "--testbench"))
    assert "16,777,216 vectors" in line and "--vectors N" in line and "4,194,304" in line and not out.exists()
    line = one_line_error(cli("verilog", scene, "-o", out, "--testbench", "--vectors", str((1 << 22) + 1)))
    assert "vectors must be an integer in 1 .. 4194304" in line and not out.exists()
    res = cli("verilog", scene, "-o", out, "--testbench", "--vectors", "500")
    assert res.returncode == 0, res.stderr
    icarus_passes(out, "specular.v", 500)


def test_generate_without_a_scene_file(cli, tmp_path):
    """Flags alone: the written scene.toml gives the same unit again, the
    budget's search chose the widths, the testbench passes."""
    out = tmp_path / "gen"
    res = cli("generate", "--n", "5", "--n", "45", "--n", "200", "--budget", "fit + 4 ulp", "--input-bits", "12",
              "--output-bits", "10", "--name", "shade", "--user-bits", "3", "--testbench", "--vectors", "3000",
              "-o", out)
    assert res.returncode == 0, res.stderr
    assert "chosen for the budget: structure = " in res.stdout
    assert sorted(p.name for p in out.iterdir()) == ["scene.toml", "shade.json", "shade.v", "shade.veo",
                                                     "summary.md", "testbench.v", "vectors.hex"]
    scene = load_scene(out / "scene.toml")
    assert [m.n for m in scene.materials] == [5, 45, 200] and str(scene.budget["total_abs"]) == "fit + 4 ulp"
    p = plan_scene(scene)
    data = json.loads((out / "shade.json").read_text())
    assert data["datapath"] == json.loads(json.dumps(p.cfg.describe())) and data["user_bits"] == 3
    assert p.cfg.x.width == 12 and p.cfg.out.width == 10
    with pytest.raises(Exception, match="budget"):
        plan(scene)                  # model's plan needs the circuit's cost for a budget
    # The scene file repeats the run: the same Verilog.
    again = tmp_path / "again"
    assert cli("verilog", out / "scene.toml", "-o", again, "--name", "shade").returncode == 0
    assert (again / "shade.v").read_text() == (out / "shade.v").read_text()
    icarus_passes(out, "shade.v", 3000)


@pytest.mark.parametrize("args, needle", [
    (("--n", "5", "--n", "5"), "--n 5 is given twice"),
    (("--n", "0.5"), "--n must be a finite number in [1, 1000000]"),
    (("--n", "5", "--budget", "fit + 4 potatoes"), "--budget"),
    (("--n", "5", "--budget", "fit + 4 ulp", "--structure", "horner"), "--structure cannot be given with --budget"),
    (("--n", "5", "--input-bits", "40"), "--input-bits must be an integer in 2 .. 32"),
    (("--n", "5", "--user-bits", "65"), "--user-bits must be an integer in 0 .. 64"),
    (("-o", "x"), "--n"),
])
def test_generate_bad_flags(cli, tmp_path, args, needle):
    out = tmp_path / "gen"
    argv = list(args) + ([] if "-o" in args else ["-o", out])
    line = one_line_error(cli("generate", *argv))
    assert needle in line, line
    assert not out.exists()


def test_generate_budget_no_widths_meet(cli, tmp_path):
    out = tmp_path / "gen"
    # 14 input bits: the fewest that give n = 1000's zones enough codes, and
    # still far too coarse for a 0.01 % epicentre.
    line = one_line_error(cli("generate", "--n", "1000", "--input-bits", "14", "--budget", "epicentre_rel=0.01 %",
                              "-o", out))
    assert "budget" in line and not out.exists()


def test_every_shipped_scene(cli, root, tmp_path):
    """``info`` and ``verilog`` on every scene in scenes/ (the README lists them)."""
    scenes = sorted((root / "scenes").glob("*.toml"))
    assert len(scenes) >= 6
    readme = (root / "README.md").read_text()
    for s in scenes:
        assert f"scenes/{s.name}" in readme, f"README.md does not list scenes/{s.name}"
        res = cli("info", s, "--json")
        assert res.returncode == 0, (s, res.stderr)
        assert json.loads(res.stdout)["materials"]
        res = cli("verilog", s, "-o", tmp_path / s.stem)
        assert res.returncode == 0, (s, res.stderr)
        data = json.loads((tmp_path / s.stem / "specular.json").read_text())
        assert data["latency"] == pipeline(plan_scene(s).unit).latency


def _actions(parser):
    return [a for a in parser._actions if a.dest != "help"]


def test_every_command_and_argument_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) >= {"verilog", "generate", "sim", "demo", "synth", "report"}
    helps = {c.dest: c.help for c in sub._choices_actions}
    for name, p in sub.choices.items():
        assert helps.get(name), f"{name} has no help line"
        assert p.description, f"{name} has no description"
        for a in _actions(p):
            assert a.help, f"{name} {a.option_strings or a.dest} has no help text"


def test_api_defaults_are_the_scene_defaults(root):
    """UnitSpec's defaults are the scene file's, and SpecularUnit.from_scene
    honours a [budget] as every command does."""
    import dataclasses
    from cubispec.hw import SpecularUnit
    from cubispec.model.scene import DEFAULTS
    from cubispec.model.unit import UnitSpec
    defaults = {f.name: f.default for f in dataclasses.fields(UnitSpec) if f.default is not dataclasses.MISSING}
    assert defaults == {k: DEFAULTS["hardware"][k] for k in ("multiplier_stages", "prune", "user_bits", "dsp", "target")}
    unit = SpecularUnit.from_scene(root / "scenes" / "budget.toml")
    Fragment.get(unit, None)         # it elaborates (and is used)
    chosen = plan_scene(root / "scenes" / "budget.toml")
    assert unit.spec == chosen.unit
    assert unit.cfg != plan(load_scene(root / "scenes" / "default.toml")).cfg


def test_verilog_clock_writes_the_chosen_depth(cli, tmp_path):
    """--clock synthesises depths from 0 up and writes the first that meets
    the clock (one seed, a small unit, a slow clock: depth 0 meets it)."""
    scene = tmp_path / "tiny.toml"
    scene.write_text('[datapath]\ninput_bits = 8\noutput_bits = 8\n[[material]]\nname = "a"\nn = 5\n')
    out = tmp_path / "rtl"
    res = cli("verilog", scene, "-o", out, "--clock", "10", "--seeds", "1", timeout=900)
    assert res.returncode == 0, res.stderr
    data = json.loads((out / "specular.json").read_text())
    assert data["multiplier_stages"] == 0 and "depth: multiplier_stages = 0 meets 10 MHz" in res.stdout
