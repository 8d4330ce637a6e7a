"""The fixed-point unit measured on every input code: per material its fit, codes and zone
errors against x^n, from the golden model (:func:`material_rows`) or from the output codes a
simulated RTL unit delivered (:func:`rtl_accuracy`).
"""

import math

import numpy as np

from cubispec.model.golden import output_codes
from cubispec.model.metrics import code_errors, zone_errors

__all__ = ["unit_outputs", "material_rows", "measured_errors", "rtl_accuracy"]


def unit_outputs(cfg, rom, index):
    """(x values, y values) of material ``index`` at every input code 0 .. 1.0.

    Codes above 1.0 saturate to 1.0 and add nothing. Uses the numpy path when
    the configuration fits int64, the exact path otherwise.
    """
    codes = np.arange(cfg.x_sat.one + 1, dtype=np.int64)
    y = output_codes(cfg, rom, index, codes)
    return codes / cfg.x_sat.one, y / cfg.out.one


def material_rows(plan):
    """One dictionary per material: fit, codes, and the unit's errors against x^n
    on every input code (the golden model streamed in blocks,
    :func:`~cubispec.model.metrics.code_errors`)."""
    cfg, rom = plan.cfg, plan.rom
    rows = []
    for i, ((name, cubic), codes) in enumerate(zip(plan.cubics, rom.materials)):
        fixed, ideal = code_errors(cfg, rom, i, cubic.n, cubic.r, cubic.l, ideal=cubic.unit)
        rows.append({
            "index": i, "name": name, "n": cubic.n, "variant": cubic.variant,
            "fit": {"a": cubic.a, "b": cubic.b, "c": cubic.c, "cutoff": cubic.cutoff,
                    "r": cubic.r, "l": cubic.l, "q": cubic.q, "g": cubic.g},
            "codes": {"a": codes.a, "b": codes.b, "c": codes.c, "cutoff": codes.cutoff,
                      "adjust": codes.adjust},
            "errors": fixed.as_dict(),
            "float_errors": ideal.as_dict(),
        })
    return rows


def measured_errors(plan, material, x, outputs):
    """Per material, the zone errors against x^n of the output codes a
    simulated unit delivered: ``outputs[i]`` for input ``(material[i], x[i])``.

    The same codes (every input code 0 .. 1.0, each exactly once) and the same
    metrics as :func:`material_rows`, so a unit that delivers the golden codes
    has exactly the golden model's errors.

    Raises
    ------
    ValueError
        If the stimulus does not hold every such code of a material exactly once.
    """
    cfg, one = plan.cfg, plan.cfg.x_sat.one
    material, x, outputs = (np.asarray(a) for a in (material, x, outputs))
    out = []
    for i, (name, cubic) in enumerate(plan.cubics):
        sel = (material == i) & (x <= one)
        order = np.argsort(x[sel], kind="stable")
        codes, y = x[sel][order], outputs[sel][order]
        if codes.size != one + 1 or np.any(codes != np.arange(one + 1)):
            raise ValueError(f"material {i}: the stimulus must hold every input code 0 .. {one} exactly once")
        got = zone_errors(codes / one, y.astype(np.float64) / cfg.out.one, cubic.n, cubic.r, cubic.l)
        out.append({"index": i, "name": name, "errors": got.as_dict()})
    return out


def _same(a, b):
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and isinstance(b[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


def rtl_accuracy(plan, material, x, outputs, rows=None):
    """The accuracy of a simulated unit, measured on what it delivered
    (:func:`measured_errors`), next to the golden model's prediction
    (:func:`material_rows`, or ``rows`` when already computed).

    Returns
    -------
    dict
        ``materials`` (per material ``measured``, ``predicted`` and ``equal``)
        and ``equal``: every measured error is the predicted one.
    """
    rows = material_rows(plan) if rows is None else rows
    mats = [{"index": m["index"], "name": m["name"], "measured": m["errors"], "predicted": r["errors"],
             "equal": _same(m["errors"], r["errors"])}
            for m, r in zip(measured_errors(plan, material, x, outputs), rows)]
    return {"measured_on": "the output codes the simulated RTL delivered, every input code 0 .. 1.0 of every material",
            "equal": all(m["equal"] for m in mats), "materials": mats}
