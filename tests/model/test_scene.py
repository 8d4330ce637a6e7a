"""Scene files: defaults as documented, every bad scene refused with file, key and reason."""

import re
import tomllib

import numpy as np
import pytest

from cubispec.model.errors import ConfigError
from cubispec.model.fit import MAX_N, VARIANTS, fit
from cubispec.model.golden import output_codes
from cubispec.model.metrics import zone_errors
from cubispec.model.scene import (DEFAULTS, MAX_INPUT_BITS, MIN_ZONE_CODES, SceneError, load_scene, parse_scene, plan,
                                  zone_codes)
from cubispec.tools.targets import default_target

GOOD = """
[[material]]
name = "plastic"
n = 45
"""


def test_default_scene_plans(root):
    p = plan(load_scene(root / "scenes" / "default.toml"))
    ns = [cu.n for _, cu in p.cubics]
    assert len(ns) >= 3 and min(ns) >= 5 and max(ns) <= 1000
    assert p.cfg.x.width == 16 and p.cfg.out.width == 16
    assert len(p.rom) == len(ns)


def test_defaults_apply():
    s = parse_scene(GOOD, "g.toml")
    assert s.datapath == DEFAULTS["datapath"]
    assert s.hardware == DEFAULTS["hardware"]
    m = s.materials[0]
    assert (m.name, m.n, m.variant, m.q, m.g) == ("plastic", 45.0, "interp", None, None)


def test_docs_table_lists_every_default(root):
    # docs/scenes.md must show every key with the default the code uses.
    doc = (root / "docs" / "scenes.md").read_text()
    for section, table in DEFAULTS.items():
        for key, value in table.items():
            row = re.search(rf"^\| `{key}` \| `([^`]*)` \|", doc, re.M)
            assert row, f"docs/scenes.md has no row for {section}.{key}"
            shown = row.group(1)
            if value is None:           # [hardware] target: the target registry's default
                assert key == "target" and shown == f'"{default_target().name()}"', (key, shown)
            elif isinstance(value, str):
                assert shown == f'"{value}"', (key, shown)
            elif isinstance(value, bool):
                assert shown == str(value).lower(), (key, shown)
            elif isinstance(value, dict):
                assert shown == "{}" and value == {}
            else:
                assert float(shown) == value, (key, shown)


def test_documented_error_example(root):
    doc = (root / "docs" / "scenes.md").read_text()
    expected = re.search(r"^`(scenes/bad\.toml: material\[1\]\.n: [^`]*)`", doc, re.M).group(1)
    text = GOOD + '\n[[material]]\nname = "x"\nn = 0.5\n'
    with pytest.raises(SceneError) as e:
        parse_scene(text, "scenes/bad.toml")
    assert str(e.value) == expected


BAD = {
    # case: (scene text, key that must be named, word the reason must contain)
    "missing n": ('[[material]]\nname = "a"\n', "material[0].n", "missing"),
    "nan n": ('[[material]]\nname = "a"\nn = nan\n', "material[0].n", "finite"),
    "inf n": ('[[material]]\nname = "a"\nn = inf\n', "material[0].n", "finite"),
    "n below 1": ('[[material]]\nname = "a"\nn = 0.5\n', "material[0].n", "in [1, 1000000]"),
    "n above 1e6": ('[[material]]\nname = "a"\nn = 1e7\n', "material[0].n", "in [1, 1000000]"),
    "n past float": ('[[material]]\nname = "a"\nn = 1' + "0" * 400 + '\n', "material[0].n", "in [1, 1000000]"),
    "q past float": ('[[material]]\nname = "a"\nn = 9\nq = 1' + "0" * 400 + '\n', "material[0].q", "(0, 1)"),
    "clock past float": ("[hardware]\nclock_mhz = 1" + "0" * 400 + "\n" + GOOD, "hardware.clock_mhz", "positive"),
    "string n": ('[[material]]\nname = "a"\nn = "45"\n', "material[0].n", "finite"),
    "bool n": ('[[material]]\nname = "a"\nn = true\n', "material[0].n", "finite"),
    "q above 1": ('[[material]]\nname = "a"\nn = 9\nq = 1.5\n', "material[0].q", "(0, 1)"),
    "g zero": ('[[material]]\nname = "a"\nn = 9\ng = 0.0\n', "material[0].g", "(0, 1)"),
    "q below g": ('[[material]]\nname = "a"\nn = 9\nq = 0.1\ng = 0.2\n', "material[0].q", "greater than G"),
    "q equals g": ('[[material]]\nname = "a"\nn = 9\nq = 0.2\ng = 0.2\n', "material[0].q", "greater than G"),
    "unknown top key": ("colour = 1\n" + GOOD, "colour", "unknown key"),
    "unknown material key": ('[[material]]\nname = "a"\nn = 9\nshine = 2\n', "material[0].shine", "unknown key"),
    "unknown datapath key": ("[datapath]\nwidth = 3\n" + GOOD, "datapath.width", "unknown key"),
    "unknown hardware key": ("[hardware]\nfoo = 3\n" + GOOD, "hardware.foo", "unknown key"),
    "duplicate name": (GOOD + GOOD, "material[1].name", "duplicate"),
    "empty name": ('[[material]]\nname = ""\nn = 9\n', "material[0].name", "non-empty"),
    "no materials": ("[datapath]\ninput_bits = 16\n", "material", "missing"),
    "empty material list": ("material = []\n", "material", "empty"),
    "bad variant": ('[[material]]\nname = "a"\nn = 9\nvariant = "best"\n', "material[0].variant", "one of"),
    "bad rounding": ('[datapath]\nrounding = "nearest"\n' + GOOD, "datapath.rounding", "one of"),
    "bad step rounding": ('[datapath]\nstep_rounding = { x2 = "up" }\n' + GOOD,
                          "datapath.step_rounding.x2", "one of"),
    "unknown step": ('[datapath]\nstep_rounding = { x4 = "floor" }\n' + GOOD,
                     "datapath.step_rounding.x4", "unknown step"),
    "input width 1": ("[datapath]\ninput_bits = 1\n" + GOOD, "datapath.input_bits", "integer in"),
    "negative frac": ("[datapath]\nx2_frac = -1\n" + GOOD, "datapath.x2_frac", "integer in"),
    "float width": ("[datapath]\noutput_bits = 15.5\n" + GOOD, "datapath.output_bits", "integer in"),
    "coef_int too small": ("[datapath]\ncoef_int = 4\n" + GOOD, "datapath.coef_int", "does not fit"),
    "bad structure": ('[datapath]\nstructure = "horner2"\n' + GOOD, "datapath.structure", "one of"),
    "stages": ("[hardware]\nmultiplier_stages = 9\n" + GOOD, "hardware.multiplier_stages", "integer in"),
    "clock": ("[hardware]\nclock_mhz = -5\n" + GOOD, "hardware.clock_mhz", "positive"),
    "not toml": ("[[material]\nname=", "", "not valid TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene(case):
    text, key, reason = BAD[case]
    with pytest.raises(SceneError) as e:
        plan(parse_scene(text, "bad.toml"))
    msg = str(e.value)
    assert msg.startswith("bad.toml: "), msg
    assert f": {key}: " in msg or not key, msg
    assert reason in msg, msg
    assert "\n" not in msg


def test_every_bad_case_is_valid_toml_but_one():
    # Guards the table above: the cases test the checker, not the TOML parser.
    parsed = 0
    for text, _, _ in BAD.values():
        try:
            tomllib.loads(text)
            parsed += 1
        except tomllib.TOMLDecodeError:
            pass
    assert parsed == len(BAD) - 1


def test_missing_file(tmp_path):
    with pytest.raises(SceneError, match="no such scene file"):
        load_scene(tmp_path / "nope.toml")


def test_scene_error_is_config_error():
    assert issubclass(SceneError, ConfigError)


def test_coef_int_given_is_used():
    s = parse_scene("[datapath]\ncoef_int = 14\ncoef_frac = 10\n" + GOOD, "g.toml")
    p = plan(s)
    assert repr(p.cfg.a) == "SQ14.10" and repr(p.cfg.c) == "SQ14.10"


def test_step_rounding_override():
    s = parse_scene('[datapath]\nrounding = "floor"\nstep_rounding = { out = "half_even" }\n' + GOOD, "g.toml")
    cfg = plan(s).cfg
    assert cfg.x2.rounding.value == "floor" and cfg.pa.rounding.value == "floor"
    assert cfg.out_rounding.value == "half_even"


# -- enough input codes in every zone ------------------------------------------

def _zone_counts(cubic, input_bits):
    # What zone_errors measures on: every code 0 .. 1.0, as floats.
    one = 1 << (input_bits - 1)
    x = np.arange(one + 1) / one
    epi = x >= cubic.r
    return int(epi.sum()), int(((x >= cubic.l) & ~epi).sum())


def _one(n, input_bits, extra=""):
    return f'[datapath]\ninput_bits = {input_bits}\n[[material]]\nname = "a"\nn = {n}\n{extra}'


@pytest.mark.parametrize("n,variant", [(1, "interp"), (2, "interp"), (5, "interp"), (45, "tuned"),
                                       (120.5, "minimax"), (1000, "minzero"), (1e4, "interp")])
def test_zone_codes_count_what_the_metrics_measure(n, variant):
    cu = fit(n, variant)
    for bits in (2, 5, 9, 14, 17, 20):
        counts = zone_codes(cu, bits - 1)
        assert (counts["epicentre"], counts["blooming"]) == _zone_counts(cu, bits), bits


@pytest.mark.parametrize("n,extra", [(1, ""), (5, ""), (45, ""), (45, 'variant = "tuned"\n'), (1000, ""),
                                     (1e4, ""), (60, "q = 0.9\ng = 0.8\n")])
def test_too_few_zone_codes_na_and_no_code_refused_with_the_fewest_input_bits(n, extra):
    cu = plan(parse_scene(_one(n, 32, extra), "z.toml")).cubics[0][1]
    fewest = next(b for b in range(2, 33) if min(_zone_counts(cu, b)) >= MIN_ZONE_CODES)
    p = plan(parse_scene(_one(n, fewest, extra), "z.toml"))
    codes = np.arange(p.cfg.x_sat.one + 1)
    y = output_codes(p.cfg, p.rom, np.zeros_like(codes), codes) / p.cfg.out.one
    errors = zone_errors(codes / p.cfg.x_sat.one, y, cu.n, cu.r, cu.l).as_dict()
    assert all(np.isfinite(v) for v in errors.values()), errors
    assert p.undefined == ({},)
    assert fewest > 2
    # One bit fewer: a zone holds a few codes, too few for its metrics, which are n/a; the unit is built.
    epi, bloom = _zone_counts(cu, fewest - 1)
    zone, count = ("epicentre", epi) if epi <= bloom else ("blooming", bloom)
    assert 0 < count < MIN_ZONE_CODES
    short = plan(parse_scene(_one(n, fewest - 1, extra), "z.toml"))
    [undefined] = short.undefined
    metrics = {"epicentre": {"epicentre_abs", "epicentre_rel"}, "blooming": {"blooming_abs"}}
    assert metrics[zone] <= set(undefined) <= metrics["epicentre"] | metrics["blooming"]
    why = undefined[sorted(metrics[zone])[0]]
    assert f"the {zone} zone" in why and f"fewer than the {MIN_ZONE_CODES}" in why, why
    assert f"holds {count} input code" in why and f"at input_bits = {fewest - 1}," in why, why
    assert why.endswith(f"input_bits >= {fewest} gives it enough"), why
    # A zone without any code: refused, with the input that gives every zone enough.
    empty = max(b for b in range(2, fewest) if min(_zone_counts(cu, b)) == 0)
    epi, bloom = _zone_counts(cu, empty)
    zone, count = ("epicentre", epi) if epi <= bloom else ("blooming", bloom)
    with pytest.raises(SceneError) as e:
        plan(parse_scene(_one(n, empty, extra), "z.toml"))
    msg = str(e.value)
    assert msg.startswith("z.toml: datapath.input_bits: material 'a' "), msg
    assert f"the {zone} zone" in msg and f"at least {MIN_ZONE_CODES} input codes" in msg, msg
    assert f"not {count} at input_bits = {empty};" in msg and msg.endswith(f"fix: input_bits >= {fewest}")
    assert plan(parse_scene(_one(n, empty + 1, extra), "z.toml")).undefined != ({},)


def test_zone_rule_names_the_first_material_short_of_codes():
    text = ('[datapath]\ninput_bits = 9\n[[material]]\nname = "rubber"\nn = 5\n'
            '[[material]]\nname = "chrome"\nn = 1000\n[[material]]\nname = "mirror"\nn = 10000\n')
    with pytest.raises(SceneError, match=r"material 'chrome' \(n = 1000\).*input_bits >= 14$"):
        plan(parse_scene(text, "z.toml"))


def test_zone_rule_always_has_a_fix():
    # The largest n a fit takes still has enough codes at the widest input.
    for variant in VARIANTS:
        cu = fit(MAX_N, variant)
        assert min(zone_codes(cu, MAX_INPUT_BITS - 1).values()) >= MIN_ZONE_CODES, variant
    # at 23 bits the epicentre holds 3 codes: its metrics are n/a, with the fix
    [undefined] = plan(parse_scene(_one(MAX_N, 23), "z.toml")).undefined
    assert re.match(r"the epicentre zone \(x >= 0.999999\) .* input_bits >= 24 gives it enough$",
                    undefined["epicentre_rel"]), undefined
    # at 19 bits the blooming zone holds no code: refused, with the same fix
    with pytest.raises(SceneError, match=r"\(n = 1e\+06\): the blooming zone \(.*\) .* "
                                         r"fix: input_bits >= 24$"):
        plan(parse_scene(_one(MAX_N, 19), "z.toml"))


def test_zone_rule_documented(root):
    doc = (root / "docs" / "scenes.md").read_text()
    example = re.search(r"^`(scenes/coarse\.toml: datapath\.input_bits: [^`]*)`", doc, re.M).group(1)
    with pytest.raises(SceneError) as e:
        plan(parse_scene(_one(5, 2), "scenes/coarse.toml"))
    assert str(e.value) == example
    assert f"fewer than {MIN_ZONE_CODES} codes" in doc
    head, counts, accepted = re.search(r"^\| `n` \|(.*)\|\n\|[-| ]*\|\n\| every metric defined from `input_bits` \|(.*)\|"
                                       r"\n\| accepted from `input_bits` \|(.*)\|$", doc, re.M).groups()
    for n, bits, least in zip(head.split("|"), counts.split("|"), accepted.split("|")):
        n = float(n.strip().replace("10^4", "1e4"))
        assert plan(parse_scene(_one(n, int(bits)), "z.toml")).undefined == ({},)
        assert plan(parse_scene(_one(n, int(bits) - 1), "z.toml")).undefined != ({},)   # n/a, built
        assert plan(parse_scene(_one(n, int(least)), "z.toml")).undefined != ({},)
        with pytest.raises(SceneError, match="datapath.input_bits"):
            plan(parse_scene(_one(n, int(least) - 1), "z.toml"))


def test_a_budget_with_every_width_it_would_choose_is_checked_not_searched():
    widths = "[datapath]\ncoef_frac = 10\nx2_frac = 24\nx3_frac = 24\nproduct_frac = 18\n"
    mat = '[[material]]\nname = "p"\nn = 45\n'
    sc = parse_scene(widths + '[budget]\ntotal_abs = "fit + 0.01"\n' + mat, "checked.toml")
    assert sc.budget_checked and str(sc.budget["total_abs"]) == "fit + 0.01"
    p = plan(sc)       # planned at the given widths: nothing is searched
    assert (p.cfg.a.frac_bits, p.cfg.x2.frac_bits, p.cfg.x3.frac_bits, p.cfg.pa.frac_bits) == (10, 24, 24, 18)
    # without a budget, the same widths
    bare = plan(parse_scene(widths + mat, "bare.toml"))
    assert bare.cfg == p.cfg and not bare.scene.budget_checked
    # some of the widths but not all: refused as before, naming one given
    with pytest.raises(SceneError, match=r"datapath\.coef_frac: cannot be given with a \[budget\]"):
        parse_scene('[datapath]\ncoef_frac = 10\n[budget]\ntotal_abs = "fit + 0.01"\n' + mat, "some.toml")
    # no widths: searched, which plan() leaves to hw.cost.plan_scene
    searched = parse_scene('[budget]\ntotal_abs = "fit + 0.01"\n' + mat, "searched.toml")
    assert not searched.budget_checked
    with pytest.raises(SceneError, match="needs the circuit's cost"):
        plan(searched)
