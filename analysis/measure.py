"""The fixed-point unit measured on every input code: per material its fit, codes and zone
errors against x^n (from the golden model).
"""

import numpy as np

from cubispec.model.golden import output_codes
from cubispec.model.metrics import zone_errors

__all__ = ["unit_outputs", "material_rows"]


def unit_outputs(cfg, rom, index):
    """(x values, y values) of material ``index`` at every input code 0 .. 1.0.

    Codes above 1.0 saturate to 1.0 and add nothing. Uses the numpy path when
    the configuration fits int64, the exact path otherwise.
    """
    codes = np.arange(cfg.x_sat.one + 1, dtype=np.int64)
    y = output_codes(cfg, rom, index, codes)
    return codes / cfg.x_sat.one, y / cfg.out.one


def material_rows(plan):
    """One dictionary per material: fit, codes, and the unit's errors against x^n."""
    cfg, rom = plan.cfg, plan.rom
    rows = []
    for i, ((name, cubic), codes) in enumerate(zip(plan.cubics, rom.materials)):
        x, y = unit_outputs(cfg, rom, i)
        fixed = zone_errors(x, y, cubic.n, cubic.r, cubic.l)
        ideal = zone_errors(x, cubic.unit(x), cubic.n, cubic.r, cubic.l)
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
