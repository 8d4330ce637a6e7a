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

The fit rule, :func:`unit_fit`, compares these facts with the device of the
unit's target (:class:`~cubispec.tools.targets.base.Capacity`): a scene that
names its target is refused by :func:`plan_scene` when its unit does not fit,
the synthesis commands refuse it before running a tool, and the width search
(:func:`search_cost`) ranks it after every unit that fits.
"""

from dataclasses import replace

from cubispec.model.errors import ConfigError
from cubispec.model.scene import Scene, SceneError, announce_undefined, load_scene, plan
from cubispec.model.widths import search
from cubispec.model.unit import INFERRED
from cubispec.tools.targets import dsp_modes, parse_target
from cubispec.hw.pipeline import pipeline
from cubispec.hw.schedule import dsp_shape


__all__ = ["unit_cost", "cost_key", "search_cost", "unit_fit", "retarget", "plan_scene", "COST_ORDER"]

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


def unit_fit(spec, facts=None):
    """Why the unit ``spec`` does not fit its target's device, in one line, or
    ``None`` when it does: the one fit rule (:func:`plan_scene` refuses such a
    unit, :func:`search_cost` ranks it after every unit that fits).

    What is known before synthesis is checked against the device's
    :class:`~cubispec.tools.targets.base.Capacity`: the family's vendor
    primitive (``dsp = "<family>"``) needs a device with its block; DSP blocks by the cost
    rule's tiling (``dsp18``; not on a device without DSP blocks, whose
    multipliers are fabric), pipeline flip-flops (``register_bits``) and the
    ROM's bits against all of the device's block RAM (``rom_bits``). LUTs
    are only known after synthesis: the flow compares them then.
    ``facts``: :func:`unit_cost` of ``spec``, when known.
    """
    target, device = parse_target(spec.target)
    cap = target.capacity[device]
    facts = unit_cost(spec) if facts is None else facts
    where = target.name(device)
    if spec.dsp == target.family and not cap.dsp:
        return (f"dsp = {spec.dsp!r} instantiates {target.labels['dsp']} blocks and {where} has none; "
                f"try dsp = {INFERRED!r}")
    if cap.dsp and facts["dsp18"] > cap.dsp:
        hint = "fewer materials" if facts["structure"] == "shifted" else 'structure = "shifted" or fewer materials'
        return f"{facts['dsp18']} {target.labels['dsp']} against {cap.dsp} on {where}; try {hint}"
    if facts["register_bits"] > cap.ff:
        return (f"{facts['register_bits']} flip-flops against {cap.ff} on {where}; try a smaller "
                f"multiplier_stages or narrower widths")
    if facts["rom_bits"] > cap.bram * cap.bram_bits:
        return (f"{facts['rom_bits']} ROM bits against {cap.bram} {target.labels['bram']} of {cap.bram_bits} bits "
                f"on {where}; try fewer materials")
    return None


def search_cost(plan):
    """``(key, facts)`` of ``plan``'s unit: the cost the width search minimises.
    A unit that does not fit its target (:func:`unit_fit`) keys after every
    unit that does (its key is led by an infinity), so that the search
    chooses one that fits wherever one meets the budget."""
    facts = unit_cost(plan.unit)
    key = cost_key(facts)
    return ((float("inf"), *key) if unit_fit(plan.unit, facts) else key), facts


def retarget(scene, target, progress=None):
    """``scene`` (a :class:`~cubispec.model.scene.Scene`) built for
    ``target`` (a command's ``--target``, ``"<family>-<device>"``) instead
    of its ``hardware.target``; a ``hardware.dsp`` naming another family's
    primitive becomes ``"inferred"``, which ``progress`` is told.

    Raises
    ------
    ConfigError
        ``--target must be one of ...``: a target no family has.
    """
    fpga, device = parse_target(target, key="--target")
    hw = {**scene.hardware, "target": fpga.name(device)}
    if hw["dsp"] not in (INFERRED, fpga.family):
        if progress is not None:
            progress(f"hardware.dsp = {hw['dsp']!r} is another family's primitive: on {fpga.name(device)} "
                     f"the unit's products are {INFERRED!r}")
        hw["dsp"] = INFERRED
    return replace(scene, hardware=hw)


def plan_scene(scene, progress=None, target=None):
    """The :class:`~cubispec.model.scene.Plan` of ``scene`` (a
    :class:`~cubispec.model.scene.Scene`, or the path of a scene file): its
    own widths or, with a ``[budget]``, the cheapest widths and structure by
    this circuit's cost (:func:`search_cost`) that meet it, on the scene's
    ``hardware.target`` or on ``target`` (a command's ``--target``: it
    replaces the scene's; a scene's ``hardware.dsp`` that names another
    family's primitive becomes ``"inferred"`` there, and ``progress`` says so).

    Raises
    ------
    ConfigError
        A bad scene (a ``hardware.dsp`` that no target provides, a
        ``hardware.target`` that no family has, or the primitive of another
        family than the target's, included), a bad ``target``, a unit that
        does not fit the device the scene or ``target`` names (:func:`unit_fit`),
        or a budget no widths meet (one line naming why).
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    said = []
    if target is not None:
        scene = retarget(scene, target, said.append)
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
        p = announce_undefined(search(scene, search_cost, progress=progress).plan, progress)
    else:
        p = plan(scene, progress=progress)
    # A scene that names its device is checked here, before any command uses
    # it; one built for the default target is checked by the commands that
    # synthesise it (analysis/synthesis.py), sparing every other command the
    # pipeline that the check builds (1.5 s on scenes/large-n.toml).
    misfit = None if scene.hardware["target"] is None else unit_fit(p.unit)
    if misfit is not None:
        raise SceneError(f"{scene.path}: {misfit}")
    for line in said if progress is not None else ():   # after the refusals: a refusal is one line alone
        progress(line)
    return p
