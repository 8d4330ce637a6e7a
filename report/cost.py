"""Error against hardware cost: the report's units side by side, for the engineer who picks one.

The units are the report's golden-model width sets (:func:`cubispec.report.build._width_plans`):
the scene's own, its fraction bits moved by each delta, and the scene in each
other structure. Per unit:

``error``
    the worst whole-range max abs error over the scene's materials (the
    golden model on every input code: the unit's own outputs, which the
    exhaustive proof shows the RTL equals);
``bram``
    the target's block RAMs after its Yosys synthesis (a segmented
    structure's table), or ``None`` without a synthesis (listed in the
    page's table, not an axis of the chart);
``dsp``
    the target's DSP blocks after its Yosys synthesis (``MULT18X18D`` after
    ``synth_<family>`` on the default target), or without a synthesis the
    DSP blocks of the target that the product widths need
    (:func:`cubispec.hw.cost.unit_cost`), labelled so;
``logic``
    LUTs + carry cells (as many LUTs as one stands for) + flip-flops after
    Yosys (:meth:`~cubispec.tools.targets.base.Target.logic_cells`: LUT4 +
    2 x CCU2C + FF, a CCU2C carry cell being two LUT4s and their carry), or
    ``None`` without a synthesis;
``latency``
    clock cycles from input to output (:func:`cubispec.hw.pipeline.pipeline`).

Resources come from Yosys alone (:func:`cubispec.tools.targets.flow.unit_resources`):
they do not depend on the placement seed, so no unit but the scene's is placed
and routed. Each axis has its own Pareto front of (cost, error), costs being
exact counts, under the one rule of every front (:data:`cubispec.model.verdicts.FRONT_RULE`).
"""

from cubispec.model.verdicts import FRONT_RULE
from cubispec.tools.targets import default_target, parse_target
from cubispec.tools.targets.flow import unit_resources
from cubispec.hw.cost import unit_cost
from cubispec.hw.verilog import verilog_text
from cubispec.report.front import pareto_front

__all__ = ["AXES", "axes", "logic_cells", "unit_costs", "fronts_line"]


def axes(fpga):
    """The cost axes on the target ``fpga``: key, what the axis shows."""
    return (("dsp", f"DSP blocks ({fpga.labels['dsp']})"), ("logic", f"logic cells: {fpga.logic_label}"),
            ("latency", "latency (clock cycles)"))


#: The cost axes on the default target.
AXES = axes(default_target())


def logic_cells(resources, target=None):
    """The logic cells of a resource record on ``target`` (``"<family>-<device>"``;
    default: the default target), such as LUT4 + 2 x CCU2C + FF."""
    return parse_target(target, key="target")[0].logic_cells(resources)


def _resources(unit, synth, progress, label, target):
    if not synth:
        return None
    return unit_resources(verilog_text(unit), "specular", target=target, cached_only=synth == "cached",
                          progress=progress, label=label)


def unit_costs(width_plans, sections, synth, scene_resources=None, progress=None, target=None):
    """The cost chart's points and fronts.

    Parameters
    ----------
    width_plans : list
        ``[(id, label, plan or None, refusal)]`` (refused ones are left out).
    sections : list of dict
        The report's material sections: each unit's rows give its errors.
    synth : True, False or "cached"
        Run Yosys for each unit's resources (cached), only look them up, or
        neither.
    scene_resources : dict, optional
        The scene's unit's resources, when its synthesis is already at hand.
    progress : callable or None
        Called with one-line messages (``None``: silent).
    target : str or None
        ``"<family>-<device>"`` the units are synthesised for (default: the
        default target).

    Returns
    -------
    dict
        ``target`` (the target string), ``points`` (per unit ``id``,
        ``label``, ``structure``, ``error``, ``dsp``, ``dsp_source``,
        ``logic``, ``resources``, ``latency``, ``register_bits``) and
        ``fronts`` (per axis of :data:`AXES`, the ids on its front).
    """
    fpga, device = parse_target(target, key="target")
    target = fpga.name(device)
    points = []
    for rid, label, p, _ in width_plans:
        if p is None:
            continue
        facts = unit_cost(p.unit)
        res = scene_resources if rid == "fixed-scene" and scene_resources else None
        if res is None:
            res = _resources(p.unit, synth, progress, label, target)
        errors = [row["pareto_error"] for sec in sections for row in sec["rows"] if row["id"] == rid]
        points.append({
            "id": rid, "label": label, "structure": p.cfg.structure, "error": max(errors),
            "dsp": facts["dsp18"] if res is None else res["dsp"],
            "dsp_source": (f"{fpga.dsp_shape(device).label} blocks the product widths need (tiling rule, "
                           f"not synthesised)" if res is None
                           else f"{fpga.labels['dsp']} after Yosys {fpga.synth_pass}"),
            "bram": None if res is None else res["bram"],
            "logic": None if res is None else fpga.logic_cells(res), "resources": res,
            "latency": facts["latency"], "register_bits": facts["register_bits"],
        })
    fronts = {}
    for axis, _ in AXES:
        front, _ = pareto_front([(pt["id"], None if pt[axis] is None else (pt[axis],) * 3, pt["error"])
                                 for pt in points])
        fronts[axis] = front
    return {"target": target, "axes": [list(a) for a in axes(fpga)],
            "dsp_shape": fpga.dsp_shape(device).label,
            "error": "worst whole-range max abs error over the materials", "points": points,
            "fronts": fronts, "front_rule": FRONT_RULE + " (here with the cost in place of the time)",
            "measured": all(pt["resources"] is not None for pt in points)}


def fronts_line(cost):
    """One line of the cost chart's fronts: ``hardware cost fronts (worst error): DSP ...; ...``."""
    by_id = {p["id"]: p for p in cost["points"]}
    parts = []
    for axis, _ in AXES:
        ids = cost["fronts"][axis]
        parts.append(f"{axis} " + (", ".join(f"{by_id[i]['label'].removeprefix('golden model, ')} "
                                              f"({by_id[i][axis]}, {by_id[i]['error']:.4g})" for i in ids)
                                   if ids else "not measured"))
    return "hardware cost fronts (cost, worst error): " + "; ".join(parts)
