"""The fit check (``hw/cost.py``: ``unit_fit``, ``plan_scene``, ``search_cost``): a unit that
needs more DSP blocks, flip-flops or ROM bits than its target's device has is refused before
synthesis in one line naming what it needs against what the device has; the width search ranks
such units after every unit that fits. The counts are checked against an independent tiling."""

import math
from dataclasses import replace

import pytest

from cubispec.hw.cost import plan_scene, retarget, search_cost, unit_fit
from cubispec.hw.pipeline import pipeline
from cubispec.model.errors import ConfigError
from cubispec.model.scene import load_scene
from cubispec.tools.targets import TARGETS, target_names

from tests.util import ROOT

DEFAULT = ROOT / "scenes/default.toml"


def _mac16_blocks(spec):
    """SB_MAC16 blocks of the unit's real products: each port 16 bits of either signedness, so
    a multiplier of wa x wb bits takes ceil(wa / 16) * ceil(wb / 16); a constant product takes
    none in the timed schedule (it is adders)."""
    return sum(math.ceil(m.widths[0] / 16) * math.ceil(m.widths[1] / 16) for m in pipeline(spec).multipliers
               if not (m.constant and spec.schedule == "timed"))


def test_the_default_scene_is_refused_on_the_up5k_in_one_line():
    scene = retarget(load_scene(DEFAULT), "ice40-up5k")
    spec = replace(scene, hardware={**scene.hardware, "target": None})   # the same unit, not yet checked
    need = _mac16_blocks(plan_scene(spec).unit.replace(target="ice40-up5k"))
    assert need > TARGETS["ice40"].capacity["up5k"].dsp == 8
    with pytest.raises(ConfigError) as e:
        plan_scene(DEFAULT, target="ice40-up5k")
    assert str(e.value) == (f"{DEFAULT}: {need} SB_MAC16 against 8 on ice40-up5k; "
                            f'try structure = "shifted" or fewer materials')


def test_the_default_scene_shifted_fits_the_up5k():
    s = load_scene(DEFAULT)
    p = plan_scene(replace(s, datapath={**s.datapath, "structure": "shifted"}), target="ice40-up5k")
    assert unit_fit(p.unit) is None and _mac16_blocks(p.unit) <= 8


@pytest.mark.parametrize("name", [n for n in target_names() if not n.startswith("ice40-up5k")])
def test_the_default_scene_fits_every_other_target(name):
    """The issue's rule: the default scene fits each target or is refused in one line; only the
    UP5K (8 SB_MAC16) is too small for it."""
    p = plan_scene(DEFAULT, target=name)
    assert unit_fit(p.unit) is None and p.unit.target == name


def test_another_familys_primitive_becomes_inferred_and_is_said():
    said = []
    p = plan_scene(DEFAULT, target="nexus-LIFCL-40", progress=said.append)
    assert p.unit.dsp == "inferred" and any("'ecp5' is another family's primitive" in m for m in said)
    assert plan_scene(DEFAULT, target="ecp5-45k").unit.dsp == "ecp5"


def test_a_bad_target_is_one_line():
    with pytest.raises(ConfigError, match=r"^--target must be one of .*, not 'ice40-up9k'$"):
        plan_scene(DEFAULT, target="ice40-up9k")


def test_flip_flops_and_rom_bits_are_checked_too():
    p = plan_scene(DEFAULT)
    spec = p.unit.replace(target="ice40-up5k")
    facts = {"structure": "shifted", "dsp18": 1, "register_bits": 5281, "rom_bits": 0}
    assert unit_fit(spec, facts) == ("5281 flip-flops against 5280 on ice40-up5k; try a smaller multiplier_stages "
                                     "or narrower widths")
    facts.update(register_bits=10, rom_bits=30 * 4096 + 1)
    assert unit_fit(spec, facts) == (f"{30 * 4096 + 1} ROM bits against 30 SB_RAM40_4K of 4096 bits on "
                                     "ice40-up5k; try fewer materials")
    facts.update(rom_bits=30 * 4096, dsp18=9)
    assert unit_fit(spec, facts) == "9 SB_MAC16 against 8 on ice40-up5k; try fewer materials"   # already shifted
    # a device without DSP blocks builds its multipliers in the fabric: no DSP refusal
    assert unit_fit(p.unit.replace(target="ice40-hx8k"), {**facts, "dsp18": 99}) is None


def test_a_vendor_primitive_on_a_device_without_its_block_is_refused(tmp_path):
    p = plan_scene(DEFAULT)
    facts = {"structure": "shifted", "dsp18": 0, "register_bits": 10, "rom_bits": 0}
    assert unit_fit(p.unit.replace(target="ice40-hx8k", dsp="ice40"), facts) == (
        "dsp = 'ice40' instantiates SB_MAC16 blocks and ice40-hx8k has none; try dsp = 'inferred'")
    assert unit_fit(p.unit.replace(target="ice40-up5k", dsp="ice40"), facts) is None
    assert unit_fit(p.unit.replace(target="ice40-hx8k", dsp="inferred"), facts) is None
    scene = tmp_path / "hx8k.toml"
    scene.write_text('[hardware]\ntarget = "ice40-hx8k"\ndsp = "ice40"\n[[material]]\nname = "m"\nn = 45\n')
    with pytest.raises(ConfigError, match=r": dsp = 'ice40' instantiates SB_MAC16 blocks and ice40-hx8k has none"):
        plan_scene(scene)


def test_the_search_ranks_a_misfit_after_every_fit():
    s = load_scene(DEFAULT)
    big = plan_scene(replace(s, hardware={**s.hardware, "dsp": "inferred"}))
    fits, _ = search_cost(big)
    misfit, facts = search_cost(replace(big, scene=retarget(big.scene, "ice40-up5k")))
    assert misfit[0] == math.inf and misfit[1:] == tuple(facts[k] for k in ("dsp18", "register_bits", "rom_bits"))
    assert fits < misfit and all(isinstance(v, int) for v in fits)
