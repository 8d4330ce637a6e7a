"""The report page: one self-describing HTML file from :func:`cubispec.report.build.build_report`'s
dictionary, carrying its images inside it.

The page has no reference to anything outside itself: the CSS is inline and
every image is a PNG data URI, so the one file can be mailed, archived or
opened with no network and nothing beside it. ``report.json`` lists the
images (:func:`image_entries`) with their digests, and names them per
section (``materials[i].plots``, ``render.image``, ``stability.plot``).
"""

import base64
import hashlib
import html
import struct

from cubispec.model.verdicts import FRONT_RULE, MEETS, REFUSED, VERDICTS
from cubispec.tools.targets import RESOURCE_KEYS, parse_target
from cubispec.analysis.claims import METRICS
from cubispec.report.cost import AXES
from cubispec.report.headline import headline_lines
from cubispec.report.plots import point_numbers

__all__ = ["render_html", "image_entries"]


_CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 3px 6px; text-align: right; vertical-align: top; }
th { background: #eee; } td.l, th.l { text-align: left; }
tr.front td { background: #fff6d0; } tr.scene td { font-weight: bold; }
img { max-width: 100%; height: auto; border: 1px solid #ddd; margin: 0.3em 0; }
.note { color: #555; font-size: 0.85em; } code { background: #f4f4f4; padding: 0 2px; }
.bad { color: #a00; } .good { color: #070; }
#headline ul { margin: 0.4em 0 0.8em; padding-left: 1.2em; } #headline li { margin: 0.15em 0; }
"""


def _esc(v):
    return html.escape(str(v), quote=True)


def _sentence(text):
    """``text`` with its first letter upper case."""
    return text[:1].upper() + text[1:]


def _png_size(png):
    """``(width, height)`` from a PNG's header chunk."""
    if png[:8] != b"\x89PNG\r\n\x1a\n" or png[12:16] != b"IHDR":
        raise ValueError("not a PNG")
    return struct.unpack(">II", png[16:24])


def image_entries(images):
    """What ``report.json`` says of each image the page carries: ``images`` maps a name to PNG bytes.

    Returns
    -------
    list of dict
        Per image ``name`` (the ``id`` of its ``img`` element is
        ``img-<name>``), ``width`` and ``height`` in pixels, ``bytes`` and
        ``sha256`` of the PNG, so that the data URI on the page can be checked
        against it.
    """
    out = []
    for name, png in images.items():
        w, h = _png_size(png)
        out.append({"name": name, "width": w, "height": h, "bytes": len(png),
                    "sha256": hashlib.sha256(png).hexdigest()})
    return out


def _img(images, name, alt):
    png = images[name]
    w, h = _png_size(png)
    data = base64.b64encode(png).decode("ascii")
    return (f"<p><img id=\"img-{_esc(name)}\" width=\"{w}\" height=\"{h}\" alt=\"{_esc(alt)}\" "
            f"src=\"data:image/png;base64,{data}\"></p>")


def _num(v, fmt=".4g"):
    return "-" if v is None else format(v, fmt)


def _pct(v):
    return "-" if v is None else f"{100 * v:.2f} %"


def _time(s):
    if s is None:
        return "-"
    for unit, f in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if s >= f:
            return f"{s / f:.3g} {unit}"
    return f"{s / 1e-12:.3g} ps"


def _machine_text(m):
    return (f"{m['cpu']}, {m['cpus']} CPU(s), Python {m['python']}, numpy {m['numpy']}, "
            f"{m['threads']} thread per numpy function")


def _time_spread(row):
    t, spread = row["time_per_eval_s"], row.get("time_spread_s")
    if t is None or not spread or spread[0] == spread[1]:
        return _time(t)
    return f"{_time(t)}<br><span class=\"note\">{_time(spread[0])} .. {_time(spread[1])}</span>"


def _table(head, rows, classes=None):
    out = ["<table><tr>" + "".join(f"<th class=\"l\">{_esc(h)}</th>" if i == 0 else f"<th>{_esc(h)}</th>"
                                   for i, h in enumerate(head)) + "</tr>"]
    for k, row in enumerate(rows):
        cls = f" class=\"{classes[k]}\"" if classes and classes[k] else ""
        out.append(f"<tr{cls}>" + "".join(f"<td class=\"l\">{c}</td>" if i == 0 else f"<td>{c}</td>"
                                          for i, c in enumerate(row)) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _material_html(sec, images):
    parts = [f"<h3 id=\"m{sec['index']}\">{_esc(sec['name'])}: n = {sec['n']:g}, variant {_esc(sec['variant'])}</h3>",
             f"<p>Zones: epicentre x &ge; r = {sec['zones']['r']:.6f}, blooming {sec['zones']['l']:.6f} &le; x &lt; r. "
             f"The scene's cubic: a = {sec['scene_cubic']['a']:.6g}, b = {sec['scene_cubic']['b']:.6g}, "
             f"c = {sec['scene_cubic']['c']:.6g}, 0 below x = {sec['scene_cubic']['cutoff']:.6f}. "
             "Rows on the Pareto front (time, whole-range max abs) are highlighted; # is the row's number "
             "in the Pareto plot. A time is the median of its measurements, with the least and the greatest "
             f"below it. The front's rule (the legend's): {_esc(FRONT_RULE)}. The front column names, for a "
             "row off the front, the rows that dominate it, and for every row the rows whose time ties with "
             "its own.</p>"]
    numbers = point_numbers(sec)
    head = ["#", "method", "whole max abs", "epicentre max rel", "blooming max abs", "mean abs", "time / result",
            "front", "measured on", "notes"]
    rows, classes = [], []
    for row in sec["rows"]:
        e = row["errors"] or {}
        na = row.get("undefined") or {}
        notes = [row.get("note") or ""]
        notes += [f"{k} n/a: {why}" for k, why in na.items() if k in ("epicentre_rel", "blooming_abs")]
        if row.get("widths"):
            notes.append(row["widths"])
        if row.get("time_note"):
            notes.append("timing: " + row["time_note"])
        if row["kind"] == "hardware":
            notes.append(f"{row['results_per_s'] / 1e6:.4g} M results/s, latency {row['latency_cycles']} cycles = "
                         f"{_time(row['latency_s'])}; clock: {row['clock_source']}")
        ties = [str(numbers.get(t, t)) for t in row.get("ties_with", [])]
        beaten = [str(numbers.get(t, t)) for t in row.get("dominated_by", [])]
        front = ("yes" if row.get("on_front") else f"no: dominated by #{', #'.join(beaten)}" if beaten else "")
        front += f" (time ties with #{', #'.join(ties)})" if ties else ""
        rows.append([str(numbers.get(row["id"], "-")), _esc(row["label"]), _num(e.get("total_abs")),
                     "n/a" if "epicentre_rel" in na else _pct(e.get("epicentre_rel")),
                     "n/a" if "blooming_abs" in na else _num(e.get("blooming_abs")), _num(e.get("mean_abs")),
                     _time_spread(row),
                     _esc(front), _esc(row.get("grid", "-")),
                     "<br>".join(_esc(s) for s in notes if s)])
        classes.append(" ".join(c for c in ("front" if row.get("on_front") else "",
                                            "scene" if row.get("scene_variant") else "") if c))
    parts.append(_table(head, rows, classes))
    p = sec["plots"]
    parts += [_img(images, p["pareto"], f"Pareto plot of {sec['name']}: error against time per result"),
              _img(images, p["curves"], f"curves of {sec['name']}: x^n and its substitutes"),
              _img(images, p["errors"], f"error curves of {sec['name']}")]
    return "\n".join(parts)


def _structures_cell(case, allowance):
    parts = []
    for name, entry in case.get("structures", {}).items():
        chk = entry.get("wide_input", {})
        if not chk.get("ok"):
            parts.append(f"{_esc(name)}: <span class=\"bad\">{REFUSED}</span>")
            continue
        ok = chk["quant_err"] <= allowance
        parts.append(f"{_esc(name)}: <span class=\"{'good' if ok else 'bad'}\">{chk['quant_err']:.2g}</span>"
                     + (" (exact path)" if chk.get("int64") else ""))
    return "<br>".join(parts) or "-"


def _stability_html(stab, images):
    parts = ["<h2 id=\"stability\">Stability</h2>",
             f"<p>Budget ({_esc(stab.get('budget_source', 'given'))}): {stab['budget']:g} whole-range absolute error on top of the float fit's error (the "
             "fixed-point unit may differ from the float unit by at most this on every input code), and the "
             "input-quantization floor must be under it too. Reference: "
             + f"mpmath {_esc(stab['mpmath'])}, {stab['mp_digits']} digits."
             + " The input floor is the largest change of x^n over one input step, 1 - (1 - 2^-w)^n at x = 1 "
               "(x^n - (x - h)^n grows with x); a round-to-nearest input halves the step. x2/x3 bits are measured "
               "with the golden model at the input width the floor needs (the fewest meeting the budget), next "
               "to the rule of thumb 2 log2 n + 8 + log2(1e-3 / budget).</p>"]
    parts.append("<ul>" + "".join(f"<li>{_esc(s)}</li>" for s in stab["breaks"]) + "</ul>")
    head = ["case", "coef rel err (normwise)", "componentwise", "cond", "max |a|,|b|,|c|", "k", "q1, q2, q3",
            "input floor", "input bits needed", "x2/x3 bits (measured / est.)", "scene widths: max |fixed - float|",
            "structures, scene widths, input widened", "verdict"]
    rows = []
    for c in stab["cases"]:
        if "fits" not in c:
            rows.append([_esc(c["label"])] + ["-"] * 11 + [f"<span class=\"bad\">{_esc(c['message'])}</span>"])
            continue
        f = c["fits"][c["variant"]]
        sc = c["scene_config"]
        sh = c["shifted"]
        verdict = (f"<span class=\"good\">{MEETS}</span>" if c["status"] == MEETS
                   else f"<span class=\"bad\">{_esc(c['message'])}</span>")
        if c.get("notes"):
            verdict += "<br><span class=\"note\">" + "<br>".join(_esc(s) for s in c["notes"]) + "</span>"
        rows.append([
            _esc(c["label"]), _num(f.get("normwise_rel"), ".2e"), _num(f.get("componentwise_rel"), ".2e"),
            _num(f.get("cond"), ".3g"), _num(c["direct"]["max_abs_coef"], ".4g"), str(sh["k"]),
            f"{sh['q1']:.4g}, {sh['q2']:.4g}, {sh['q3']:.4g}",
            f"{c['input']['floor']:.3g} at {c['input']['scene_frac']} bits",
            f"{c['input']['frac_needed']} ({c['input']['frac_needed_round_to_nearest']} rounded)",
            f"{_num(c['widths']['x23_frac'], 'd')} / {c['widths']['estimate']['x23_frac']}",
            _num(sc.get("quant_err"), ".3g") if sc.get("ok") else REFUSED, _structures_cell(c, stab["budget"]),
            verdict])
    parts.append(_table(head, rows))
    if stab.get("edges"):
        erows = []
        for e in stab["edges"]:
            codes = ", ".join(f"{r['code']} ({_esc(r['what'])}) \u2192 {r['exact']}" for r in e["codes"])
            erows.append([_esc(e["material"]), codes,
                          "exact only (numpy refuses)" if e["int64"] else "numpy = exact",
                          "<span class=\"good\">ok</span>" if e["ok"] else
                          "<span class=\"bad\">" + _esc("; ".join(e["problems"])) + "</span>"])
        parts.append("<h3>Edge input codes (the scene's unit)</h3>")
        parts.append(_table(["material", "code \u2192 output", "paths", "verdict"], erows))
    if stab.get("plot"):
        parts.append(_img(images, stab["plot"], "stability: coefficient magnitudes, conditioning and widths against n"))
    return "\n".join(parts)


def _claims_html(cl):
    desc = {k: d for k, d, _, _ in METRICS}
    parts = ["<h2 id=\"claims\">The paper's claims</h2>",
             f"<p>Variant 1 (interp) at n = {cl['n']:g}, Q = {cl['q']:g}, G = 1/18: a = {cl['cubic']['a']:.6g}, "
             f"b = {cl['cubic']['b']:.6g}, c = {cl['cubic']['c']:.6g} (from <code>analysis/claims.py</code>).</p>"]
    rows = []
    for c in cl["claims"]:
        m = c["measured"]
        if isinstance(m, dict):
            best = min(m.items(), key=lambda kv: abs(kv[1] - 17.0))
            shown = f"closest ratio {best[1]:.1f}x ({_esc(desc.get(best[0], best[0]))})"
        elif m is None:
            shown = "no dip in [l, r]"
        elif c["id"] == "blooming_monotone":
            shown = f"dips to {m:.4f} at x = {c['dip_x']:.5f}"
        elif c["id"] == "epicentre_rel":
            shown = _pct(m)
        else:
            shown = f"{m:.4f}"
        ok = c["verdict"] == "holds"
        limit = {"epicentre_rel": f"&le; {_pct(c['limit'])}",
                 "blooming_monotone": f"monotone on [l, r], down to G = {c['limit']:.4f}",
                 "seventeen": "a ratio of about 17 (16.5 .. 17.5)"}.get(c["id"], f"&le; {c['limit']:g}")
        rows.append([_esc(c["claim"]), limit, shown,
                     f"<span class=\"{'good' if ok else 'bad'}\">{_esc(c['verdict'])}</span>"])
    parts.append(_table(["claim", "paper's bound", "measured", "verdict"], rows))
    ns = list(cl["ratios"])
    head = ["metric"] + [h for m in ns for h in (f"cubic, n = {float(m):g}", "Schlick", "ratio")]
    rrows = []
    for key, *_ in METRICS:
        cells = [_esc(desc[key])]
        for m in ns:
            v = cl["ratios"][m][key]
            cells += [_num(v["cubic"], ".3g"), _num(v["schlick"], ".3g"), _num(v["ratio"], ".2f")]
        rrows.append(cells)
    parts.append("<h3>&ldquo;17 times smaller error than Schlick's function&rdquo;</h3>")
    parts.append(_table(head, rrows))
    near = cl.get("about_17") or []
    parts.append("<p>" + (f"At n = {cl['n']:g} the ratio is about 17 under: " + ", ".join(_esc(desc[k]) for k in near)
                          if near else f"At n = {cl['n']:g} no metric gives a ratio of about 17 (16.5 .. 17.5).")
                 + f" Schlick's own epicentre max relative error is {_pct(cl['schlick_epicentre_rel'])}, "
                   "which may be where the figure comes from.</p>")
    crow = [[_esc(desc[k]), ", ".join(f"{h:.3g}" for h in hits) or "none"] for k, hits in cl["crossings"].items()]
    parts.append("<p>The exponents n in [4, 1e4] at which each metric's ratio would be exactly 17:</p>")
    parts.append(_table(["metric", "n with ratio 17"], crow))
    return "\n".join(parts)


def _resources_html(hw):
    """The unit's measured resources (in its target's cell names), or why there are none."""
    if hw.get("assumed"):
        return ("<p>Every hardware number above is <b>assumed from clock_mhz</b>, not measured: "
                f"{_esc(hw['clock_source'])}.</p>")
    res = hw.get("resources")
    if not res:
        return "<p>Resources: not measured (the clock was given, not read from a synthesis result).</p>"
    need = hw.get("dsp18_needed")
    fpga, device = parse_target(hw.get("target"), key="target")
    return (f"<p>Resources (Yosys {fpga.synth_pass} of the unit alone, from the same synthesis): "
            + ", ".join(f"{fpga.labels[key]} {res.get(key, 0)}" for key in RESOURCE_KEYS) + "."
            + (f" {_sentence(fpga.dsp_shape(device).need_text(need))}." if need is not None else "") + "</p>")


def _cost_html(cost, images):
    """The error-against-hardware-cost section: its chart and its table."""
    fpga, device = parse_target(cost.get("target"), key="target")
    how = (f"resources from Yosys {fpga.synth_pass} of each unit alone (seed-independent; only the scene's unit "
           "is also placed and routed)" if cost["measured"] else
           f"<b>not synthesised</b>: DSP blocks are the {fpga.dsp_shape(device).label} blocks that the "
           f"product widths need by the tiling "
           "rule of docs/sweeps.md, and logic cells are not known")
    parts = ["<h2 id=\"cost\">Error against hardware cost</h2>",
             f"<p>Each of the report's golden-model width sets as a unit: the {_esc(cost['error'])} against its DSP "
             f"blocks, its block RAMs, its logic cells ({fpga.logic_label}) and its latency; {how}. Rows on a cost's "
             "Pareto front (the front's rule with the cost in place of the time: no other unit is at least as accurate "
             "for at most that cost, and more accurate or cheaper) are marked with that cost.</p>"]
    logic = ("lut", "carry", "ff")
    head = ["#", "unit", "structure", "worst max abs", "DSP", fpga.labels["bram"], *(fpga.labels[c] for c in logic),
            "latency (cycles)",
            "on the front of"]
    rows, classes = [], []
    for k, pt in enumerate(cost["points"], 1):
        res = pt["resources"] or {}
        on = [axis for axis, _ in AXES if pt["id"] in cost["fronts"][axis]]
        rows.append([str(k), _esc(pt["label"]), _esc(pt["structure"]), _num(pt["error"]), str(pt["dsp"]),
                     "-" if pt["bram"] is None else str(pt["bram"]), *(str(res[c]) if c in res else "-" for c in logic), str(pt["latency"]),
                     _esc(", ".join(on))])
        classes.append("front" if on else "")
    parts.append(_table(head, rows, classes))
    if cost.get("plot"):
        parts.append(_img(images, cost["plot"], "worst error against DSP blocks, logic cells and latency"))
    return "\n".join(parts)


def _formal_html(formal):
    """The formal proof's verdict, as one paragraph."""
    if formal is None:
        return ("<p>Formal proof of the stream protocol: not run for this report "
                "(<code>cubispec prove</code>, run by <code>cubispec demo</code>; docs/formal.md).</p>")
    checks = ", ".join(f"{c['properties']} {c['kind']} to {c['depth']} cycles {'passed' if c['passed'] else 'FAILED'}"
                       f" ({c['seconds']:.1f} s)" for c in formal["checks"])
    return (f"<p>Formal proof of the stream protocol (<code>cubispec prove</code>, {_esc(formal['solver'])}; "
            f"docs/formal.md): <b>{_esc(formal['verdict'])}</b>. {_esc(checks)}.</p>")


def render_html(report, images):
    """The report page (a string) from :func:`build_report`'s dictionary.

    Parameters
    ----------
    report : dict
        What ``report.json`` holds; its image names refer to ``images``.
    images : dict
        PNG bytes by image name; each is put into the page as a data URI.
    """
    hw = report["hardware"]
    title = f"cubispec report: {report['scene']}"
    mats = report["materials"]
    body = [f"<h1>{_esc(title)}</h1>"]
    if report.get("headline"):
        body.append("<div id=\"headline\"><ul>" + "".join(f"<li>{_esc(s)}</li>" for s in headline_lines(report["headline"]))
                    + "</ul></div>")
    body += [f"<p>{len(mats)} material(s). Every number on this page is in <code>report.json</code> beside it. "
            f"Generated by <code>cubispec report</code> in {report['seconds']:.1f} s with "
            + ", ".join(f"{_esc(d)} {_esc(v)}" for d, v in report["tools"].items()) + "."
            + (" Its phases (wall, CPU seconds): " + ", ".join(
                f"{_esc(k)} {v['seconds']:.1f} s ({v['cpu_seconds']:.1f} s CPU{', ' + _esc(v['note']) if v.get('note') else ''})"
                for k, v in report["phases"].items()) + "." if report.get("phases") else "") + "</p>",
            "<p>Contents: " + ", ".join(f"<a href=\"#m{m['index']}\">{_esc(m['name'])}</a>" for m in mats)
            + (", <a href=\"#cost\">error against hardware cost</a>" if report.get("cost") else "")
            + (", <a href=\"#render\">rendered spheres</a>" if "render" in report else "")
            + (", <a href=\"#stability\">stability</a>" if "stability" in report else "")
            + (", <a href=\"#claims\">the paper's claims</a>" if "claims" in report else "") + ".</p>",
            "<h2>The unit</h2>",
            f"<p>Datapath: {_esc(report['widths'])}; output rounding {_esc(report['datapath'].get('out_rounding'))} "
            f"(coefficients {_esc(report['datapath']['coef_rounding'])}), structure "
            f"{_esc(report['datapath']['structure'])}.</p>",
            f"<p>Hardware: {hw['multiplier_stages']} register stage(s) per multiplier, latency "
            f"{hw['latency_cycles']} cycles, one result per clock; clock {hw['clock_mhz']:g} MHz "
            f"({_esc(hw['clock_source'])}): {hw['results_per_s'] / 1e6:.4g} M results/s, "
            f"{_time(hw['time_per_result_s'])} per result, latency {_time(hw['latency_s'])}; "
            f"{hw['register_bits']} register bits, ROM {hw['rom_bits']} bits.</p>",
            _resources_html(hw),
            _formal_html(report.get("formal")),
            "<h2>How it is measured</h2>",
            "<p>Errors against x^n (float64 pow) with <code>model.metrics.zone_errors</code>, the zones from the "
            "material's Q and G: the float rows on <code>metrics.dense_grid</code> (2^16 + 1 points over the zone "
            "region, 2^14 below it; its means weighted by <code>metrics.interval_weights</code>, i.e. over [0, 1]), "
            "the golden-model rows on every input code from 0 to 1.0 (each code weighing the same). The "
            "exact row's errors are 0 by definition; the Pareto plot places it at its float64 rounding error against "
            "long-double pow.</p>",
            f"<p>Run time: software rows timed on {_esc(_machine_text(report['timing']['machine']))}: "
            f"{report['timing']['repeats']} measurements per row, each of a batch of {report['timing']['batch']} "
            f"inputs run as many times over as it takes to last at least {report['timing']['min_measurement_s']:g} s, "
            "every method measured once per round, in turn (so that the machine's busy spells fall on all alike), "
            "divided by the evaluations (numpy, vectorised; the exact Python-int golden path, used where int64 "
            f"cannot hold the widths, on {report['timing']['exact_path_batch']} inputs). The tables give the median "
            "and, below it, the least and greatest measurement; the Pareto plot draws them as error bars. "
            "The hardware row: time per result = 1 / clock. Its errors are the golden model's at the "
            "scene's widths: the RTL is proven bit-equal to the golden model on every input code "
            "(<code>cubispec sim --exhaustive</code>, run by <code>cubispec demo</code>; not re-run here).</p>",
            "<h2 id=\"verdicts\">Verdicts</h2>",
            "<p>Every verdict on this page (and of <code>cubispec demo</code>, <code>stability</code>, "
            "<code>widths</code>, <code>sim</code> and <code>prove</code>) means one thing:</p>",
            "<dl class=\"verdicts\">" + "".join(f"<dt>{_esc(w)}</dt><dd>{_esc(m)}</dd>" for w, m in VERDICTS.items())
            + "</dl>",
            "<h2>Materials</h2>"]
    body += [_material_html(sec, images) for sec in mats]
    if report.get("cost"):
        body.append(_cost_html(report["cost"], images))
    if "render" in report:
        rr = report["render"]
        body.append("<h2 id=\"render\">Rendered spheres</h2>")
        body.append(f"<p>Blinn-Phong, {rr['size']}x{rr['size']} per sphere, orthographic view "
                    f"{_esc(tuple(round(v, 3) for v in rr['view']))}, light {_esc(tuple(round(v, 3) for v in rr['light']))}: "
                    "exact x^n on the float N.H; the golden model on the input codes of N.H (rounded to nearest); "
                    "Schlick. The difference images are |substitute - exact| of the specular term, each on its own "
                    "colour scale, read off the colour bar beside it.</p>")
        body.append(_img(images, rr["image"], "rendered spheres and their differences from exact x^n"))
        body.append(_table(["material", "max |cubic - exact|", "max |Schlick - exact|", "mean |cubic - exact|",
                            "mean |Schlick - exact|"],
                           [[_esc(m["name"]), _num(m["max_diff_fixed"]), _num(m["max_diff_schlick"]),
                             _num(m["mean_diff_fixed"]), _num(m["mean_diff_schlick"])] for m in rr["materials"]]))
    if "stability" in report:
        body.append(_stability_html(report["stability"], images))
    if "claims" in report:
        body.append(_claims_html(report["claims"]))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{_esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            + "\n".join(body) + "\n</body>\n</html>\n")
