"""The report's headline: what the unit is, what it costs, how accurate it is, whether it was proven.

The first screen of the page and the first lines of ``cubispec report`` and
``cubispec demo`` give it (:func:`headline_lines`), from the record
:func:`headline` builds out of the report's own numbers:

``unit``
    structure, widths, multiplier stages (the depth) and latency;
``fmax``
    the measured Fmax on the scene's target and the scene's clock beside it,
    with the DSP, LUT, FF and block RAM counts of the same synthesis (or
    "assumed" when no synthesis was run or found);
``worst``
    the worst whole-range max abs error of the unit against ``x^n`` over the
    materials, and its material;
``proofs``
    the exhaustive proof's verdict (PASS / FAIL) and the formal proof's
    (PROVEN, ...), or "not run";
``cheapest``
    per material, the fastest row of the run-time front that meets the
    scene's budget (a dominated row that meets it is beaten by a front row
    at least as accurate, so the front holds the cheapest);
``better``
    what another fitting variant gives on the scene's unit (its widths and
    structure; "same unit" when its DSP blocks, register bits and latency are
    the scene's), and the unit of the cost chart that is as accurate for
    fewer DSP blocks, if one is.
"""

from dataclasses import replace

from cubispec.model.errors import ConfigError
from cubispec.model.fit import VARIANTS, zone_bounds
from cubispec.model.metrics import code_errors
from cubispec.model.scene import plan as make_plan
from cubispec.tools.targets import RESOURCE_KEYS, parse_target
from cubispec.hw.cost import unit_cost
from cubispec.analysis.netlist import record_text
from cubispec.analysis.stability import planned_widths

__all__ = ["variant_errors", "headline", "headline_lines"]

_COST_KEYS = ("dsp18", "register_bits", "latency", "multiplier_widths")


def variant_errors(plan):
    """The scene's unit with each other fitting variant: ``{variant: record}``.

    Every material takes the variant; the widths and structure are the
    plan's (:func:`cubispec.analysis.stability.planned_widths`), the
    integer bits of the coefficients as the scene says (``"auto"``: as many
    as the new codes need). A record has ``errors`` (whole-range max abs per
    material, the golden model on every input code), ``worst`` and its
    material ``worst_at``, ``cost`` (:func:`cubispec.hw.cost.unit_cost`'s
    DSP blocks, register bits, latency and multiplier widths) and
    ``same_unit``; or ``refused`` with the reason.
    """
    base = planned_widths(plan)
    own = {k: unit_cost(plan.unit)[k] for k in _COST_KEYS}
    out = {}
    for v in VARIANTS:
        if all(m.variant == v for m in plan.scene.materials):
            continue
        # tuned chooses its own levels: the scene's Q and G do not go with it
        mats = tuple(replace(m, variant=v, q=None, g=None) if v == "tuned" else replace(m, variant=v)
                     for m in base.materials)
        try:
            p = make_plan(replace(base, materials=mats))
        except ConfigError as e:
            out[v] = {"refused": str(e)}
            continue
        errors = [float(code_errors(p.cfg, p.rom, i, m.n, *_zones(p, i))[0].total_abs)
                  for i, m in enumerate(p.scene.materials)]
        worst = max(range(len(errors)), key=errors.__getitem__)
        cost = {k: unit_cost(p.unit)[k] for k in _COST_KEYS}
        out[v] = {"errors": errors, "worst": errors[worst], "worst_at": p.scene.materials[worst].name,
                  "cost": cost, "same_unit": cost == own}
    return out


def _zones(p, i):
    m = p.scene.materials[i]
    r, l, _, _ = zone_bounds(m.n, m.q, m.g)
    return r, l


def _cheapest(sections, plan, allowance):
    """Per material the fastest front row whose whole-range error meets the bound."""
    term = plan.scene.budget.get("total_abs")
    ulp = 1.0 / plan.cfg.out.one
    out = []
    for sec in sections:
        fit_err = next(r["pareto_error"] for r in sec["rows"] if r["id"] == f"cubic-{sec['variant']}")
        if term is not None:
            bound = term.threshold(ulp, fit_err)
        else:
            bound = fit_err + allowance
        ok = [r for r in sec["rows"] if r.get("on_front") and r["pareto_error"] is not None
              and r["pareto_error"] <= bound]
        best = min(ok, key=lambda r: r["time_per_eval_s"]) if ok else None
        out.append({"material": sec["name"], "n": sec["n"], "bound": bound,
                    "row": None if best is None else best["id"], "label": None if best is None else best["label"],
                    "time_s": None if best is None else best["time_per_eval_s"]})
    return out


def headline(report, plan, variants=None, allowance=1e-3, proof=None):
    """The headline record of a report (module docstring).

    Parameters
    ----------
    report : dict
        :func:`cubispec.report.build.build_report`'s record so far: its
        ``hardware``, ``materials``, ``cost`` and ``formal``.
    plan : Plan
        The scene's plan.
    variants : dict, optional
        :func:`variant_errors` of the plan (computed when not given).
    allowance : float
        The whole-range allowance on top of each fit when the scene gives no
        ``[budget] total_abs`` (the stability study's budget).
    proof : dict, optional
        The exhaustive proof's ``verdict``, ``vectors`` and ``mismatches``.
    """
    hw, mats = report["hardware"], report["materials"]
    cfg = plan.cfg
    unit = {"structure": cfg.structure, "input": repr(cfg.x), "output": repr(cfg.out),
            "coefficients": f"{cfg.a!r}/{cfg.b!r}/{cfg.c!r}", "x2": repr(cfg.x2_format), "x3": repr(cfg.x3_format),
            "products_frac": cfg.pa.frac_bits, "multiplier_stages": hw["multiplier_stages"],
            "latency_cycles": hw["latency_cycles"], "materials": len(mats)}
    fpga, device = parse_target(hw["target"], key="target")
    res = hw.get("resources")
    fmax = {"target": hw["target"], "title": f"{fpga.title}-{device}", "mhz": None if hw["assumed"] else hw["clock_mhz"],
            "scene_clock_mhz": hw["scene_clock_mhz"], "source": hw["clock_source"],
            "resources": None if not res else {k: res.get(k, 0) for k in RESOURCE_KEYS},
            "labels": {k: fpga.labels[k] for k in RESOURCE_KEYS}}
    hws = [(sec, next(r for r in sec["rows"] if r["id"] == "hardware")) for sec in mats]
    sec, row = max(hws, key=lambda t: t[1]["pareto_error"])
    worst = {"error": row["pareto_error"], "material": sec["name"], "n": sec["n"],
             "measured_on_rtl": row.get("errors_measured_on_rtl", False)}
    formal = report.get("formal")
    proofs = {"exhaustive": None if proof is None else proof["verdict"],
              "exhaustive_vectors": None if proof is None else proof.get("vectors"),
              "formal": None if formal is None else formal["verdict"],
              "netlist": hw.get("netlist")}
    term = plan.scene.budget.get("total_abs")
    budget_text = (f"the scene's [budget] total_abs = {term.text!r}" if term is not None
                   else f"fit + {allowance:g}, whole-range abs: the stability study's")
    cheapest = _cheapest(mats, plan, allowance)
    if variants is None:
        variants = variant_errors(plan)
    better = None
    scene_err = [next(r for r in s["rows"] if r["id"] == "fixed-scene")["pareto_error"] for s in mats]
    good = {v: r for v, r in variants.items() if "refused" not in r and r["worst"] < max(scene_err)}
    if good:
        v = min(good, key=lambda k: good[k]["worst"])
        i = [s["name"] for s in mats].index(worst["material"])
        better = {"variant": v, "error": good[v]["errors"][i], "instead_of": scene_err[i], "material": worst["material"],
                  "n": worst["n"], "worst": good[v]["worst"], "same_unit": good[v]["same_unit"],
                  "cost": good[v]["cost"], "scene_cost": {k: unit_cost(plan.unit)[k] for k in _COST_KEYS}}
    structure = None
    cost = report.get("cost")
    if cost:
        pts = {p["id"]: p for p in cost["points"]}
        me = pts.get("fixed-scene")
        cands = [p for p in cost["points"] if me is not None and p["id"] != "fixed-scene"
                 and p["error"] <= me["error"] and p["dsp"] < me["dsp"]]
        if cands:
            p = min(cands, key=lambda p: (p["dsp"], p["error"]))
            structure = {"id": p["id"], "label": p["label"], "structure": p["structure"], "dsp": p["dsp"],
                         "error": p["error"], "scene_dsp": me["dsp"], "scene_error": me["error"]}
    return {"unit": unit, "fmax": fmax, "worst": worst, "proofs": proofs, "budget": budget_text,
            "cheapest": cheapest, "variants": variants, "better_variant": better, "cheaper_structure": structure}


def _time(s):
    for unit, f in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if s >= f:
            return f"{s / f:.3g} {unit}"
    return f"{s / 1e-12:.3g} ps"


def headline_lines(h):
    """The headline as short plain-text lines (the console's and the page's)."""
    u, f, w, pr = h["unit"], h["fmax"], h["worst"], h["proofs"]
    net = pr.get("netlist")
    lines = [f"unit: {u['structure']} form, input {u['input']}, output {u['output']}, coefficients "
             f"{u['coefficients']}, x2 {u['x2']}, x3 {u['x3']}, products {u['products_frac']} fraction bits; "
             f"multiplier_stages {u['multiplier_stages']}, latency {u['latency_cycles']} cycles, "
             f"{u['materials']} material(s)"]
    if f["mhz"] is None:
        lines.append(f"Fmax: not measured (clock assumed {f['scene_clock_mhz']:g} MHz from the scene); "
                     f"target {f['title']}")
    else:
        met = "met" if f["mhz"] >= f["scene_clock_mhz"] else "NOT met"
        # An Fmax is of the synthesised netlist: unless that is proven the unit, it says so.
        what = "Fmax" if net is None or net["proven"] else "Fmax (of a netlist NOT proven the unit)"
        text = (f"{what}: {f['mhz']:.1f} MHz on {f['title']} (the scene's clock {f['scene_clock_mhz']:g} MHz: {met})")
        if f["resources"]:
            text += "; " + ", ".join(f"{f['labels'][k]} {f['resources'][k]}" for k in ("dsp", "lut", "ff", "bram"))
            if f["resources"].get("carry"):
                text += f", {f['labels']['carry']} {f['resources']['carry']}"
        lines.append(text)
    lines.append(f"worst error against x^n: {w['error']:.4g} whole-range max abs ({w['material']}, n = {w['n']:g}"
                 + (", measured on the simulated RTL's outputs)" if w["measured_on_rtl"] else ", golden model)"))
    ex = pr["exhaustive"] or "not run"
    if pr["exhaustive"] and pr.get("exhaustive_vectors"):
        ex += f" ({pr['exhaustive_vectors']} vectors)"
    lines.append(f"proofs: exhaustive {ex}; formal {pr['formal'] or 'not run'}"
                 + (" (cubispec demo runs both)" if not (pr["exhaustive"] and pr["formal"]) else "")
                 + f"; netlist after synthesis: {'not run' if net is None else record_text(net)}")
    picks = {}
    for c in h["cheapest"]:
        picks.setdefault(c["label"], []).append(c)
    parts = []
    for label, cs in picks.items():
        where = "every material" if len(cs) == len(h["cheapest"]) else ", ".join(c["material"] for c in cs)
        if label is None:
            parts.append(f"no method meets it in {where}")
        else:
            parts.append(f"{label} in {where} ({', '.join(_time(c['time_s']) for c in cs)})")
    text = f"cheapest for the budget ({h['budget']}): " + "; ".join(parts)
    b = h["better_variant"]
    if b is not None:
        c, o = b["cost"], b["scene_cost"]
        same = "same unit" if b["same_unit"] else (
            f"the same widths and structure: {c['dsp18']} DSP blocks ({o['dsp18']}), latency {c['latency']} "
            f"cycles ({o['latency']}), {c['register_bits']} register bits ({o['register_bits']})")
        text += (f". Better at the same hardware cost: {b['variant']}: {b['error']:.4g} instead of "
                 f"{b['instead_of']:.4g} at n = {b['n']:g} ({b['material']}; worst over the materials "
                 f"{b['worst']:.4g}), {same}")
    s = h["cheaper_structure"]
    if s is not None:
        text += (f"; {s['structure']} structure: {s['error']:.4g} (worst) with {s['dsp']} DSP blocks instead of "
                 f"{s['scene_dsp']}")
    lines.append(text)
    return lines
