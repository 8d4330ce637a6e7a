"""The timed schedule on every DSP shape a family has: per-side limbs (16 x 16
with per-operand signedness, 18 x 18, 25 x 18, 27 x 18), soft multipliers,
and adders split at a carry-chain limit; each unit against the golden model
(made-up families, registered for the test)."""

import re

import pytest

from cubispec.hw.cost import unit_cost
from cubispec.hw.unit import SpecularUnit, pipeline
from cubispec.hw.verilog import verilog_text
from cubispec.model.scene import parse_scene, plan
from cubispec.tools import targets
from cubispec.tools.targets.base import DspShape
from test_rtl import check_results, edge_codes, random_items
from util import check_protocol, drive, operand_registers

SCENE = """
[datapath]
input_bits = {bits}
output_bits = 10
structure = "{structure}"
[hardware]
multiplier_stages = 4
target = "{target}"
[[material]]
name = "dull"
n = 5
[[material]]
name = "shiny"
n = 45
[[material]]
name = "mirror"
n = 1000
"""

#: name -> the shape of a made-up family.
SHAPES = {
    "mac16": DspShape(16, 16, signed=False),
    "dsp48e1": DspShape(25, 18, signed=True),
    "dsp48e2": DspShape(27, 18, signed=True),
    "soft9": DspShape(9, 9, signed=True, soft=True),
    "soft12u": DspShape(12, 12, signed=False, soft=True, bare_bits=16),    # the iCE40 HX8K's
    "carry6": DspShape(18, 18, signed=True, carry_bits=6),
    "mac16c5": DspShape(16, 16, signed=False, carry_bits=5),
}


def _toy(name, shape):
    base = type(targets.default_target())
    return type(f"_Toy_{name}", (base,), {"family": f"toy{name}", "title": f"Toy {name}", "default": False,
                                          "dsp": shape, "vendor_dsp": None})()


@pytest.fixture
def family(request, monkeypatch):
    name = request.param
    t = _toy(name, SHAPES[name])
    monkeypatch.setitem(targets.TARGETS, t.family, t)
    return t


def _unit(target, structure="direct", bits=14):
    return plan(parse_scene(SCENE.format(target=target, structure=structure, bits=bits), "toy.toml")).unit


def _check(spec, seed):
    unit = SpecularUnit(spec)
    items = edge_codes(unit.cfg, unit.rom) + random_items(unit.cfg, unit.rom, 300, seed=seed)
    trace = drive(unit, items, p_valid=0.8, p_ready=0.7, resets=((40, 2),), seed=seed)
    check_results(unit, items, trace)
    check_protocol(unit, trace)


@pytest.mark.parametrize("family", list(SHAPES), indirect=True)
@pytest.mark.parametrize("structure", ["direct", "horner", "shifted"])
def test_every_shape_gives_the_golden_outputs(family, structure):
    _check(_unit(family.name(), structure), seed=len(structure))


def _part_widths(verilog, prefix):
    """Width of every adder part's register (``t<rank>_<prefix>*_part``) the Verilog declares."""
    return [int(hi) + 1 for hi in re.findall(rf"reg (?:signed )?\[(\d+):0\] t\d+_{prefix}\w*_part(?:_\d+)?[ ;]", verilog)]


def _sum_widths(verilog):
    return [int(hi) + 1 for hi in re.findall(r"reg (?:signed )?\[(\d+):0\] t\d+_sum_\w*[ ;]", verilog)]


@pytest.mark.parametrize("family", ["carry6"], indirect=True)
def test_the_carry_limit_splits_the_sums_and_roundings(family):
    spec = _unit(family.name())
    unlimited = spec.replace(target=targets.default_target().name())
    text, wide = verilog_text(spec), verilog_text(unlimited)
    assert max(_sum_widths(wide)) > 6, "the scene must have sums wider than the limit"
    assert not _part_widths(wide, "")
    # every part: at most carry_bits, and its carry-out
    for prefix in ("sum", "r_"):
        parts = _part_widths(text, prefix)
        assert parts and max(parts) <= 6 + 1, prefix
    assert pipeline(spec).latency > pipeline(unlimited).latency


@pytest.mark.parametrize("family", ["carry6"], indirect=True)
@pytest.mark.parametrize("structure, sums", [("direct", ("s_bc", "total")), ("horner", ("ua", "ub")),
                                             ("shifted", ("ua", "ub", "total"))])
def test_the_carry_limit_splits_the_structures_own_sums(family, structure, sums):
    """The structure's adders (p.add), not only the products': each in parts
    of at most carry_bits (and a carry-out) on a limited family, one adder
    on an unlimited one (whose Verilog has no part of them)."""
    spec = _unit(family.name(), structure)
    text = verilog_text(spec)
    wide = verilog_text(spec.replace(target=targets.default_target().name()))
    for name in sums:
        parts = _part_widths(text, name)
        assert len(parts) >= 2 and max(parts) <= 6 + 1, (name, parts)
        assert not _part_widths(wide, name) and re.search(rf"reg (?:signed )?\[\d+:0\] t\d+_{name}[ ;]", wide), name


@pytest.mark.parametrize("family", ["dsp48e1"], indirect=True)
def test_an_asymmetric_block_takes_the_wide_operand_on_its_wide_port(family):
    spec = _unit(family.name(), bits=16)
    ops = operand_registers(verilog_text(spec))
    assert max(ops) > 18, "some limb must use the 25-bit port"
    assert max(ops) <= 25


@pytest.mark.parametrize("family", ["mac16"], indirect=True)
def test_a_block_of_per_operand_signedness_takes_16_bit_unsigned_limbs(family):
    spec = _unit(family.name(), bits=16)
    ops = operand_registers(verilog_text(spec))
    assert max(ops) == 16


@pytest.mark.parametrize("family", ["soft9", "soft12u"], indirect=True)
def test_a_soft_shape_uses_no_dsp_block(family):
    spec = _unit(family.name())
    assert unit_cost(spec)["dsp18"] == 0
    ops = operand_registers(verilog_text(spec))
    assert ops and max(ops) == family.dsp.limb_bits      # unsigned operands: the widest unsigned limb


def test_the_shape_fields_are_checked_and_the_reference_width_defaults_to_the_block():
    assert DspShape(18, 18, True).baseline_bits == 18 and DspShape(16, 16, False).baseline_bits == 16
    assert DspShape(12, 12, True, soft=True, bare_bits=18).baseline_bits == 18
    assert DspShape(25, 18, True).side_limbs(0) == (24, 25) and DspShape(25, 18, True).side_limbs(1) == (17, 18)
    assert DspShape(16, 16, False).side_limbs(1) == (16, 16)
    assert DspShape(12, 12, True, soft=True).blocks((30, 30), (True, True)) == 0
    assert DspShape(25, 18, True).label == "25x18"
    assert DspShape(18, 18, True).need_text(3) == ("the product widths need 3 18x18 DSP block(s) by the tiling rule "
                                                   "of docs/sweeps.md")
    assert DspShape(12, 12, False, soft=True).need_text(0) == ("its products are soft 12x12 limbs in the fabric "
                                                               "(no DSP block)")
    for bad in ({"carry_bits": 1}, {"carry_bits": True}, {"bare_bits": 0}, {"soft": 1}):
        with pytest.raises(ValueError, match=f"{next(iter(bad))} must be"):
            DspShape(18, 18, True, **bad)
