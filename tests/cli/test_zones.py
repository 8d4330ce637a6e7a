"""Every command refuses a scene whose input leaves a zone too few codes
(``model.scene.MIN_ZONE_CODES``) with the same one line, before it writes
anything; at the fewest bits that suffice, ``info`` prints no ``nan``."""

import json

import pytest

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
