"""Errors by kind: a bad ``UnitSpec`` (or something else passed where one is
needed) is a bug of cubispec's own code, a ``TypeError`` or ``ValueError``;
never ``ConfigError``, which the command line reports as the user's bad input
(exit 2)."""

import pytest

from cubispec.model.errors import ConfigError
from cubispec.model.scene import parse_scene, plan
from cubispec.model.unit import UnitSpec, require_spec
from util import run_main

SCENE = '[datapath]\ninput_bits = 9\n[[material]]\nname = "a"\nn = 45\n'


@pytest.fixture(scope="module")
def spec():
    return plan(parse_scene(SCENE, "u.toml")).unit


def test_require_spec_raises_type_error(spec):
    assert require_spec(spec) is spec
    for bad in (42, None, "unit", spec.cfg):
        with pytest.raises(TypeError, match="a unit must be described by a UnitSpec, not") as e:
            require_spec(bad)
        assert not isinstance(e.value, ConfigError)


@pytest.mark.parametrize("changes,kind,match", [
    ({"cfg": "cfg"}, TypeError, "cfg must be a DatapathConfig"),
    ({"rom": [1, 2]}, TypeError, "rom must be a Rom"),
    ({"multiplier_stages": 1.5}, TypeError, r"multiplier_stages must be an integer in 0 \.\. 4, not 1.5"),
    ({"multiplier_stages": True}, TypeError, "multiplier_stages must be an integer"),
    ({"multiplier_stages": 5}, ValueError, r"multiplier_stages must be an integer in 0 \.\. 4, not 5"),
    ({"prune": 1}, TypeError, "prune must be True or False"),
    ({"user_bits": 65}, ValueError, r"user_bits must be an integer in 0 \.\. 64, not 65"),
    ({"user_bits": "3"}, TypeError, "user_bits must be an integer"),
    # Which families have a primitive is the target registry's to say, when the
    # unit is built (tests/hw/test_mult18x18d.py); the model checks a name.
    ({"dsp": "No Such"}, ValueError, "dsp must be 'inferred' or the name of an FPGA family, not 'No Such'"),
    ({"target": 5}, TypeError, "target must be a string or None, not 5"),
    ({"dsp": "ecp5", "multiplier_stages": 2}, ValueError, "dsp = 'ecp5' needs the timed schedule"),
])
def test_a_bad_unit_spec_is_a_bug_not_bad_input(spec, changes, kind, match):
    fields = {"cfg": spec.cfg, "rom": spec.rom, "multiplier_stages": spec.multiplier_stages,
              "prune": spec.prune, "user_bits": spec.user_bits, "dsp": spec.dsp, **changes}
    with pytest.raises(kind, match=match) as e:
        UnitSpec(**fields)
    assert not isinstance(e.value, ConfigError)


def test_a_rom_of_another_configuration_is_a_value_error(spec):
    other = plan(parse_scene(SCENE.replace("n = 45", "n = 5"), "v.toml"))
    with pytest.raises(ValueError, match="same DatapathConfig") as e:
        UnitSpec(spec.cfg, other.rom)
    assert not isinstance(e.value, ConfigError)


def test_the_command_line_does_not_call_a_bug_bad_input(tmp_path, monkeypatch):
    # A bug (our own code passing a non-UnitSpec) escapes main with its
    # traceback (exit 1 for a user), never the one line and exit 2 of bad input.
    import cubispec.cli.eval as eval_cmd
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    monkeypatch.setattr(eval_cmd, "plan_of", lambda path: require_spec(42))
    res = run_main(["eval", scene, "--codes", "-"], stdin="0 1\n")
    assert res.returncode != 2
    assert res.escaped is not None and "TypeError: a unit must be described by a UnitSpec, not 42" in res.escaped
