"""The fixed-point unit measured on every input code: per material its fit, codes and zone
errors against x^n, from the golden model (:func:`material_rows`) or from the output codes a
simulated RTL unit delivered (:func:`rtl_accuracy` of an exhaustive proof).
"""

import math

from cubispec.model.metrics import code_errors, defined

__all__ = ["material_rows", "rtl_accuracy"]


def material_rows(plan):
    """One dictionary per material: fit, codes, and the unit's errors against x^n
    on every input code (the golden model streamed in blocks,
    :func:`~cubispec.model.metrics.code_errors`). A metric whose zone holds
    too few codes is ``None`` in ``errors`` and ``float_errors``, its reason
    in ``undefined`` (``{metric: reason}``, :attr:`~cubispec.model.scene.Plan.undefined`)."""
    cfg, rom = plan.cfg, plan.rom
    rows = []
    for i, ((name, cubic), codes, undefined) in enumerate(zip(plan.cubics, rom.materials, plan.undefined)):
        fixed, ideal = code_errors(cfg, rom, i, cubic.n, cubic.r, cubic.l, ideal=cubic.unit)
        rows.append({
            "index": i, "name": name, "n": cubic.n, "variant": cubic.variant,
            "fit": {"a": cubic.a, "b": cubic.b, "c": cubic.c, "cutoff": cubic.cutoff,
                    "r": cubic.r, "l": cubic.l, "q": cubic.q, "g": cubic.g},
            "codes": {"a": codes.a, "b": codes.b, "c": codes.c, "cutoff": codes.cutoff,
                      "adjust": codes.adjust},
            "errors": defined(fixed.as_dict(), undefined),
            "float_errors": defined(ideal.as_dict(), undefined),
            "undefined": dict(undefined),
        })
    return rows


def _same(a, b):
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and isinstance(b[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


def rtl_accuracy(plan, measured, predicted):
    """The accuracy of a simulated unit, measured on what it delivered, next
    to the golden model's prediction.

    Parameters
    ----------
    plan : Plan
    measured, predicted : sequence of ZoneErrors
        Per material, the errors of the output codes the unit delivered on
        every input code ``0 .. 1.0`` and of the golden model's codes
        (:attr:`cubispec.sim.result.SimResult.measured` and ``predicted``
        of an exhaustive proof).

    Returns
    -------
    dict
        ``materials`` (per material ``measured``, ``predicted`` and ``equal``)
        and ``equal``: every measured error is the predicted one.
    """
    mats = [{"index": i, "name": name, "measured": m.as_dict(), "predicted": p.as_dict(),
             "equal": _same(m.as_dict(), p.as_dict())}
            for i, ((name, _), m, p) in enumerate(zip(plan.cubics, measured, predicted))]
    return {"measured_on": "the output codes the simulated RTL delivered, every input code 0 .. 1.0 of every material",
            "equal": all(m["equal"] for m in mats), "materials": mats}
