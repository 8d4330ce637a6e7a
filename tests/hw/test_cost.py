"""Cost facts (hw/cost.py) against the structure as built and the DSP tiling rule."""

from math import ceil

import pytest

from cubispec.hw.cost import unit_cost
from cubispec.hw.schedule import dsp_shape
from cubispec.hw.pipeline import pipeline
from cubispec.model.scene import parse_scene, plan
from cubispec.tools import targets


@pytest.mark.parametrize("widths, signed", [((16, 16), (False, False)), ((31, 16), (True, False)),
                                            ((18, 18), (True, True)), ((17, 35), (False, True))])
def test_the_default_targets_dsp_tiling(widths, signed):
    wa, wb = (w + (0 if s else 1) for w, s in zip(widths, signed))     # a sign bit for unsigned operands
    assert targets.default_target().dsp.blocks(widths, signed) == ceil(wa / 18) * ceil(wb / 18)


@pytest.mark.parametrize("structure_name, k", [("direct", 1), ("horner", 4), ("shifted", 0)])
def test_unit_cost_is_the_structures(structure_name, k):
    p = plan(parse_scene(f'[datapath]\nstructure = "{structure_name}"\n[hardware]\nmultiplier_stages = {k}\n'
                         '[[material]]\nname = "a"\nn = 45\n[[material]]\nname = "b"\nn = 300\n', "c.toml"))
    st = pipeline(p.unit)
    cost = unit_cost(p.unit)
    assert cost["structure"] == structure_name and cost["multipliers"] == len(st.multipliers)
    assert dsp_shape(p.unit) == targets.default_target().dsp
    assert cost["dsp18"] == sum(dsp_shape(p.unit).blocks(m.widths, m.signed) for m in st.multipliers)
    assert (cost["register_bits"], cost["rom_bits"], cost["latency"]) == (st.register_bits, st.rom_bits, st.latency)
    assert cost["const_multipliers"] == 0          # two materials: coefficients come from the ROM
