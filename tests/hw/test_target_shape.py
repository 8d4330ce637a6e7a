"""The unit follows its target's DSP block: the timed schedule's limbs and the
DSP count come from ``UnitSpec.target``'s shape, and the outputs stay the
golden model's (a made-up family with a 12 x 12 block, registered for the test)."""

from math import ceil

import pytest

from cubispec.hw.cost import plan_scene, unit_cost
from cubispec.hw.schedule import dsp_shape
from cubispec.hw.unit import SpecularUnit, pipeline
from cubispec.hw.verilog import verilog_text
from cubispec.model.errors import ConfigError
from cubispec.model.scene import parse_scene, plan
from cubispec.tools import targets
from cubispec.tools.targets.base import DspShape
from test_rtl import check_results, edge_codes, random_items
from util import check_protocol, drive, operand_registers

SCENE = """
[datapath]
input_bits = 12
output_bits = 10
[hardware]
multiplier_stages = 4
{target}
[[material]]
name = "dull"
n = 5
[[material]]
name = "shiny"
n = 45
"""

SMALL = 12


class _Toy(type(targets.default_target())):
    # Everything of the default family but its name and a 12 x 12 signed block.
    family = "toy"
    title = "Toy"
    default = False
    dsp = DspShape(SMALL, SMALL, signed=True)
    vendor_dsp = None


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setitem(targets.TARGETS, "toy", _Toy())
    return f"toy-{_Toy.devices[0]}"


def _unit(target):
    line = f'target = "{target}"' if target else ""
    return plan(parse_scene(SCENE.format(target=line), "toy.toml")).unit


def test_the_limbs_follow_the_targets_block(toy):
    default, small = _unit(None), _unit(toy)
    assert dsp_shape(small) == DspShape(SMALL, SMALL, True) and dsp_shape(default) == targets.default_target().dsp
    wide = operand_registers(verilog_text(default))
    narrow = operand_registers(verilog_text(small))
    assert max(wide) > SMALL, "the scene must have operands wider than the toy block, or it tests nothing"
    assert narrow and max(narrow) <= SMALL
    assert len(narrow) > len(wide)        # narrower limbs: more partial products


def test_the_dsp_count_follows_the_targets_block(toy):
    spec = _unit(toy)
    expected = 0
    for m in pipeline(spec).multipliers:
        wa, wb = (w + (0 if s else 1) for w, s in zip(m.widths, m.signed))     # a sign bit for unsigned operands
        expected += ceil(wa / SMALL) * ceil(wb / SMALL)
    assert unit_cost(spec)["dsp18"] == expected
    assert unit_cost(spec)["dsp18"] > unit_cost(_unit(None))["dsp18"]


def test_a_unit_on_the_toy_block_gives_the_golden_outputs(toy):
    unit = SpecularUnit(_unit(toy))
    items = edge_codes(unit.cfg, unit.rom) + random_items(unit.cfg, unit.rom, 300, seed=7)
    trace = drive(unit, items, p_valid=0.8, p_ready=0.7, resets=((40, 2),), seed=3)
    check_results(unit, items, trace)
    check_protocol(unit, trace)


def test_a_scene_with_an_unknown_target_or_another_familys_primitive_is_refused(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENE.format(target='target = "nosuch-1k"'))
    with pytest.raises(ConfigError, match=r"bad\.toml: hardware\.target must be one of .*, not 'nosuch-1k'"):
        plan_scene(bad)


def test_another_familys_primitive_is_refused(toy, tmp_path):
    bad = tmp_path / "mixed.toml"
    default = targets.default_target().family
    bad.write_text(SCENE.format(target=f'target = "{toy}"\ndsp = "{default}"'))
    with pytest.raises(ConfigError, match=rf"mixed\.toml: hardware\.dsp: '{default}' is the primitive of another "
                                          rf"family than hardware\.target's Toy; must be 'inferred' or 'toy'"):
        plan_scene(bad)


def test_an_unknown_target_reaching_the_hardware_is_a_bug():
    spec = _unit(None).replace(target="nosuch-1k")
    with pytest.raises(ValueError, match="hardware.target must be one of") as e:
        verilog_text(spec)
    assert not isinstance(e.value, ConfigError)
