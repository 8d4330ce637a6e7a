"""The scene report: error against run time, side by side, with plots.

``cubispec report SCENE -o DIR`` (:func:`add_parser`) writes ``DIR/index.html``
(self-contained: inline CSS, PNG plots beside it by relative name, no external
reference of any kind) and ``DIR/report.json`` holding every number the page
shows. :func:`build_report` is the same job as a function.

Per material, the methods side by side:

* ``exact``: ``x^n`` by float64 ``pow`` (the reference of every error);
* ``schlick``: Schlick's ``x / (n - n x + x)``, float64, clamped;
* ``cubic-<variant>``: each fitting variant's unit in float64 (clamp, cutoff);
* ``fixed-<delta>``: the bit-accurate golden model at the scene's widths
  (delta 0) and with the coefficient, ``x2``, ``x3`` and product fraction bits
  moved by ``delta`` (input and output widths kept);
* ``hardware``: the RTL unit. Its errors are the golden model's at the
  scene's widths, because the RTL is proven bit-equal to the golden model on
  every input code (``cubispec sim --exhaustive``, part of ``cubispec demo``;
  this report does not re-run the proof).

Errors (``model.metrics.zone_errors``, zones from the material's Q and G, the
paper's 0.5 and 1/18 unless the scene gives others): whole-range max abs,
epicentre max rel, blooming max abs, mean abs; on ``metrics.dense_grid`` for
the float rows, on every input code 0 .. 1.0 for the fixed-point rows.

Run time: the software rows are timed on this machine, the median of
``repeats`` runs over a batch of ``2^batch_log2`` inputs, divided by the
batch (numpy, vectorised: a time per evaluation, not a latency). The hardware
row is a pipelined unit with one result per clock: time per result
``1 / clock``, latency in cycles from ``hw.unit.structure``. The clock is the
measured median Fmax where ``flow/synth.py`` has cached results for exactly
this unit (or ``--fmax`` / ``--synth-json`` give one), else the scene's
``hardware.clock_mhz``.
"""

import argparse
import html
import json
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from cubispec.model.baselines import exact, schlick
from cubispec.model.errors import ConfigError
from cubispec.tools.versions import versions
from cubispec.model.fit import VARIANTS, fit, zone_bounds
from cubispec.model.golden import evaluate, evaluate_exact, numpy_refusal, output_codes
from cubispec.model.metrics import dense_grid, interval_weights, zone_errors
from cubispec.flow.args import integer, number
from cubispec.flow.output import jsonable, progress as _progress

__all__ = [
    "DEFAULT_DELTAS", "BATCH_LOG2", "REPEATS", "ERROR_KEYS", "fixed_outputs", "time_per_eval", "pareto_front",
    "material_section", "build_report", "render_html", "add_parser", "cmd_report", "main",
]

DEFAULT_DELTAS = (-4, 4)
"""Fraction-bit offsets of the narrower and wider golden-model rows."""

BATCH_LOG2 = 20
REPEATS = 5
EXACT_PATH_BATCH = 1 << 10
"""Batch for timing the exact (Python int) golden path, far slower than numpy."""

ERROR_KEYS = ("total_abs", "epicentre_abs", "epicentre_rel", "blooming_abs", "mean_abs", "rms",
              "monotone", "nonnegative")
_FRAC_KEYS = ("coef_frac", "x2_frac", "x3_frac", "product_frac")
_SEED = 20240501


def _quiet(msg):
    pass


# ---------------------------------------------------------------- measurements

def fixed_outputs(cfg, rom, index):
    """Golden outputs of material ``index`` on every input code 0 .. 1.0.

    Returns ``(x, y, path)``: values of the codes, output values, and
    ``"numpy"`` or ``"exact: <why numpy refused>"``. On the exact path the
    codes from the cutoff up are evaluated one by one; below the cutoff the
    datapath outputs 0 by definition (a compare of input codes), which is
    confirmed on a sample of those codes.
    """
    one = cfg.x_sat.one
    codes = np.arange(one + 1, dtype=np.int64)
    refused = numpy_refusal(cfg)
    y = output_codes(cfg, rom, index, codes)
    return codes / one, y / cfg.out.one, "numpy" if refused is None else f"exact: {refused}"


def time_per_eval(fn, batch, repeats):
    """Median over ``repeats`` timed runs of ``fn()`` (one untimed warm-up), divided by ``batch``."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / batch


def pareto_front(points):
    """Ids of the points not dominated in (time, error): ``points`` is ``[(id, time, error), ...]``.

    A point is dominated when another is no worse in both and better in one.
    Points with a missing time or error are left out.
    """
    pts = [(t, e, i) for i, t, e in points if t is not None and e is not None
           and math.isfinite(t) and math.isfinite(e)]
    front = []
    for t, e, i in pts:
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for t2, e2, _ in pts):
            front.append(i)
    return front


def _errors(x, y, n, r, l, weighted=False):
    """``zone_errors`` as a dict; ``weighted``: means over [0, 1] (``interval_weights``), for dense grids."""
    return zone_errors(x, y, n, r, l, weights=interval_weights(x) if weighted else None).as_dict()


def _float_rows(spec, r, l, batch, repeats, rng):
    """The float rows of one material and the cubics behind them.

    Errors on ``dense_grid``; its means are weighted by ``interval_weights``
    (means over [0, 1], as ``metrics.compare`` does), so that they compare
    with the fixed-point rows' means over the equally spaced input codes.
    """
    n = spec.n
    rows, cubics = [], {}
    xs = rng.random(batch)

    x = dense_grid(n, l)
    ref = exact(x, n)
    ld = np.power(x.astype(np.longdouble), np.longdouble(n))
    rounding = float(np.max(np.abs(ref.astype(np.longdouble) - ld)))
    rows.append({"id": "exact", "label": "exact x^n (float64 pow)", "kind": "reference",
                 "errors": _errors(x, ref, n, r, l, True), "grid": f"dense grid ({x.size} points)",
                 "time_per_eval_s": time_per_eval(lambda: exact(xs, n), batch, repeats),
                 "pareto_error": rounding,
                 "note": f"the reference itself: its errors are 0 by definition; on the Pareto plot it sits at "
                         f"its float64 rounding error against long-double pow, {rounding:.2g}"})
    y = np.clip(schlick(x, n), 0.0, 1.0)
    err = _errors(x, y, n, r, l, True)
    rows.append({"id": "schlick", "label": "Schlick x/(n - n x + x) (float64)", "kind": "float",
                 "errors": err, "grid": f"dense grid ({x.size} points)",
                 "time_per_eval_s": time_per_eval(lambda: schlick(xs, n), batch, repeats),
                 "pareto_error": err["total_abs"], "note": "clamped to [0, 1], no cutoff"})
    for v in VARIANTS:
        if v == "tuned":
            cu = fit(n, v)
        else:
            cu = fit(n, v, q=spec.q, g=spec.g)
        cubics[v] = cu
        xg = dense_grid(n, l, cu.cutoff)
        err = _errors(xg, cu.unit(xg), n, r, l, True)
        rows.append({"id": f"cubic-{v}", "label": f"cubic {v} (float64)", "kind": "float", "variant": v,
                     "scene_variant": v == spec.variant, "errors": err,
                     "grid": f"dense grid ({xg.size} points)",
                     "time_per_eval_s": time_per_eval(lambda cu=cu: cu.unit(xs), batch, repeats),
                     "pareto_error": err["total_abs"],
                     "coefficients": {"a": cu.a, "b": cu.b, "c": cu.c, "cutoff": cu.cutoff, "q": cu.q, "g": cu.g},
                     "note": "the scene's variant" if v == spec.variant else ""})
    return rows, cubics


def _width_plans(plan, deltas, structures, progress):
    """The golden-model configurations of the report: ``[(id, label, plan or None, refusal or None)]``.

    The scene's own plan (``fixed-scene``); the scene with the coefficient,
    ``x2``, ``x3`` and product fraction bits moved by each delta
    (``fixed-4``, ``fixed+4``); the scene in each other evaluation structure
    of ``structures`` at its own widths (``fixed-horner``, ...).
    """
    from cubispec.flow.stability import planned_widths
    from cubispec.model.scene import MAX_BITS, plan as make_plan
    out = [("fixed-scene", f"golden model, the scene's widths ({plan.cfg.structure})", plan, None)]
    base = planned_widths(plan)   # the widths the plan has (a [budget]'s search may have chosen them)
    dp = base.datapath
    variants = []
    for d in deltas:
        if d != 0:
            variants.append((f"fixed{d:+d}", f"golden model, fraction bits {d:+d}",
                             {k: min(max(dp[k] + d, 0), MAX_BITS) for k in _FRAC_KEYS}))
    for st in structures:
        if st != plan.cfg.structure and st != dp.get("structure"):
            variants.append((f"fixed-{st}", f"golden model, {st} structure, the scene's widths", {"structure": st}))
    for rid, label, over in variants:
        try:
            p = make_plan(replace(base, datapath={**dp, **over}))
        except ConfigError as e:
            progress(f"{label}: refused ({e})")
            out.append((rid, label, None, str(e)))
            continue
        if "structure" in over and p.cfg.structure == plan.cfg.structure:
            continue    # resolved to the scene's own structure (e.g. every material exact)
        out.append((rid, label, p, None))
    return out


def _widths_text(cfg):
    return (f"x {cfg.x!r}, x2 {cfg.x2_format!r}, x3 {cfg.x3_format!r}, a {cfg.a!r}, b {cfg.b!r}, "
            f"c {cfg.c!r}, products {cfg.pa.frac_bits} frac, y {cfg.out!r}")


def _time_golden(cfg, rom, batch, repeats, rng):
    one = cfg.x_sat.one
    if numpy_refusal(cfg) is None:
        codes = rng.integers(0, one + 1, batch)
        mats = rng.integers(0, len(rom), batch)
        t = time_per_eval(lambda: evaluate(cfg, rom, mats, codes), batch, repeats)
        return t, f"numpy int64 path, batch {batch}, median of {repeats}"
    else:
        b = min(batch, EXACT_PATH_BATCH)
        codes = rng.integers(0, one + 1, b).tolist()
        mats = rng.integers(0, len(rom), b).tolist()
        r = min(repeats, 3)
        t = time_per_eval(lambda: evaluate_exact(cfg, rom, mats, codes), b, r)
        return t, f"exact Python-int path (numpy refuses these widths), batch {b}, median of {r}"


def _hardware(plan, fmax=None):
    """Latency, clock and throughput of the RTL unit."""
    from cubispec.hw.unit import structure
    st = structure(plan.unit)
    clock = float(plan.scene.hardware["clock_mhz"])
    source = "the scene's hardware.clock_mhz"
    if fmax is not None:
        clock, source = float(fmax["fmax_mhz"]), fmax["source"]
    period = 1.0 / (clock * 1e6)
    return {"latency_cycles": st.latency, "clock_mhz": clock, "clock_source": source,
            "multiplier_stages": plan.multiplier_stages, "register_bits": st.register_bits,
            "rom_bits": st.rom_bits, "results_per_s": clock * 1e6, "time_per_result_s": period,
            "latency_s": st.latency * period,
            "scene_clock_mhz": float(plan.scene.hardware["clock_mhz"])}


def cached_fmax(plan):
    """The median Fmax of this exact unit from ``flow/synth.py``'s cache, or
    ``None`` when it is not cached. Never runs a tool."""
    from cubispec.flow import synth
    from cubispec.hw.verilog import verilog_text
    device = synth.device_from_target(plan.scene.hardware.get("target", "ecp5-25k"))
    res = synth.synthesize(verilog_text(plan.unit), "specular", device=device,
                           clock_mhz=plan.scene.hardware["clock_mhz"], cached_only=True)
    if res is None:
        return None
    return {"fmax_mhz": res.fmax_mhz, "source": f"measured Fmax (cached {synth.__name__} result, ECP5-{device}, "
                                                f"median of seeds {', '.join(map(str, res.seeds))})"}


def _fmax_from_json(path):
    try:
        data = json.loads(Path(path).read_text())
        v = float(data["unit"]["fmax_mhz"]["median"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"--synth-json: cannot read a median Fmax from {str(path)!r} "
                          f"(expected the output of 'cubispec synth --json': {e})") from None
    if not math.isfinite(v) or v <= 0:
        raise ConfigError(f"--synth-json: Fmax must be a positive number, not {v!r}")
    return {"fmax_mhz": v, "source": f"measured Fmax from {path}"}


def material_section(plan, index, width_plans, fixed_cache, hardware, batch, repeats, progress=_quiet):
    """One material's rows, Pareto front and plot data.

    ``fixed_cache`` maps ``(row id, index)`` to ``(x, y, path)`` and is
    filled here; ``width_plans`` comes from :func:`_width_plans` with each
    entry's golden time per evaluation and its note appended.
    """
    spec = plan.scene.materials[index]
    name, cubic = plan.cubics[index]
    n = spec.n
    r, l, _, _ = zone_bounds(n, spec.q, spec.g)
    rng = np.random.default_rng(_SEED + index)
    progress(f"material {index + 1}/{len(plan.cubics)} {name} (n = {n:g}): float rows, timing")
    rows, cubics = _float_rows(spec, r, l, batch, repeats, rng)
    progress(f"material {index + 1}/{len(plan.cubics)} {name}: golden model on every input code")
    for rid, label, p, refused, t, tnote in width_plans:
        if p is None:
            rows.append({"id": rid, "label": label, "kind": "fixed", "errors": None,
                         "time_per_eval_s": None, "pareto_error": None, "refused": refused,
                         "note": f"refused: {refused}"})
            continue
        if (rid, index) not in fixed_cache:
            fixed_cache[(rid, index)] = fixed_outputs(p.cfg, p.rom, index)
        x, y, path = fixed_cache[(rid, index)]
        err = _errors(x, y, n, r, l)
        codes = p.rom.codes(index)
        rows.append({"id": rid, "label": label, "kind": "fixed", "structure": p.cfg.structure, "errors": err,
                     "grid": f"every input code ({x.size} codes)", "golden_path": path,
                     "time_per_eval_s": t, "time_note": tnote, "pareto_error": err["total_abs"],
                     "widths": _widths_text(p.cfg), "datapath": p.cfg.describe(),
                     "codes": {"a": codes.a, "b": codes.b, "c": codes.c, "cutoff": codes.cutoff,
                               "adjust": codes.adjust},
                     "note": ("the golden model's run time per evaluation" if path == "numpy"
                              else "exact path: " + path.split(": ", 1)[1])})
    scene_fixed = next(row for row in rows if row["id"] == "fixed-scene")
    rows.append({"id": "hardware", "label": f"hardware unit ({hardware['clock_mhz']:g} MHz)", "kind": "hardware",
                 "errors": dict(scene_fixed["errors"]), "grid": scene_fixed["grid"],
                 "time_per_eval_s": hardware["time_per_result_s"], "pareto_error": scene_fixed["errors"]["total_abs"],
                 "latency_cycles": hardware["latency_cycles"], "latency_s": hardware["latency_s"],
                 "results_per_s": hardware["results_per_s"], "clock_mhz": hardware["clock_mhz"],
                 "clock_source": hardware["clock_source"],
                 "note": "errors = the golden model's at the scene's widths (the RTL is proven bit-equal to it "
                         "on every input code by 'cubispec sim --exhaustive'); time per result = 1 / clock, "
                         f"one result per clock, latency {hardware['latency_cycles']} cycles"})
    front = pareto_front([(row["id"], row["time_per_eval_s"], row["pareto_error"]) for row in rows])
    for row in rows:
        row["on_front"] = row["id"] in front
    return {"index": index, "name": name, "n": n, "variant": spec.variant, "q": spec.q, "g": spec.g,
            "zones": {"r": r, "l": l}, "rows": rows, "pareto_front": front,
            "scene_cubic": {"a": cubic.a, "b": cubic.b, "c": cubic.c, "cutoff": cubic.cutoff}}, cubics


# ---------------------------------------------------------------- plots

def _figure(w, h):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=100)
    # fixed margins: tight_layout would cost about half of each plot's time
    fig.subplots_adjust(left=0.8 / w, right=1.0 - 0.15 / w, bottom=0.55 / h, top=1.0 - 0.35 / h, wspace=0.22)
    return fig


def _save(fig, path):
    fig.savefig(path, dpi=100, metadata={"Software": None})


def _plot_range(l):
    return max(0.0, 1.0 - 3.0 * (1.0 - l))


def _shade_zones(ax, r, l, lo):
    ax.axvspan(max(l, lo), r, color="tab:blue", alpha=0.10, lw=0, label="blooming zone")
    ax.axvspan(r, 1.0, color="tab:red", alpha=0.10, lw=0, label="epicentre")


def _plot_curves(sec, cubics, fixed, path):
    n, r, l = sec["n"], sec["zones"]["r"], sec["zones"]["l"]
    lo = _plot_range(l)
    x = 1.0 - (1.0 - lo) * np.linspace(1.0, 0.0, 2001)
    fx, fy, _ = fixed
    keep = fx >= lo
    fig = _figure(11, 4.2)
    for k, (ax, scale) in enumerate(zip(fig.subplots(1, 2), ("linear", "log"))):
        _shade_zones(ax, r, l, lo)
        ax.plot(x, exact(x, n), color="black", lw=2.2, label="x^n")
        for v, cu in cubics.items():
            main = v == sec["variant"]
            ax.plot(x, cu.unit(x), lw=1.6 if main else 0.9, ls="-" if main else "--",
                    label=f"cubic {v}" + (" (scene)" if main else ""))
        ax.plot(x, np.clip(schlick(x, n), 0, 1), color="tab:orange", lw=1.4, label="Schlick")
        ax.step(fx[keep], fy[keep], where="post", color="tab:brown", lw=0.9, alpha=0.8,
                label="golden, scene widths")
        ax.set_yscale(scale)
        if scale == "log":
            ax.set_ylim(1e-5, 1.5)
        ax.set_xlim(lo, 1.0)
        ax.set_xlabel("x = cos(gamma)")
        ax.set_title(f"{sec['name']}, n = {n:g}: {scale} scale")
        if k == 0:
            ax.legend(fontsize=7, loc="upper left")
    _save(fig, path)


def _plot_errors(sec, cubics, fixed, path):
    n, r, l = sec["n"], sec["zones"]["r"], sec["zones"]["l"]
    lo = _plot_range(l)
    x = 1.0 - (1.0 - lo) * np.linspace(1.0, 0.0, 4001)
    ref = exact(x, n)
    fx, fy, _ = fixed
    keep = fx >= lo
    fig = _figure(11, 4.2)
    axes = fig.subplots(1, 2)
    curves = [(f"cubic {v}", cu.unit(x) - ref) for v, cu in cubics.items()]
    curves.append(("Schlick", np.clip(schlick(x, n), 0, 1) - ref))
    for k, ax in enumerate(axes):
        _shade_zones(ax, r, l, lo)
        for label, e in curves:
            ax.plot(x, e if k == 0 else np.abs(e), lw=1.0, label=label)
        fe = fy[keep] - exact(fx[keep], n)
        ax.plot(fx[keep], fe if k == 0 else np.abs(fe), ".", ms=1.5, color="tab:brown",
                label="golden, scene widths (codes)")
        ax.set_xlim(lo, 1.0)
        ax.set_xlabel("x = cos(gamma)")
        if k == 0:
            ax.axhline(0.0, color="black", lw=0.6)
            ax.set_title(f"{sec['name']}: error, method - x^n")
            ax.legend(fontsize=7)
        else:
            ax.set_yscale("log")
            ax.set_ylim(1e-7, 1.0)
            ax.set_title(f"{sec['name']}: |error| (log)")
    _save(fig, path)


_SHORT = {"exact": "exact", "schlick": "Schlick", "cubic-interp": "interp", "cubic-minzero": "minzero",
          "cubic-tuned": "tuned", "cubic-minimax": "minimax", "fixed-scene": "golden", "hardware": "hardware"}


def _plot_pareto(sec, path):
    fig = _figure(13, 5.2)
    pts = [row for row in sec["rows"] if row["time_per_eval_s"] is not None and row["pareto_error"] is not None]
    colors = {"reference": "black", "float": "tab:blue", "fixed": "tab:green", "hardware": "tab:red"}
    names = {"reference": "exact (reference)", "float": "float64 software", "fixed": "golden model (software)",
             "hardware": "hardware unit"}
    for k, ax in enumerate(fig.subplots(1, 2)):
        shown = pts if k == 0 else [row for row in pts if row["kind"] != "reference"]
        for j, row in enumerate(sorted(shown, key=lambda row: row["time_per_eval_s"])):
            y = max(row["pareto_error"], 1e-18)
            ax.scatter(row["time_per_eval_s"], y, s=70 if row["on_front"] else 28, color=colors[row["kind"]],
                       edgecolors="gold" if row["on_front"] else "none", linewidths=2.0, zorder=3)
            ax.annotate(_SHORT.get(row["id"], row["id"].replace("fixed-", "golden ").replace("fixed", "golden ")),
                        (row["time_per_eval_s"], y), textcoords="offset points", xytext=(5, 3 + 9 * (j % 3)),
                        fontsize=7)
        front = sorted((row for row in shown if row["on_front"]), key=lambda row: row["time_per_eval_s"])
        if front:
            ax.step([row["time_per_eval_s"] for row in front], [max(row["pareto_error"], 1e-18) for row in front],
                    where="post", color="gold", lw=1.2, zorder=2, label="Pareto front (all rows)")
        for kind, c in colors.items():
            if k == 0 or kind != "reference":
                ax.scatter([], [], color=c, label=names[kind])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time per result (s): software measured here, hardware 1/clock")
        ax.grid(True, which="both", alpha=0.3)
        if k == 0:
            ax.set_ylabel("whole-range max abs error")
            ax.set_title(f"{sec['name']}, n = {sec['n']:g}: error against run time (front ringed)")
            ax.legend(fontsize=7, loc="center right")
        else:
            ax.set_title("the same without the exact reference")
    _save(fig, path)


def _plot_stability(stab, path):
    grid = sorted((c for c in stab["cases"] if c["group"] == "n" and "direct" in c), key=lambda c: c["n"])
    if not grid:
        return False
    n = [c["n"] for c in grid]
    fig = _figure(11, 4.2)
    a1, a2 = fig.subplots(1, 2)
    a1.loglog(n, [c["direct"]["max_abs_coef"] for c in grid], "o-", label="max |a|,|b|,|c| (direct)")
    a1.loglog(n, [c["shifted"]["max_abs_q"] for c in grid], "s-", label="max |q1|,|q2|,|q3| (shifted)")
    conds = [c["fits"][c["variant"]].get("cond") for c in grid]
    if all(v is not None for v in conds):
        a1.loglog(n, conds, "^-", label="condition number of the 3x3 system")
    a1.set_xlabel("n")
    a1.set_title("coefficient magnitudes and conditioning")
    a1.legend(fontsize=7)
    a1.grid(True, which="both", alpha=0.3)
    a2.semilogx(n, [c["input"]["frac_needed"] for c in grid], "o-", label="input fraction bits (floor <= budget)")
    a2.semilogx(n, [c["widths"]["x23_frac"] or np.nan for c in grid], "s-", label="x2/x3 fraction bits (measured)")
    a2.semilogx(n, [c["widths"]["estimate"]["x23_frac"] for c in grid], "k:", label="2 log2 n + 8 (SUMMARY)")
    a2.semilogx(n, [c["direct"]["int_bits"] for c in grid], "^-", label="coefficient integer bits, direct")
    a2.semilogx(n, [c["shifted"]["int_bits"] for c in grid], "v-", label="coefficient integer bits, shifted")
    a2.axhline(grid[0]["input"]["scene_frac"], color="gray", lw=0.8, ls="--", label="scene's input fraction bits")
    a2.set_xlabel("n")
    a2.set_title(f"widths for a budget of {stab['budget']:g}")
    a2.legend(fontsize=7)
    a2.grid(True, which="both", alpha=0.3)
    _save(fig, path)
    return True


# ---------------------------------------------------------------- the report

def build_report(plan, out_dir, deltas=DEFAULT_DELTAS, batch_log2=BATCH_LOG2, repeats=REPEATS, budget=None,
                 claims=True, stability=True, render=True, fmax=None, progress=None, structures=None):
    """Measure, plot and write ``out_dir/index.html`` and ``out_dir/report.json``.

    Parameters
    ----------
    plan : Plan
        The scene's plan (``model.scene.plan``).
    out_dir : path
        Created if missing; the report's files are (over)written in it.
    deltas : sequence of int
        Fraction-bit offsets of the extra golden-model rows.
    structures : sequence of str, optional
        Other evaluation structures to add golden-model rows for, at the
        scene's widths (default: every one ``model.datapath.STRUCTURES`` has).
    batch_log2, repeats : int
        Timing batch ``2^batch_log2`` and the number of timed runs (median).
    budget : float, optional
        The stability section's error budget (default 1e-3).
    claims, stability, render : bool
        Include the paper's claims, the stability section, the rendered spheres.
    fmax : dict, optional
        ``{"fmax_mhz": ..., "source": ...}`` for the hardware row; default
        :func:`cached_fmax`, else the scene's clock.
    progress : callable, optional
        One-line progress messages.

    Returns
    -------
    dict
        What ``report.json`` holds.
    """
    for name, v, lo, hi in (("batch_log2", batch_log2, 4, 26), ("repeats", repeats, 1, 100)):
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ConfigError(f"{name} must be an integer in {lo} .. {hi}, not {v!r}")
    deltas = tuple(deltas)
    if not all(isinstance(d, int) and not isinstance(d, bool) and -64 <= d <= 64 for d in deltas):
        raise ConfigError(f"deltas must be integers in -64 .. 64, not {deltas!r}")
    if structures is None:
        from cubispec.model.datapath import STRUCTURES
        structures = STRUCTURES
    structures = tuple(structures)
    progress = progress or _quiet
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    batch = 1 << batch_log2
    if fmax is None:
        progress("looking for cached synthesis results (no tool is run)")
        fmax = cached_fmax(plan)
    hardware = _hardware(plan, fmax)

    progress("golden model: timing each width set")
    width_plans = []
    rng = np.random.default_rng(_SEED)
    for rid, label, p, refused in _width_plans(plan, deltas, structures, progress):
        if p is None:
            width_plans.append((rid, label, None, refused, None, None))
            continue
        t, note = _time_golden(p.cfg, p.rom, batch, repeats, rng)
        width_plans.append((rid, label, p, None, t, note))

    materials, plots = [], []
    fixed_cache = {}
    for i in range(len(plan.cubics)):
        sec, cubics = material_section(plan, i, width_plans, fixed_cache, hardware, batch, repeats, progress)
        fixed = fixed_cache[("fixed-scene", i)]
        files = {"pareto": f"pareto_{i}.png", "curves": f"curves_{i}.png", "errors": f"errors_{i}.png"}
        progress(f"material {i + 1}/{len(plan.cubics)} {sec['name']}: plots")
        _plot_pareto(sec, out / files["pareto"])
        _plot_curves(sec, cubics, fixed, out / files["curves"])
        _plot_errors(sec, cubics, fixed, out / files["errors"])
        sec["plots"] = files
        plots += list(files.values())
        materials.append(sec)

    report = {
        "scene": plan.scene.path, "generator": "cubispec report", "tools": versions(),
        "datapath": plan.cfg.describe(), "widths": _widths_text(plan.cfg), "hardware": hardware,
        "timing": {"batch": batch, "repeats": repeats, "statistic": "median time of one batch / batch size",
                   "exact_path_batch": EXACT_PATH_BATCH},
        "deltas": list(deltas), "structures": list(structures), "materials": materials,
    }
    if render:
        from cubispec.flow.render import render_scene
        progress("rendering spheres")
        rr = render_scene(plan, out / "render.png")
        rr["file"] = "render.png"
        report["render"] = rr
        plots.append("render.png")
    if stability:
        from cubispec.flow.stability import stability as run_stability
        stab = run_stability(plan.scene, plan, budget, progress=progress)
        if _plot_stability(stab, out / "stability.png"):
            stab["plot"] = "stability.png"
            plots.append("stability.png")
        report["stability"] = stab
    if claims:
        from cubispec.flow.claims import paper_claims
        progress("the paper's claims (n = 45, and the 17x search over n)")
        report["claims"] = paper_claims()
    report["plots"] = plots
    report["seconds"] = time.perf_counter() - t_start
    report = jsonable(report)
    text = json.dumps(report, indent=1, allow_nan=False)
    (out / "report.json").write_text(text + "\n", encoding="utf-8")
    (out / "index.html").write_text(render_html(report), encoding="utf-8")
    progress(f"wrote {out / 'index.html'} and {out / 'report.json'} in {report['seconds']:.1f} s")
    return report


# ---------------------------------------------------------------- HTML

_CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 3px 6px; text-align: right; vertical-align: top; }
th { background: #eee; } td.l, th.l { text-align: left; }
tr.front td { background: #fff6d0; } tr.scene td { font-weight: bold; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
.note { color: #555; font-size: 0.85em; } code { background: #f4f4f4; padding: 0 2px; }
.bad { color: #a00; } .good { color: #070; }
"""


def _esc(v):
    return html.escape(str(v), quote=True)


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


def _table(head, rows, classes=None):
    out = ["<table><tr>" + "".join(f"<th class=\"l\">{_esc(h)}</th>" if i == 0 else f"<th>{_esc(h)}</th>"
                                   for i, h in enumerate(head)) + "</tr>"]
    for k, row in enumerate(rows):
        cls = f" class=\"{classes[k]}\"" if classes and classes[k] else ""
        out.append(f"<tr{cls}>" + "".join(f"<td class=\"l\">{c}</td>" if i == 0 else f"<td>{c}</td>"
                                          for i, c in enumerate(row)) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _material_html(sec):
    parts = [f"<h3 id=\"m{sec['index']}\">{_esc(sec['name'])}: n = {sec['n']:g}, variant {_esc(sec['variant'])}</h3>",
             f"<p>Zones: epicentre x &ge; r = {sec['zones']['r']:.6f}, blooming {sec['zones']['l']:.6f} &le; x &lt; r. "
             f"The scene's cubic: a = {sec['scene_cubic']['a']:.6g}, b = {sec['scene_cubic']['b']:.6g}, "
             f"c = {sec['scene_cubic']['c']:.6g}, 0 below x = {sec['scene_cubic']['cutoff']:.6f}. "
             "Rows on the Pareto front (time, whole-range max abs) are highlighted.</p>"]
    head = ["method", "whole max abs", "epicentre max rel", "blooming max abs", "mean abs", "time / result",
            "front", "measured on", "notes"]
    rows, classes = [], []
    for row in sec["rows"]:
        e = row["errors"] or {}
        notes = [row.get("note") or ""]
        if row.get("widths"):
            notes.append(row["widths"])
        if row.get("time_note"):
            notes.append("timing: " + row["time_note"])
        if row["kind"] == "hardware":
            notes.append(f"{row['results_per_s'] / 1e6:.4g} M results/s, latency {row['latency_cycles']} cycles = "
                         f"{_time(row['latency_s'])}; clock: {row['clock_source']}")
        rows.append([_esc(row["label"]), _num(e.get("total_abs")), _pct(e.get("epicentre_rel")),
                     _num(e.get("blooming_abs")), _num(e.get("mean_abs")), _time(row["time_per_eval_s"]),
                     "yes" if row.get("on_front") else "", _esc(row.get("grid", "-")),
                     "<br>".join(_esc(s) for s in notes if s)])
        classes.append(" ".join(c for c in ("front" if row.get("on_front") else "",
                                            "scene" if row.get("scene_variant") else "") if c))
    parts.append(_table(head, rows, classes))
    p = sec["plots"]
    parts += [f"<p><img src=\"{_esc(p['pareto'])}\" alt=\"Pareto plot of {_esc(sec['name'])}\"></p>",
              f"<p><img src=\"{_esc(p['curves'])}\" alt=\"curves of {_esc(sec['name'])}\"></p>",
              f"<p><img src=\"{_esc(p['errors'])}\" alt=\"error curves of {_esc(sec['name'])}\"></p>"]
    return "\n".join(parts)


def _structures_cell(case, budget):
    parts = []
    for name, entry in case.get("structures", {}).items():
        chk = entry.get("wide_input", {})
        if not chk.get("ok"):
            parts.append(f"{_esc(name)}: <span class=\"bad\">refused</span>")
            continue
        ok = chk["quant_err"] <= budget
        parts.append(f"{_esc(name)}: <span class=\"{'good' if ok else 'bad'}\">{chk['quant_err']:.2g}</span>"
                     + (" (exact path)" if chk.get("int64") else ""))
    return "<br>".join(parts) or "-"


def _stability_html(stab):
    parts = ["<h2 id=\"stability\">Stability</h2>",
             f"<p>Budget ({_esc(stab.get('budget_source', 'given'))}): {stab['budget']:g} whole-range absolute error on top of the float fit's error (the "
             "fixed-point unit may differ from the float unit by at most this on every input code), and the "
             "input-quantization floor must be under it too. Reference: "
             + (f"mpmath {_esc(stab['mpmath'])}, {stab['mp_digits']} digits." if stab["mpmath"] else
                "<span class=\"bad\">mpmath is not installed (a dev dependency): no reference columns.</span>")
             + " The input floor is the largest change of x^n over one input step, 1 - (1 - 2^-w)^n at x = 1 "
               "(x^n - (x - h)^n grows with x); a round-to-nearest input halves the step. x2/x3 bits are measured "
               "with the golden model at the input width the floor needs (the fewest meeting the budget), next "
               "to SUMMARY's estimate 2 log2 n + 8.</p>"]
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
        verdict = ("<span class=\"good\">meets</span>" if c["status"] == "meets"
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
            _num(sc.get("quant_err"), ".3g") if sc.get("ok") else "refused", _structures_cell(c, stab["budget"]),
            verdict])
    parts.append(_table(head, rows))
    if stab.get("edges"):
        erows = []
        for e in stab["edges"]:
            codes = ", ".join(f"{r['code']} ({_esc(r['what'])}) &rarr; {r['exact']}" for r in e["codes"])
            erows.append([_esc(e["material"]), codes,
                          "exact only (numpy refuses)" if e["int64"] else "numpy = exact",
                          "<span class=\"good\">ok</span>" if e["ok"] else
                          "<span class=\"bad\">" + _esc("; ".join(e["problems"])) + "</span>"])
        parts.append("<h3>Edge input codes (the scene's unit)</h3>")
        parts.append(_table(["material", "code &rarr; output", "paths", "verdict"], erows))
    if stab.get("plot"):
        parts.append(f"<p><img src=\"{_esc(stab['plot'])}\" alt=\"stability plots\"></p>")
    return "\n".join(parts)


def _claims_html(cl):
    from cubispec.flow.claims import METRICS
    desc = {k: d for k, d, _, _ in METRICS}
    parts = ["<h2 id=\"claims\">The paper's claims</h2>",
             f"<p>Variant 1 (interp) at n = {cl['n']:g}, Q = {cl['q']:g}, G = 1/18: a = {cl['cubic']['a']:.6g}, "
             f"b = {cl['cubic']['b']:.6g}, c = {cl['cubic']['c']:.6g} (from <code>flow/claims.py</code>).</p>"]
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


def render_html(report):
    """The report page (a string) from :func:`build_report`'s dictionary."""
    hw = report["hardware"]
    title = f"cubispec report: {report['scene']}"
    mats = report["materials"]
    body = [f"<h1>{_esc(title)}</h1>",
            f"<p>{len(mats)} material(s). Every number on this page is in <code>report.json</code> beside it. "
            f"Generated by <code>cubispec report</code> in {report['seconds']:.1f} s with "
            + ", ".join(f"{_esc(d)} {_esc(v)}" for d, v in report["tools"].items()) + ".</p>",
            "<p>Contents: " + ", ".join(f"<a href=\"#m{m['index']}\">{_esc(m['name'])}</a>" for m in mats)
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
            "<h2>How it is measured</h2>",
            "<p>Errors against x^n (float64 pow) with <code>model.metrics.zone_errors</code>, the zones from the "
            "material's Q and G: the float rows on <code>metrics.dense_grid</code> (2^16 + 1 points over the zone "
            "region, 2^14 below it; its means weighted by <code>metrics.interval_weights</code>, i.e. over [0, 1]), "
            "the golden-model rows on every input code from 0 to 1.0 (each code weighing the same). The "
            "exact row's errors are 0 by definition; the Pareto plot places it at its float64 rounding error against "
            "long-double pow.</p>",
            f"<p>Run time: software rows timed on this machine, the median of {report['timing']['repeats']} runs "
            f"over a batch of {report['timing']['batch']} inputs divided by the batch (numpy, vectorised; the exact "
            f"Python-int golden path, used where int64 cannot hold the widths, on {report['timing']['exact_path_batch']} "
            "inputs). The hardware row: time per result = 1 / clock. Its errors are the golden model's at the "
            "scene's widths: the RTL is proven bit-equal to the golden model on every input code "
            "(<code>cubispec sim --exhaustive</code>, run by <code>cubispec demo</code>; not re-run here).</p>",
            "<h2>Materials</h2>"]
    body += [_material_html(sec) for sec in mats]
    if "render" in report:
        rr = report["render"]
        body.append("<h2 id=\"render\">Rendered spheres</h2>")
        body.append(f"<p>Blinn-Phong, {rr['size']}x{rr['size']} per sphere, orthographic view "
                    f"{_esc(tuple(round(v, 3) for v in rr['view']))}, light {_esc(tuple(round(v, 3) for v in rr['light']))}: "
                    "exact x^n on the float N.H; the golden model on the input codes of N.H (rounded to nearest); "
                    "Schlick. The difference images are of the specular term, each scaled to its own maximum.</p>")
        body.append(f"<p><img src=\"{_esc(rr['file'])}\" alt=\"rendered spheres\"></p>")
        body.append(_table(["material", "max |cubic - exact|", "max |Schlick - exact|", "mean |cubic - exact|",
                            "mean |Schlick - exact|"],
                           [[_esc(m["name"]), _num(m["max_diff_fixed"]), _num(m["max_diff_schlick"]),
                             _num(m["mean_diff_fixed"]), _num(m["mean_diff_schlick"])] for m in rr["materials"]]))
    if "stability" in report:
        body.append(_stability_html(report["stability"]))
    if "claims" in report:
        body.append(_claims_html(report["claims"]))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{_esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            + "\n".join(body) + "\n</body>\n</html>\n")


# ---------------------------------------------------------------- command line

def _int_list(text):
    try:
        vals = tuple(int(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"--deltas must be comma-separated integers like -4,4, not {text!r}") from None
    if not all(-64 <= v <= 64 for v in vals):
        raise argparse.ArgumentTypeError(f"--deltas must be integers in -64 .. 64, not {text!r}")
    return vals


def add_parser(subparsers):
    """Add ``report`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = subparsers.add_parser("report", help="HTML + JSON report: every method's error against run time, "
                                             "plots, rendered spheres, stability, the paper's claims")
    p.add_argument("scene")
    p.add_argument("-o", "--output", required=True, help="output directory (index.html, report.json, PNGs)")
    p.add_argument("--deltas", type=_int_list, default=DEFAULT_DELTAS,
                   help="fraction-bit offsets of the extra golden-model rows (default -4,4)")
    p.add_argument("--batch-log2", type=integer("--batch-log2", 4, 26), default=BATCH_LOG2,
                   help="timing batch 2^K inputs (default 20)")
    p.add_argument("--repeats", type=integer("--repeats", 1, 100), default=REPEATS,
                   help="timed runs per row, the median is reported (default 5)")
    p.add_argument("--budget", type=number("--budget", 0, 1, lo_open=True, hi_open=True), default=None, help="stability budget (default 1e-3)")
    p.add_argument("--fmax", type=number("--fmax", lo=0, lo_open=True, unit="of MHz"), default=None, help="the hardware row's clock in MHz (a measured Fmax)")
    p.add_argument("--synth-json", default=None, help="read the Fmax from 'cubispec synth --json' output")
    p.add_argument("--no-claims", action="store_true", help="leave out the paper's claims (about 10 s)")
    p.add_argument("--no-stability", action="store_true", help="leave out the stability section")
    p.add_argument("--no-render", action="store_true", help="leave out the rendered spheres")
    p.set_defaults(func=cmd_report)
    return p


def plan_scene(scene, progress=None):
    """The scene's plan: its own widths, or those its ``[budget]``'s width search chooses
    (:func:`cubispec.flow.widths.plan_with_budget`)."""
    from cubispec.flow.widths import plan_with_budget
    return plan_with_budget(scene, progress=progress)


def cmd_report(args):
    """``cubispec report``: writes the report; returns 0."""
    from cubispec.model.scene import load_scene
    if args.fmax is not None and args.synth_json is not None:
        raise ConfigError("cubispec report: give --fmax or --synth-json, not both")
    p = plan_scene(load_scene(args.scene), _progress)   # a bad scene stops here, before any output
    fmax = None
    if args.fmax is not None:
        fmax = {"fmax_mhz": args.fmax, "source": "--fmax"}
    elif args.synth_json is not None:
        fmax = _fmax_from_json(args.synth_json)
    rep = build_report(p, args.output, deltas=args.deltas, batch_log2=args.batch_log2, repeats=args.repeats,
                       budget=args.budget, claims=not args.no_claims, stability=not args.no_stability,
                       render=not args.no_render, fmax=fmax, progress=_progress)
    out = Path(args.output)
    print(f"report: {out / 'index.html'} (numbers in {out / 'report.json'}, {len(rep['plots'])} plots)")
    for sec in rep["materials"]:
        front = ", ".join(next(r["label"] for r in sec["rows"] if r["id"] == i) for i in sec["pareto_front"])
        print(f"  {sec['name']:12} n = {sec['n']:<8g} Pareto front: {front}")
    return 0


def main(argv=None):
    """``python -m cubispec.flow.report SCENE -o DIR [options]``."""
    from cubispec.flow.standalone import run
    return run(add_parser, "report", argv)


if __name__ == "__main__":
    sys.exit(main())
