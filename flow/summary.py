"""What a scene's fixed-point unit does: codes, formats and zone errors per material."""

import numpy as np

from cubispec.model.golden import output_codes
from cubispec.model.metrics import zone_errors

__all__ = ["unit_outputs", "material_rows", "summary_markdown"]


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


def summary_markdown(plan, rows):
    """A short Markdown summary of a scene's unit."""
    cfg = plan.cfg
    powers = f"x2 {cfg.x2_format!r}, x3 {cfg.x3_format!r}, " if cfg.structure == "direct" else ""
    lines = [f"# cubispec summary: {plan.scene.path}", "",
             f"Datapath ({cfg.structure} form): input {cfg.x!r}, {powers}"
             f"coefficients {cfg.a!r}/{cfg.b!r}/{cfg.c!r}, products "
             f"{cfg.product_format('a')!r}/{cfg.product_format('b')!r}/{cfg.product_format('c')!r}, "
             f"sum {cfg.sum_format!r}, output {cfg.out!r} (full scale {cfg.full_scale}); "
             f"docs/fixed-point.md gives every step.", "",
             "## Coefficients and codes", "",
             "| # | material | n | variant | a | b | c | cutoff | code a | code b | code c | cutoff code | c adjust |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f, c = r["fit"], r["codes"]
        lines.append(f"| {r['index']} | {r['name']} | {r['n']:g} | {r['variant']} | {f['a']:.6g} | {f['b']:.6g} | "
                     f"{f['c']:.6g} | {f['cutoff']:.6f} | {c['a']} | {c['b']} | {c['c']} | {c['cutoff']} | "
                     f"{c['adjust']} |")
    lines += ["", "## Errors against x^n, every input code (fixed point; float cubic in brackets)", "",
              "| material | epicentre max abs | epicentre max rel | blooming max abs | whole max abs | mean abs |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        e, fe = r["errors"], r["float_errors"]
        cells = [f"{e[k]:.4g} ({fe[k]:.4g})" if k != "epicentre_rel" else f"{100 * e[k]:.2f} % ({100 * fe[k]:.2f} %)"
                 for k in ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs", "mean_abs")]
        lines.append(f"| {r['name']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
