"""Widths for an error budget: the choice meets it (checked here on every input code), every
one-bit drop breaks it (checked here), infeasible budgets fail with one line, budget parsing."""

import json
import math

import numpy as np
import pytest

from cubispec.analysis import widths as flow_widths
from cubispec.cli.main import main as cli_main
from cubispec.hw.cost import plan_scene, search_cost, unit_cost
from cubispec.model.budget import parse_term
from cubispec.model.errors import ConfigError
from cubispec.model.golden import evaluate, evaluate_exact
from cubispec.model.scene import SceneError, parse_scene, plan
from cubispec.model.datapath import STRUCTURES
from cubispec.model import widths as widths_mod
from cubispec.model.widths import fewest_bits, input_floor, search

HEAD = """
[datapath]
input_bits = 9
output_bits = 8
"""
MATERIALS = """
[[material]]
name = "dull"
n = 5

[[material]]
name = "shiny"
n = 45
"""
BUDGET = """
[budget]
total_abs = "fit + 2 ulp"
epicentre_rel = "9 %"
"""


def _scene(budget, head=HEAD, materials=MATERIALS, path="b.toml"):
    return parse_scene(head + budget + materials, path)


@pytest.fixture(scope="module")
def choice():
    return flow_widths.choose(_scene(BUDGET))


def _errors(p):
    """Per material {metric: error} at every input code, computed here from the golden model
    (the exact path on a sample, the numpy path on all codes)."""
    cfg, rom = p.cfg, p.rom
    codes = np.arange(cfg.x_sat.one + 1)
    x = codes / cfg.x_sat.one
    out = {}
    for i, (name, cu) in enumerate(p.cubics):
        y = evaluate(cfg, rom, i, codes)
        sample = codes[:: 37].tolist() + [cfg.x_sat.one]
        assert evaluate_exact(cfg, rom, i, sample) == y[sample].tolist()
        err = np.abs(y / cfg.out.one - x ** cu.n)
        epi = x >= cu.r
        out[name] = {"total_abs": err.max(), "epicentre_rel": (err[epi] / x[epi] ** cu.n).max(),
                     "fit_total_abs": np.abs(cu.unit(x) - x ** cu.n).max()}
    return out


def _thresholds(p):
    ulp = 1 / p.cfg.out.one
    return {name: {"total_abs": e["fit_total_abs"] + 2 * ulp, "epicentre_rel": 0.09}
            for name, e in _errors(p).items()}


def _plan_of(widths, structure):
    """The unit of the given widths, from a scene text written here (no budget)."""
    lines = "".join(f"{k} = {v}\n" for k, v in widths.items())
    return plan(parse_scene(HEAD + lines + f'structure = "{structure}"\n' + MATERIALS, "w.toml"))


def _meets(p, thresholds):
    errs = _errors(p)
    return all(errs[m][k] <= t for m, ts in thresholds.items() for k, t in ts.items())


def test_choice_meets_the_budget(choice):
    p = _plan_of(choice.widths, choice.structure)
    assert p.cfg == choice.plan.cfg and p.rom == choice.plan.rom
    thresholds = _thresholds(p)
    assert _meets(p, thresholds)
    for req in choice.requirements:
        assert req.threshold == pytest.approx(thresholds[req.material][req.metric], rel=1e-12)


def test_every_one_bit_drop_breaks_the_budget(choice):
    thresholds = _thresholds(choice.plan)
    assert choice.widths, "the search must choose some widths"
    for key, value in choice.widths.items():
        if value == 0:
            continue
        try:
            p = _plan_of({**choice.widths, key: value - 1}, choice.structure)
        except ConfigError:
            continue            # an impossible configuration: also not a cheaper unit
        assert not _meets(p, thresholds), f"{key} = {value - 1} still meets the budget"
    assert {d.key for d in choice.drops} == set(choice.widths)
    assert all(d.breaks for d in choice.drops)


def test_chosen_structure_is_the_cheapest_feasible(choice):
    feasible = [o for o in choice.structures if o.status in ("chosen", "feasible")]
    chosen = [o for o in feasible if o.status == "chosen"]
    assert len(chosen) == 1 and chosen[0].structure == choice.structure

    def key(o):
        return (o.cost["dsp18"], o.cost["register_bits"], o.cost["rom_bits"])
    assert key(chosen[0]) == min(key(o) for o in feasible)
    # The reported cost is the RTL's own.
    c = unit_cost(choice.plan.unit)
    assert c == choice.cost
    names = {o.structure for o in choice.structures}
    from cubispec.model.datapath import STRUCTURES
    assert names == set(STRUCTURES)


def test_plan_honours_the_budget(choice):
    """Every way of planning a scene with a budget gets the search's widths:
    the hw planner does; model's plan, which has no circuit cost, refuses in
    one line, never giving the default widths."""
    p = plan_scene(_scene(BUDGET))
    assert p.cfg == choice.plan.cfg and p.rom == choice.plan.rom
    with pytest.raises(SceneError, match=r"\[budget\].*plan_scene"):
        plan(_scene(BUDGET))
    plain = _scene("")
    assert plan_scene(plain).cfg == plan(plain).cfg


def test_cli_text_and_json(tmp_path, capsys):
    f = tmp_path / "b.toml"
    f.write_text(HEAD + BUDGET + MATERIALS)
    assert cli_main(["widths", str(f), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "chosen: structure" in text and "minimal:" in text and "certified" in text
    assert cli_main(["widths", str(f), "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) >= {"structure", "widths", "cost", "requirements", "materials", "minimal", "structures"}
    assert all(m["breaks_budget"] for m in d["minimal"])


def test_budget_below_the_fit_is_refused(tmp_path, capsys):
    f = tmp_path / "tight.toml"
    f.write_text(HEAD + "[budget]\ntotal_abs = 0.06\n" + MATERIALS)
    assert cli_main(["widths", str(f), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "'shiny'" in err and "float fit" in err and "fix:" in err and "budget.total_abs" in err


def test_budget_below_the_input_floor_is_refused(tmp_path, capsys):
    # n = 5 with 5 fractional input bits (the fewest its zones allow): one code
    # step at x = 1 changes x^n by ~0.15, its half more than the fit's own 0.042.
    head = HEAD.replace("input_bits = 9", "input_bits = 6")
    mats = '[[material]]\nname = "rubber"\nn = 5\n'
    f = tmp_path / "floor.toml"
    f.write_text(head + "[budget]\ntotal_abs = \"fit + 0.02\"\n" + mats)
    assert cli_main(["widths", str(f), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "'rubber'" in err and "floor" in err and "input_bits >=" in err
    wanted = int(err.split("input_bits >= ")[1].split()[0])
    fit_err = plan(parse_scene(head + mats, "f.toml")).cubics[0][1]
    x = np.arange(33) / 32
    bound = np.abs(fit_err.unit(x) - x ** 5).max() + 0.02

    def floor(w):   # half the change of x^n over one code step at x = 1
        return (1 - (1 - 2.0 ** -(w - 1)) ** 5) / 2
    assert floor(wanted) <= bound < floor(wanted - 1)


def test_input_floor_formula():
    f, x, step = input_floor(45, 0.5 ** (1 / 45), (1 / 18) ** (1 / 45), 15, "total_abs")
    assert x == 1 and step == pytest.approx(1 - (1 - 2 ** -15) ** 45) and f == step / 2
    f, x, step = input_floor(45, 0.5 ** (1 / 45), (1 / 18) ** (1 / 45), 15, "epicentre_rel")
    assert x >= 0.5 ** (1 / 45) and x - 2 ** -15 < 0.5 ** (1 / 45)
    assert step == pytest.approx(1 - ((x - 2 ** -15) / x) ** 45)


@pytest.mark.parametrize("key, value, words", [
    ("epicentre_rel", '"4 ulp"', "relative"),
    ("total_abs", '"3 %"', "absolute"),
    ("total_abs", "-1", "positive"),
    ("total_abs", '"lots"', "must be"),
    ("bogus", "1", "unknown key"),
])
def test_bad_budget_values(key, value, words):
    with pytest.raises(SceneError) as e:
        _scene(f"[budget]\n{key} = {value}\n")
    assert f"budget.{key}" in str(e.value) and words in str(e.value)


def test_budget_and_its_widths_are_not_both_given():
    with pytest.raises(SceneError, match="datapath.coef_frac: cannot be given with a"):
        _scene("[budget]\ntotal_abs = 0.2\n", head=HEAD + "coef_frac = 10\n")


def test_budget_terms():
    assert parse_term("total_abs", "none") is None
    t = parse_term("total_abs", "fit + 4 ulp")
    assert t.threshold(2 ** -8, 0.05) == pytest.approx(0.05 + 4 / 256)
    assert parse_term("epicentre_rel", "3.5 %").threshold(1, 0) == pytest.approx(0.035)
    assert parse_term("blooming_abs", 0.1).threshold(1, 0.09) == 0.1
    assert parse_term("total_abs", "4 ulp").threshold(2 ** -16, 0.1) == 4 * 2 ** -16
    assert math.isclose(parse_term("epicentre_rel", "fit + 0.5 %").threshold(1, 0.03), 0.035)


def test_no_budget_is_refused():
    from cubispec.model.widths import search
    with pytest.raises(SceneError, match="no \\[budget\\]"):
        search(_scene(""), search_cost)


def test_budget_no_width_can_meet_is_refused(tmp_path, capsys):
    # The output rounding alone costs up to half an ulp: no width of a one-cubic
    # structure meets the float fit exactly (the segmented structure may: below).
    f = tmp_path / "exact.toml"
    f.write_text(HEAD + '[budget]\nblooming_abs = "fit"\n[[material]]\nname = "dull"\nn = 5\n')
    one_cubic = [s for s in STRUCTURES if s != "segmented"]
    with pytest.raises(SceneError) as e:
        search(parse_scene(f.read_text(), str(f)), search_cost, structures=one_cubic)
    err = str(e.value)
    assert len(err.splitlines()) == 1
    assert "'dull'" in err and "even at generous widths" in err and "output_bits" in err


def test_a_bound_no_one_cubic_meets_falls_to_the_segmented_structure():
    # The bound of the refusal above, every structure allowed: a cubic per
    # segment is closer than the one cubic's float fit, so the search ends on
    # the segmented structure, which meets it at every code of the zone.
    scene = _scene('[budget]\nblooming_abs = "fit"\n', materials='[[material]]\nname = "dull"\nn = 5\n')
    got = flow_widths.choose(scene)
    assert got.structure == "segmented"
    cfg, rom = got.plan.cfg, got.plan.rom
    (_, cu), = got.plan.cubics
    codes = np.arange(cfg.x_sat.one + 1)
    x = codes / cfg.x_sat.one
    bloom = (x >= cu.l) & (x < cu.r)          # docs/fixed-point.md's zones
    assert bloom.any()
    err = np.abs(evaluate(cfg, rom, 0, codes) / cfg.out.one - x ** cu.n)[bloom].max()
    fit = np.abs(cu.unit(x) - x ** cu.n)[bloom].max()
    assert err <= fit, (err, fit)


@pytest.mark.parametrize("lo,hi", [(0, 48), (1, 64), (3, 20), (0, None)])
def test_fewest_bits_is_the_first_width_that_meets_from_any_estimate(lo, hi):
    top = 64 if hi is None else hi
    for first in list(range(lo, top + 1)) + [None]:         # meets from `first` on (None: never)
        if first is None and hi is None:
            continue                                          # unbounded: some width must meet
        for start in range(max(lo - 2, 0), top + 3):
            calls = []

            def meets(b):
                assert lo <= b and (hi is None or b <= hi), b  # never outside lo .. hi
                calls.append(b)
                return first is not None and b >= first
            got = fewest_bits(meets, start, lo=lo, hi=hi)
            assert got == first, (first, start)
            s = max(start, lo) if hi is None else min(max(start, lo), hi)
            if first is not None:
                assert len(calls) <= abs(s - first) + 2, (first, start, calls)
                assert len(set(calls)) == len(calls)           # no width evaluated twice


# Two scenes where screening candidates on their deciding codes could change
# the search's path; the exhaustive search (every candidate on every code) is
# the same search with the screen switched off.
_SCREENED = {
    "13-bit": """[datapath]
input_bits = 13
output_bits = 12
[budget]
epicentre_rel = "6 %"
blooming_abs = "fit + 4 ulp"
[[material]]
name = "rubber"
n = 5
[[material]]
name = "chrome"
n = 200
""",
    "14-bit": """[datapath]
input_bits = 14
output_bits = 16
[budget]
total_abs = "fit + 2 ulp"
[[material]]
name = "chrome"
n = 1000
""",
}


@pytest.mark.parametrize("case", sorted(_SCREENED))
def test_screened_search_finds_what_the_exhaustive_search_finds(case, tmp_path, capsys, monkeypatch):
    path = tmp_path / "s.toml"
    path.write_text(_SCREENED[case])

    def search():
        assert cli_main(["widths", str(path), "--json", "--quiet"]) == 0
        d = json.loads(capsys.readouterr().out)
        return (d["structure"], {s["structure"]: s["widths"] for s in d["structures"]}, d["evaluations"],
                [m["why"] for m in d["minimal"]])

    rejected = []
    screen = widths_mod._Record._screen

    def counted(self):
        rejected.append(screen(self))
        return rejected[-1]
    monkeypatch.setattr(widths_mod._Record, "_screen", counted)
    screened = search()
    assert any(rejected)                      # the screen turned some candidates away
    monkeypatch.setattr(widths_mod._Record, "_screen", lambda self: False)
    exhaustive = search()
    assert screened == exhaustive
    assert exhaustive[3] and all(why.startswith("breaks ") for why in exhaustive[3])


def test_screening_maxima_are_the_zone_errors_maxima():
    """The search's own maxima (every code, and a subset's) against
    code_errors' ZoneErrors of the same plan: equal bit for bit on every
    code, never above them on a subset."""
    from cubispec.model import widths as model_widths
    from cubispec.model.metrics import code_errors

    p = plan(_scene("", head=HEAD.replace("= 9", "= 12")))
    codes = model_widths._Codes(p.cfg, [cu for _, cu in p.cubics])
    subset = np.unique(np.random.default_rng(3).integers(0, p.cfg.x_sat.one + 1, 300))
    for i, (_, cu) in enumerate(p.cubics):
        want = code_errors(p.cfg, p.rom, i, cu.n, cu.r, cu.l)[0].as_dict()
        got = model_widths._max_errors(p, codes, i).as_dict()
        part = model_widths._max_errors(p, codes, i, codes_at=subset).as_dict()
        for k in ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs"):
            assert got[k] == want[k] or (math.isnan(got[k]) and math.isnan(want[k])), k
            assert not part[k] > want[k], k


# -- budgets in output ulps against x^n itself: the segmented structure (issue 28) --

ULP_HEAD = """
[datapath]
input_bits = 11
output_bits = 6
"""


def test_one_ulp_budget_chooses_segmented():
    """'1 ulp' is below every one-cubic fit's error: the search takes the
    segmented structure, and the unit it certifies is within 2^-6 of x^n at
    every input code (computed here from the golden model)."""
    scene = _scene('[budget]\ntotal_abs = "1 ulp"\n', head=ULP_HEAD,
                   materials='[[material]]\nname = "dull"\nn = 5\n[[material]]\nname = "shiny"\nn = 20\n')
    ch = flow_widths.choose(scene)
    p = ch.plan
    assert p.cfg.structure == "segmented" and p.cfg.segments in (8, 16, 32, 64)
    codes = np.arange(p.cfg.x_sat.one + 1)
    x = codes / p.cfg.x_sat.one
    for i, (_, cu) in enumerate(p.cubics):
        y = evaluate(p.cfg, p.rom, i, codes) / p.cfg.out.one
        assert np.abs(y - x ** cu.n).max() <= 2.0 ** -6
    # a plan of the same scene gives the same unit (the search runs again)
    assert plan_scene(scene).unit == p.unit


def test_one_ulp_budget_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "u"
    assert cli_main(["generate", "--n", "5", "--input-bits", "11", "--output-bits", "6", "--budget", "1 ulp",
                     "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "segmented form" in text and "segments = " in text
    assert (out / "specular.v").is_file() and 'total_abs = "1 ulp"' in (out / "scene.toml").read_text()
