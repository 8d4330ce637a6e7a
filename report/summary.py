"""``summary.md`` of ``cubispec demo``: per material the fit, the codes and the errors."""

__all__ = ["summary_markdown"]


def summary_markdown(plan, rows, accuracy=None):
    """A short Markdown summary of a scene's unit: ``rows`` from
    :func:`cubispec.analysis.measure.material_rows`; with ``accuracy``
    (:func:`~cubispec.analysis.measure.rtl_accuracy` of a proof), the errors
    are those measured on the simulated RTL's outputs."""
    cfg = plan.cfg
    powers = cfg.plugin.formats_text(cfg)
    powers = f"{powers}, " if powers else ""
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
    if accuracy is None:
        source = "the golden model's (no proof has run)"
    elif accuracy["equal"]:
        source = ("measured on the output codes the simulated RTL delivered (exhaustive Verilator proof), "
                  "equal to the golden model's prediction")
        rows = [{**r, "errors": m["measured"]} for r, m in zip(rows, accuracy["materials"])]
    else:
        source = ("measured on the output codes the simulated RTL delivered, which DIFFER from the golden "
                  "model's prediction")
        rows = [{**r, "errors": m["measured"]} for r, m in zip(rows, accuracy["materials"])]
    lines += ["", "## Errors against x^n, every input code (fixed point; float cubic in brackets)", "",
              f"The fixed-point errors are {source}.", "",
              "| material | epicentre max abs | epicentre max rel | blooming max abs | whole max abs | mean abs |",
              "|---|---|---|---|---|---|"]
    notes = []
    for r in rows:
        e, fe, na = r["errors"], r["float_errors"], r.get("undefined", {})
        cells = ["n/a" if k in na else
                 f"{e[k]:.4g} ({fe[k]:.4g})" if k != "epicentre_rel" else f"{100 * e[k]:.2f} % ({100 * fe[k]:.2f} %)"
                 for k in ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs", "mean_abs")]
        lines.append(f"| {r['name']} | " + " | ".join(cells) + " |")
        notes += [f"n/a: {r['name']} {k}: {why}" for k, why in na.items()]
    if notes:
        lines += [""] + [f"- {s}" for s in notes]
    return "\n".join(lines) + "\n"
