"""Numerical stability cases (``analysis/stability.py``) against SUMMARY's numbers and exact arithmetic."""

import json
import math
from fractions import Fraction

import numpy as np
import pytest

from cubispec.model.verdicts import VERDICTS

from cubispec.tools.output import jsonable
from cubispec.analysis import stability as st
from cubispec.cli.main import main as cli_main
from cubispec.cli.stability import render_text
from cubispec.analysis.stability import (Case, analyse_case, direct_estimate, check_edge_codes, power_step,
                                     power_step_on_codes, input_frac_needed, shifted_magnitudes, stability)
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fit import fit
from cubispec.model.fixedpoint import Format
from cubispec.model.metrics import power_step as float_power_step
from cubispec.model.quantize import build_rom
from cubispec.model.scene import parse_scene, plan as make_plan


SCENE = """
[[material]]
name = "plastic"
n = 45

[[material]]
name = "chrome"
n = 1000
"""


@pytest.fixture(scope="module")
def scene():
    return parse_scene(SCENE, "stab.toml")


def test_n_1_and_2_are_exact(scene):
    for n, coefs, q in ((1.0, (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0)), (2.0, (0.0, 1.0, 0.0), (-2.0, 1.0, 0.0))):
        c = analyse_case(Case(f"n = {n}", n), scene)
        f = c["fits"]["interp"]
        assert (f["a"], f["b"], f["c"]) == coefs
        assert f["normwise_rel"] == 0.0 and f["function_bound"] == 0.0
        assert f["reference"] == list(coefs)
        # x = 1 - z (k = 0: 1 - l > 1/2): x = 1 - z, x^2 = 1 - 2 z + z^2
        sh = c["shifted"]
        assert sh["k"] == 0 and (sh["q1"], sh["q2"], sh["q3"]) == q and sh["q0_minus_1"] == 0.0
        assert c["float_total_abs"] == 0.0
        assert c["status"] == "meets", c["message"]
        # the fixed-point unit differs from x^n only by the output rounding
        assert c["scene_config"]["quant_err"] <= 2.0 ** -16


def test_n_just_above_1(scene):
    c = analyse_case(Case("n = 1 + 1e-9", 1.0 + 1e-9), scene)
    f = c["fits"]["interp"]
    # normwise accurate; a and b are ~1e-9 and carry the cancellation of 1 - Q^(1 - 1/n)
    assert f["normwise_rel"] < 1e-14
    assert f["function_bound"] < 1e-14
    assert abs(f["a"]) < 1e-8 and abs(f["c"] - 1.0) < 1e-8
    assert c["status"] == "meets"


def test_summary_numbers_at_45(scene):
    c = analyse_case(Case("n = 45", 45.0), scene)
    f = c["fits"]["interp"]
    assert f["cond"] == pytest.approx(1.2e4, rel=0.05)            # SUMMARY: about 1e4
    assert f["normwise_rel"] < 1e-14
    sh = c["shifted"]
    assert sh["k"] == 4                                              # SUMMARY: k = 4
    assert (sh["q1"], sh["q2"], sh["q3"]) == pytest.approx((-2.423, 1.569, -0.0889), abs=6e-4)
    assert sh["max_abs_diff"] < 1e-13                                # float q's = 50-digit q's
    assert c["direct"]["max_abs_coef"] == pytest.approx(690.25, rel=1e-4)
    # SUMMARY: x2, x3 need about 2 log2 n + 8 = 19 fraction bits for 1e-3
    assert c["widths"]["estimate"]["x23_frac"] == 19
    assert abs(c["widths"]["x23_frac"] - 19) <= 2
    assert c["widths"]["quant_err"] <= 1e-3


def test_condition_number_at_1e4():
    ref = st.reference_coefficients(1e4, "interp")
    assert ref["cond"] == pytest.approx(6.17e8, rel=0.02)          # SUMMARY: about 6e8


def test_tiny_g(scene):
    c = analyse_case(Case("G = 1e-6", 45.0, g=1e-6, group="levels"), scene)
    f = c["fits"]["interp"]
    assert c["g"] == 1e-6 and f["g"] == 1e-6
    assert f["normwise_rel"] < 1e-13
    assert f["cutoff"] == pytest.approx(1e-6 ** (1 / 45), rel=1e-14)
    assert not any(s.startswith("float64 fit") for s in c["causes"])
    assert "tuned" not in c["fits"]


def test_q_near_g(scene):
    near = analyse_case(Case("close", 45.0, q=0.5, g=0.5 * (1 - 1e-6), group="levels"), scene)
    nearer = analyse_case(Case("closer", 45.0, q=0.5, g=0.5 * (1 - 1e-12), group="levels"), scene)
    fn, fr = near["fits"]["interp"], nearer["fits"]["interp"]
    # the system's conditioning grows as the nodes r and l meet, and the float fit follows it
    assert fr["cond"] > 1e5 * fn["cond"] > 1e5 * 1e9
    assert fr["normwise_rel"] > 1e4 * fn["normwise_rel"]
    assert not any(s.startswith("float64 fit") for s in near["causes"])
    assert nearer["status"] == "exceeds"
    assert any(s.startswith("float64 fit inaccurate") and "condition number" in s for s in nearer["causes"])
    assert "float64 fit inaccurate" in nearer["message"]


def test_large_n_exceeds_with_named_causes(scene):
    c = analyse_case(Case("n = 1e5", 1e5), scene)
    assert c["status"] == "exceeds"
    assert any(s.startswith("input floor ") for s in c["causes"])
    assert c["input"]["floor"] > 0.9                                 # 1 - (1 - 2^-15)^1e5
    # the direct form's coefficients grow like n^2, the shifted basis' do not
    assert c["direct"]["max_abs_coef"] > 1e9 and c["shifted"]["max_abs_q"] < 8
    assert c["shifted"]["int_bits"] <= 4 and c["direct"]["int_bits"] > 30
    # numpy holds the scene's widths (products up to 82 bits, in halves) and
    # agrees with the exact path; not the needed widths: said so, and the
    # exact path was used
    assert c["scene_config"]["golden_path"] == "numpy" and c["scene_config"]["numpy_agrees_with_exact"] is True
    assert c["widths"]["golden_path"] == "exact" and "86 bits > 82" in c["widths"]["int64"]
    assert any("exact path" in s for s in c["notes"])
    assert abs(c["widths"]["x23_frac"] - c["widths"]["estimate"]["x23_frac"]) <= 2
    assert c["widths"]["quant_err"] <= 1e-3


def test_input_floor_at_1e4_with_16_bit_input():
    floor = power_step(1e4, 15)                                     # UQ1.15: a 16-bit input
    assert floor > 1e-3
    assert floor == pytest.approx(-math.expm1(1e4 * math.log1p(-2.0 ** -15)), rel=1e-12)
    on_codes, at = power_step_on_codes(1e4, 15)
    assert on_codes == pytest.approx(floor, rel=1e-9) and at == 1.0
    # SUMMARY: x needs about log2(n) + 9 fraction bits (a round-to-nearest input: half a step)
    w_half = input_frac_needed(1e4, 1e-3, step=0.5)
    assert w_half == math.ceil(math.log2(1e4) + 9)
    assert power_step(1e4, w_half, 0.5) <= 1e-3 < power_step(1e4, w_half - 1, 0.5)
    w_full = input_frac_needed(1e4, 1e-3)
    assert w_full == w_half + 1 and w_full > 15


def test_input_floor_is_at_the_top_code():
    for n in (3.5, 45.0, 700.0):
        v, at = power_step_on_codes(n, 12)
        assert at == 1.0 and v == pytest.approx(power_step(n, 12), rel=1e-9)


def test_shifted_magnitudes_are_exact():
    a, b, c = 364.00971731351086, -690.2519371994603, 327.2422198859494
    for k in (0, 4):
        sh = shifted_magnitudes(a, b, c, k)
        assert sh["k"] == k
        A, B, C = map(Fraction, (a, b, c))
        q = [Fraction(sh[f"q{i}"]) for i in range(4)]
        for xs in ("0.95", "0.987", "1"):
            x = Fraction(xs)
            z = (1 - x) * 2 ** k
            direct = A * x ** 3 + B * x ** 2 + C * x
            shifted = q[0] + q[1] * z + q[2] * z ** 2 + q[3] * z ** 3
            assert float(direct - shifted) == pytest.approx(0.0, abs=1e-12)


def test_direct_estimate_scales_with_the_budget():
    e3, e4 = direct_estimate(1000, 1e-3), direct_estimate(1000, 1e-4)
    assert e3["x23_frac"] == math.ceil(2 * math.log2(1000) + 8)
    assert e4["x23_frac"] - e3["x23_frac"] in (3, 4)


def test_edge_codes_numpy_and_exact(scene):
    p = make_plan(scene)
    for i in range(2):
        e = check_edge_codes(p.cfg, p.rom, i)
        assert e["ok"], e["problems"]
        assert e["int64"] is None
        rows = {r["what"]: r for r in e["codes"]}
        assert rows["0"]["exact"] == 0 and rows["cutoff - 1"]["exact"] == 0
        assert rows["1.0"]["exact"] == p.cfg.full_scale == rows["largest code"]["exact"]
        assert all(r["numpy"] == r["exact"] for r in e["codes"])
    # a configuration numpy refuses: said so, exact path only, still correct
    cu = fit(1e4)
    wide = DatapathConfig(x=Format(False, 1, 24), x2=Step(60), x3=Step(60), a=Format(True, 27, 14),
                          b=Format(True, 28, 14), c=Format(True, 27, 14), pa=Step(20), pb=Step(20), pc=Step(20))
    rom = build_rom(wide, [("big", cu)])
    e = check_edge_codes(wide, rom)
    assert e["int64"] and "int64" in e["int64"]
    assert e["ok"], e["problems"]
    assert all(r["numpy"] is None for r in e["codes"])


def test_numpy_path_agrees_with_exact(scene):
    c = analyse_case(Case("n = 100", 100.0), scene)
    sc = c["scene_config"]
    assert sc["golden_path"] == "numpy" and sc["numpy_agrees_with_exact"] is True


def test_the_reference_needs_no_optional_package(scene):
    # mpmath is a runtime dependency: every result has its 50-digit reference
    # (there was a path without it, whose results differed).
    c = analyse_case(Case("n = 45", 45.0), scene)
    assert not any("mpmath" in s for s in c["notes"])
    assert c["fits"]["interp"]["normwise_rel"] < 1e-14 and c["fits"]["interp"]["cond"] > 1
    # the 50-digit input floor is the float64 closed form of model.metrics to 12 digits
    assert c["input"]["floor"] == pytest.approx(power_step(45.0, 15), rel=1e-12)
    assert c["input"]["floor"] == pytest.approx(float_power_step(45.0, 15), rel=1e-12)


def test_default_cases(scene):
    cases = st.default_cases(scene)
    labels = [c.label for c in cases]
    assert len(labels) == len(set(labels))
    assert labels[-2:] == ["material plastic (n = 45, interp)", "material chrome (n = 1000, interp)"]
    grid = sorted(c.n for c in cases if c.group == "n")
    assert grid[0] == 1.0 and grid[-1] == pytest.approx(1e5)
    assert any(n != int(n) for n in grid) and 2.0 in grid and 1.0 + 1e-9 in grid
    levels = [(c.q, c.g) for c in cases if c.group == "levels"]
    assert (0.99, None) in levels and (None, 1e-6) in levels
    assert any(q is not None and g is not None and 0 < q - g < 1e-5 for q, g in levels)


# a few of the default cases (the report's test runs them all), the scene's materials included
_SOME = ("n = 1", "n = 31.6228", "n = 100000", "n = 2 (exact cubic)", "G = 1e-6, n = 45",
         "Q just above G: G = Q (1 - 1e-12), n = 45")


@pytest.fixture(scope="module")
def full(scene):
    cases = [c for c in st.default_cases(scene) if c.label in _SOME or c.group == "scene"]
    assert len(cases) == len(_SOME) + 2
    return stability(scene, make_plan(scene), cases=cases)


def test_every_case_meets_or_names_its_cause(full):
    assert any(c["status"] == "meets" for c in full["cases"])
    assert any(c["status"] == "exceeds" for c in full["cases"])
    for c in full["cases"]:
        assert c["status"] in VERDICTS and c["status"] in ("meets", "exceeds")
        if c["status"] == "exceeds":
            assert c["causes"] and c["message"].startswith("exceeds: ")
        else:
            assert not c["causes"]
        # the numpy path never disagrees with the exact one
        assert c["scene_config"].get("numpy_agrees_with_exact") is not False
    assert all(e["ok"] for e in full["edges"])
    text = render_text(full)
    for c in full["cases"]:
        assert c["label"][:44] in text
    json.dumps(jsonable(full), allow_nan=False)


def test_cli(scene, tmp_path, capsys):
    assert cli_main(["stability", "--budget", "2"]) == 2
    assert "--budget" in capsys.readouterr().err
    assert cli_main(["stability", str(tmp_path / "missing.toml")]) == 2
    assert "no such scene file" in capsys.readouterr().err
    with pytest.raises(ConfigError):
        stability(allowance=0.0)


def test_budget_changes_the_verdict(scene):
    loose = analyse_case(Case("n = 45", 45.0), scene, allowance=0.01)
    tight = analyse_case(Case("n = 45", 45.0), scene, allowance=1e-3)
    assert loose["status"] == "meets"
    assert tight["status"] == "exceeds" and tight["causes"][0].startswith("input floor ")
    assert np.isfinite(loose["input"]["floor"])


def test_scene_budget():
    sc = parse_scene(SCENE + '\n[budget]\ntotal_abs = "fit + 0.002"\n', "b.toml")
    amount, why = st.scene_budget(sc)
    assert amount == pytest.approx(0.002) and "fit + 0.002" in why
    sc = parse_scene(SCENE + '\n[budget]\ntotal_abs = "64 ulp"\n', "b.toml")
    amount, why = st.scene_budget(sc)
    assert amount == pytest.approx(64 * 2.0 ** -16) and "absolute bound" in why
    assert st.scene_budget(parse_scene(SCENE, "a.toml")) is None


def test_structures_compared(full):
    names = set(full["cases"][0]["structures"])
    assert "direct" in names
    big = next(c for c in full["cases"] if c["label"] == "n = 100000")
    for name, entry in big["structures"].items():
        assert entry["wide_input_bits"] == big["input"]["frac_needed"] + 1
        assert entry["wide_input"]["ok"] or entry["wide_input"]["error"]
    if "shifted" in names:
        # the shifted basis keeps its coefficients O(1): int64 holds it at n = 1e5
        assert big["structures"]["shifted"]["wide_input"]["int64"] is None
    # the direct form's products outgrow int64 there; the numpy path holds
    # them in halves, and agrees with the exact path on the codes it checked
    direct = big["structures"]["direct"]["wide_input"]
    assert direct["golden_path"] == "numpy" and direct["numpy_agrees_with_exact"] is True


def test_a_floor_above_the_budget_says_the_numbers_and_the_input_width_that_meets_it(scene):
    # n = 45 at 16 input bits (UQ1.15): one code step at x = 1 moves x^45 by 1 - (1 - 2^-15)^45
    c = analyse_case(Case("n = 45", 45.0), scene, allowance=1e-3)
    floor = 1 - (1 - 2.0 ** -15) ** 45
    assert floor == pytest.approx(0.001372, abs=1e-6)
    # the fewest fraction bits whose step is under the budget, plus the integer bit
    bits = 1 + next(w for w in range(1, 40) if 1 - (1 - 2.0 ** -w) ** 45 <= 1e-3)
    assert bits == 17
    assert c["status"] == "exceeds"
    assert f"input floor 0.00137 > 0.001 at n = 45 with input_bits = 16: needs input_bits >= {bits}" in c["message"]


def test_the_default_scene_meets_the_budget_it_is_checked_against(root):
    """The showcase is consistent: every material of scenes/default.toml meets its [budget], which its
    given widths make a checked one; the input floor at its 16 bits, 1 - (1 - 2^-15)^n, is under it."""
    from cubispec.hw.cost import plan_scene
    p = plan_scene(root / "scenes" / "default.toml")
    assert p.scene.budget_checked
    allowance, _ = st.scene_budget(p.scene)
    for c in st.default_cases(p.scene):
        if c.group != "scene":
            continue
        floor = 1 - (1 - Fraction(1, 2 ** 15)) ** int(c.n) if c.n == int(c.n) else None
        if floor is not None:
            assert float(floor) < allowance, c.label
        res = analyse_case(c, st.planned_widths(p), allowance)
        assert res["status"] == "meets", res["message"]
