"""What a unit costs, from the pipeline the RTL builds (``hw/pipeline.py``).

One function, :func:`unit_cost`, gives the cost facts that sweeps
(``analysis/sweep.py``) and the width search (``analysis/widths.py``) compare:

``multipliers``
    how many multipliers the datapath has, and each one's operand widths;
``dsp18``
    DSP blocks needed, by the tiling rule of the unit's target's block
    (:meth:`~cubispec.tools.targets.base.DspShape.blocks`; 18 x 18 on the
    default target, hence the key's name);
``register_bits``
    pipeline flip-flops (valid bits and the ROM read register included);
``rom_bits``
    coefficient ROM bits (0 for one material);
``latency``
    clock cycles from input to output.

The DSP rule (documented in ``docs/sweeps.md``): the unit's target's DSP
block (:func:`~cubispec.hw.schedule.dsp_shape`; the default target's is
18 x 18 *signed*) takes an unsigned operand of ``w``
bits as ``w + 1`` bits (a zero sign bit) and a signed one as ``w``; a
multiplier with operands of ``wa`` and ``wb`` such bits is tiled with
``ceil(wa / 18) * ceil(wb / 18)`` blocks
(:meth:`~cubispec.tools.targets.base.DspShape.blocks`). It is a simple, conservative count
(a tool may do better with 17-bit unsigned lower limbs, or build a small
constant multiplier in LUTs). A multiplier with a constant operand
(one-material scenes) counts no block in the timed schedule
(``multiplier_stages = 4``), which builds it from the constant's signed
digits in adders, and its tiling in the others, where synthesis decides;
``const_multipliers`` says how many there are.
"""

from cubispec.model.errors import ConfigError
from cubispec.model.scene import Scene, SceneError, announce_undefined, load_scene, plan
from cubispec.model.widths import search
from cubispec.model.unit import INFERRED
from cubispec.tools.targets import dsp_modes, parse_target
from cubispec.hw.pipeline import pipeline
from cubispec.hw.schedule import dsp_shape


__all__ = ["unit_cost", "cost_key", "search_cost", "plan_scene", "COST_ORDER"]

#: The order costs are compared in by the width search: fewer DSP blocks
#: first, then fewer register bits, then fewer ROM bits.
COST_ORDER = ("dsp18", "register_bits", "rom_bits")


def unit_cost(spec):
    """The cost facts of the unit ``spec`` (a :class:`~cubispec.model.unit.UnitSpec`),
    a dictionary with stable keys, from :func:`cubispec.hw.pipeline.pipeline`.
    An assertion of the RTL is a bug of cubispec and surfaces as one."""
    st = pipeline(spec)
    cfg = spec.cfg
    muls = st.multipliers
    # The timed schedule builds a product by a constant from its signed digits
    # in adders (hw.schedule.Timed.mul): it needs no DSP block.
    shape = dsp_shape(spec)
    per = [0 if m.constant and spec.schedule == "timed" else shape.blocks(m.widths, m.signed) for m in muls]
    return {
        "structure": cfg.structure,
        "multipliers": len(muls),
        "const_multipliers": sum(1 for m in muls if m.constant),
        "multiplier_widths": " ".join(f"{m.name}:{m.widths[0]}x{m.widths[1]}" for m in muls),
        "max_operand_width": max((max(m.widths) for m in muls), default=0),
        "dsp18": sum(per),
        "register_bits": st.register_bits,
        "rom_bits": st.rom_bits,
        "latency": st.latency,
    }


def cost_key(facts):
    """The tuple the width search minimises (:data:`COST_ORDER`)."""
    return tuple(facts[k] for k in COST_ORDER)


def search_cost(plan):
    """``(key, facts)`` of ``plan``'s unit: the cost the width search minimises."""
    facts = unit_cost(plan.unit)
    return cost_key(facts), facts


def plan_scene(scene, progress=None):
    """The :class:`~cubispec.model.scene.Plan` of ``scene`` (a
    :class:`~cubispec.model.scene.Scene`, or the path of a scene file): its
    own widths or, with a ``[budget]``, the cheapest widths and structure by
    this circuit's cost (:func:`search_cost`) that meet it.

    Raises
    ------
    ConfigError
        A bad scene (a ``hardware.dsp`` that no target provides, a
        ``hardware.target`` that no family has, or the primitive of another
        family than the target's, included),
        or a budget no widths meet (one line naming why).
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    dsp = scene.hardware["dsp"]
    if dsp not in dsp_modes():
        raise SceneError(f"{scene.path}: hardware.dsp: must be one of {', '.join(map(repr, dsp_modes()))}, "
                         f"not {dsp!r}")
    try:
        target, _ = parse_target(scene.hardware["target"])
    except ConfigError as e:
        raise SceneError(f"{scene.path}: {e}") from None
    if dsp not in (INFERRED, target.family):
        raise SceneError(f"{scene.path}: hardware.dsp: {dsp!r} is the primitive of another family than "
                         f"hardware.target's {target.title}; must be {INFERRED!r} or {target.family!r}")
    if scene.budget and not scene.budget_checked:
        return announce_undefined(search(scene, search_cost, progress=progress).plan, progress)
    return plan(scene, progress=progress)
