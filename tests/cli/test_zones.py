"""Every command refuses a scene whose input leaves a zone no code at all
with the same one line, before it writes anything; at the fewest bits that
suffice, ``info`` prints no ``nan``. A zone with a few codes, fewer than
``model.scene.MIN_ZONE_CODES``, leaves its metrics undefined: the unit is
built, the hardware commands say so once on stderr, ``info`` and ``widths``
show ``n/a`` with the reason, and a budget on such a metric is refused."""

import json

import numpy as np
import pytest

from cubispec.model.golden import evaluate_exact
from cubispec.model.scene import load_scene, plan
from util import run_main

COARSE = '[datapath]\ninput_bits = 2\n[[material]]\nname = "a"\nn = 5\n'
REASON = ("datapath.input_bits: material 'a' (n = 5): the blooming zone (0.560978 <= x < 0.870551) must hold "
          "at least 4 input codes for its error to mean something, not 0 at input_bits = 2; fix: input_bits >= 6")


@pytest.fixture
def coarse(tmp_path):
    scene = tmp_path / "coarse.toml"
    scene.write_text(COARSE)
    codes = tmp_path / "codes.txt"
    codes.write_text("0 1\n")
    return scene, codes, tmp_path / "out"


@pytest.mark.parametrize("argv", [
    ["info", "{scene}"], ["info", "{scene}", "--json"], ["eval", "{scene}", "--codes", "{codes}"],
    ["verilog", "{scene}", "-o", "{out}"], ["verilog", "{scene}", "-o", "{out}", "--testbench"],
    ["sim", "{scene}", "--vectors", "10"], ["sim", "{scene}", "--engine", "amaranth", "--exhaustive"],
    ["widths", "{scene}"], ["report", "{scene}", "-o", "{out}"], ["stability", "{scene}", "--json"],
    ["synth", "{scene}"], ["demo", "{scene}", "-o", "{out}"],
    ["sweep", "{scene}", "--vary", "coef_frac=8", "-o", "{out}"],
])
def test_every_command_refuses_too_few_zone_codes(coarse, argv):
    scene, codes, out = coarse
    res = run_main([a.format(scene=scene, codes=codes, out=out) for a in argv])
    assert res.escaped is None, res.escaped
    assert res.returncode == 2 and res.stdout == "", (res.returncode, res.stdout)
    [line] = res.error_lines()
    assert line.endswith(f"{scene}: {REASON}"), line
    assert not out.exists()


def test_a_budget_scene_is_refused_before_the_width_search(coarse):
    scene, _, _ = coarse
    scene.write_text('[budget]\ntotal_abs = "fit + 4 ulp"\n' + COARSE)
    for argv in (["widths", scene], ["info", scene]):
        res = run_main(argv)
        assert res.returncode == 2 and res.error_lines() == [f"cubispec: {scene}: {REASON}"], res.stderr
        assert "widths: searching" not in res.stderr


def test_generate_refuses_an_input_too_narrow(tmp_path):
    out = tmp_path / "gen"
    res = run_main(["generate", "--n", "5", "--input-bits", "2", "-o", out])
    # generate names its material after n
    reason = REASON.replace("material 'a'", "material 'n5'")
    assert res.returncode == 2 and res.error_lines() == [f"cubispec: {out}/scene.toml: {reason}"], res.stderr
    assert not out.exists()


def test_fewest_input_bits_give_numbers_not_nan(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(COARSE.replace("input_bits = 2", "input_bits = 6"))
    text = run_main(["info", scene])
    assert text.returncode == 0 and "nan" not in text.stdout.lower(), text.stdout
    res = run_main(["info", scene, "--json"])
    assert res.returncode == 0
    errors = json.loads(res.stdout)["materials"][0]["errors"]
    assert all(isinstance(v, (int, float)) for v in errors.values()), errors


# One material, n = 1e4, the default 16 input bits: a realistic scene whose
# epicentre (1 - r = 6.9e-5, 2.3 input steps of 2^-15) holds 3 codes.
MIRROR = '[[material]]\nname = "mirror"\nn = 1e4\n'
NA = ("material 'mirror' (n = 10000): epicentre_abs, epicentre_rel n/a: the epicentre zone (x >= 0.999931) holds 3 "
      "input codes at input_bits = 16, fewer than the 4 its error needs to mean something; input_bits >= 17 gives "
      "it enough")


@pytest.fixture
def mirror(tmp_path):
    scene = tmp_path / "mirror.toml"
    scene.write_text(MIRROR)
    return scene


def test_verilog_builds_a_unit_whose_epicentre_metric_is_na(mirror, tmp_path):
    out = tmp_path / "rtl"
    res = run_main(["verilog", mirror, "-o", out])
    assert res.escaped is None, res.escaped
    assert res.returncode == 0, res.stderr
    assert res.stderr.splitlines() == [f"[cubispec] {mirror}: {NA}"], res.stderr
    assert "module specular" in (out / "specular.v").read_text()


def test_eval_gives_the_golden_codes_and_says_na_once(mirror, tmp_path):
    codes = tmp_path / "codes.txt"
    xs = [0, 32000, 32759, 32765, 32766, 32767, 32768, 65535]
    codes.write_text("".join(f"0 {x}\n" for x in xs))
    res = run_main(["eval", mirror, "--codes", codes])
    assert res.returncode == 0, res.stderr
    assert res.stderr.splitlines() == [f"[cubispec] {mirror}: {NA}"], res.stderr
    p = plan(load_scene(mirror))
    # the exact path of the golden model (Python ints), code by code
    assert [int(v) for v in res.stdout.split()] == evaluate_exact(p.cfg, p.rom, 0, xs)
    assert int(res.stdout.split()[xs.index(32768)]) == p.cfg.full_scale


def test_info_shows_the_undefined_metrics_as_na_with_the_reason(mirror):
    res = run_main(["info", mirror])
    assert res.returncode == 0 and res.error_lines() == [], res.stderr
    [row] = [ln for ln in res.stdout.splitlines() if ln.startswith("mirror ")]
    cells = row.split()
    assert cells[2:4] == ["n/a", "n/a"], row                      # epicentre abs, rel
    assert all(np.isfinite(float(c)) for c in cells[4:]), row      # blooming, whole range, mean: defined
    assert f"n/a: mirror epicentre_abs, epicentre_rel: {NA.split('n/a: ', 1)[1]}" in res.stdout
    assert "nan" not in res.stdout.lower()
    data = json.loads(run_main(["info", mirror, "--json"]).stdout)
    [m] = data["materials"]
    assert m["errors"]["epicentre_abs"] is None and m["errors"]["epicentre_rel"] is None
    assert m["float_errors"]["epicentre_rel"] is None
    assert 0 < m["errors"]["blooming_abs"] < 1 and 0 < m["errors"]["total_abs"] < 1
    assert set(m["undefined"]) == {"epicentre_abs", "epicentre_rel"}
    assert m["undefined"]["epicentre_rel"] == NA.split("n/a: ", 1)[1]


# n = 45 at 8 input bits: its epicentre holds 2 codes, its blooming zone 6: a
# width search at 8 bits is quick.
SHORT = '[datapath]\ninput_bits = 8\n[[material]]\nname = "a"\nn = 45\n'


def test_a_budget_on_an_undefined_metric_is_refused_in_one_line(tmp_path):
    scene = tmp_path / "short.toml"
    scene.write_text('[budget]\nepicentre_rel = "fit + 1 %"\n' + SHORT)
    for argv in (["widths", scene], ["verilog", scene, "-o", tmp_path / "out"]):
        res = run_main(argv)
        assert res.escaped is None, res.escaped
        [line] = res.error_lines()
        assert res.returncode == 2 and res.stdout == "", (res.returncode, res.stdout)
        assert line.startswith(f"cubispec: {scene}: budget.epicentre_rel: material 'a' (n = 45): "), line
        assert "cannot meet a bound on epicentre_rel, which is n/a: the epicentre zone" in line, line
        assert line.endswith("input_bits >= 9 gives it enough"), line
        assert "widths: searching" not in res.stderr
    assert not (tmp_path / "out").exists()


def test_widths_meets_a_defined_metric_and_shows_the_undefined_one_as_na(tmp_path):
    scene = tmp_path / "short.toml"
    scene.write_text('[budget]\nblooming_abs = "fit + 4 ulp"\n' + SHORT)
    res = run_main(["widths", scene, "--quiet"])
    assert res.returncode == 0, res.stderr
    [row] = [ln for ln in res.stdout.splitlines() if ln.strip().startswith("a ") and "45" in ln]
    assert row.split()[2] == "n/a", row
    assert "n/a: a epicentre_rel: the epicentre zone" in res.stdout
    data = json.loads(run_main(["widths", scene, "--json", "--quiet"]).stdout)
    [m] = data["materials"]
    assert m["errors"]["epicentre_rel"] is None and m["errors"]["blooming_abs"] is not None
    req = next(r for r in data["requirements"] if r["metric"] == "blooming_abs")
    assert m["errors"]["blooming_abs"] <= req["threshold"]
