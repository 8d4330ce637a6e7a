"""Scene files: defaults as documented, every bad scene refused with file, key and reason."""

import re
import tomllib

import pytest

from cubispec.model.errors import ConfigError
from cubispec.model.scene import DEFAULTS, SceneError, load_scene, parse_scene, plan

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
            if isinstance(value, str):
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
    "n below 1": ('[[material]]\nname = "a"\nn = 0.5\n', "material[0].n", ">= 1"),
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
