"""The scene report: error against run time, side by side, with plots.

``cubispec report SCENE -o DIR`` (:func:`add_parser`) writes ``DIR/index.html``
(one self-contained file: inline CSS, its PNG plots inside it as data URIs, no
external reference of any kind) and ``DIR/report.json`` holding every number the
page shows. :func:`build_report` is the same job as a function.

Per material, the methods side by side:

* ``exact``: ``x^n`` by float64 ``pow`` (the reference of every error);
* ``schlick``: Schlick's ``x / (n - n x + x)``, float64, clamped;
* ``cubic-<variant>``: each fitting variant's unit in float64 (clamp, cutoff);
* ``fixed-<delta>``: the bit-accurate golden model at the scene's widths
  (delta 0) and with the coefficient, ``x2``, ``x3`` and product fraction bits
  moved by ``delta`` (input and output widths kept);
* ``hardware``: the RTL unit. In ``cubispec demo`` its errors are those
  measured on the output codes the simulated RTL delivered in the exhaustive
  proof (``measured``); on its own (``cubispec report``, which runs no proof)
  they are the golden model's at the scene's widths, which the proof shows
  the RTL equals on every input code.

Errors (``model.metrics.zone_errors``, zones from the material's Q and G, the
paper's 0.5 and 1/18 unless the scene gives others): whole-range max abs,
epicentre max rel, blooming max abs, mean abs; on ``metrics.dense_grid`` for
the float rows, on every input code 0 .. 1.0 for the fixed-point rows.

Run time: the software rows are timed on this machine (:func:`machine`):
``repeats`` measurements, each of a batch of ``2^batch_log2`` inputs run as
many times over as it takes to last ``min_seconds`` (0.2 s), divided by the
evaluations (numpy, vectorised: a time per evaluation, not a latency); the
median is kept with the least and greatest measurement. Every method of the
report is measured once per round, in turn (:func:`time_methods`), so that
the machine's busy spells fall on all of them alike. A row dominates
another when it is at least as accurate and not measurably slower, and
strictly more accurate or measurably faster: beyond both spreads and by at
least :data:`~cubispec.report.front.TIME_RESOLUTION` in the medians
(:data:`~cubispec.report.front.EXACT_RESOLUTION` against the hardware row's
exact time, which does not drift with the machine); two times not told
apart tie, and a tie decides nothing (:data:`cubispec.model.verdicts.FRONT_RULE`,
:func:`~cubispec.report.front.front_verdicts`). The hardware
row is a pipelined unit with one result per clock: time per result
``1 / clock``, latency in cycles from ``hw.pipeline.pipeline``. The clock is the
measured median Fmax of this unit (``cubispec report`` synthesises it, with
the cache of ``tools/targets/flow.py``, on the scene's target, whose result for the same unit and tools is
reused whatever seeds made it), or the one ``--fmax`` / ``--synth-json``
give; with ``--no-synth`` it is the scene's ``hardware.clock_mhz``, and every
hardware number is labelled assumed.
"""

import io
import json
import math
import multiprocessing
import os
import platform
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from cubispec.model.baselines import exact, schlick
from cubispec.model.datapath import STRUCTURES
from cubispec.model.errors import ConfigError
from cubispec.model.fit import VARIANTS, fit, zone_bounds
from cubispec.model.golden import evaluate, evaluate_exact, numpy_refusal, output_codes
from cubispec.model.metrics import code_errors, defined, dense_grid, interval_weights, zone_errors
from cubispec.model.scene import MAX_BITS, plan as make_plan
from cubispec.tools.output import jsonable, quiet as _quiet
from cubispec.tools.targets import flow, parse_target
from cubispec.tools.versions import versions
from cubispec.hw.cost import unit_cost
from cubispec.hw.pipeline import pipeline
from cubispec.hw.verilog import verilog_text
from cubispec.analysis.claims import paper_claims
from cubispec.analysis.netlist import netlist_proof
from cubispec.analysis.stability import DEFAULT_ALLOWANCE, planned_widths, scene_budget, stability as run_stability
from cubispec.report.cost import unit_costs
from cubispec.report.headline import headline, variant_errors
from cubispec.model.verdicts import FRONT_RULE
from cubispec.report.front import EXACT_RESOLUTION, TIME_RESOLUTION, front_verdicts
from cubispec.report.html import image_entries, render_html
from cubispec.report.plots import _plot_cost, _plot_curves, _plot_errors, _plot_pareto, _plot_stability
from cubispec.report.render import render_scene

__all__ = ["DEFAULT_DELTAS", "BATCH_LOG2", "REPEATS", "MIN_MEASUREMENT_S", "ERROR_KEYS", "fixed_outputs",
           "time_methods", "time_section", "machine", "material_section", "cached_fmax",
           "synthesized_fmax", "build_report"]


DEFAULT_DELTAS = (-4, 4)
"""Fraction-bit offsets of the narrower and wider golden-model rows."""


#: Inputs per call of a timed software method. 2^16 float64 values (512 KiB)
#: stay in the cache: at 2^20, each of numpy's temporaries was a fresh
#: mapping whose page faults made the times of one expression differ 1.5x
#: from material to material in one run.
BATCH_LOG2 = 16


REPEATS = 5


EXACT_PATH_BATCH = 1 << 10
"""Batch for timing the exact (Python int) golden path, far slower than numpy."""


ERROR_KEYS = ("total_abs", "epicentre_abs", "epicentre_rel", "blooming_abs", "mean_abs", "rms",
              "monotone", "nonnegative")


_FRAC_KEYS = ("coef_frac", "x2_frac", "x3_frac", "product_frac")


_SEED = 20240501


#: The most input codes a plot of the golden model's outputs draws: wider
#: inputs are drawn at every k-th code (their errors are measured on every code).
PLOT_CODES = 1 << 18


def golden_path(cfg):
    """``"numpy"``, or ``"exact: <why numpy refused>"``: the golden model's path for ``cfg``."""
    refused = numpy_refusal(cfg)
    return "numpy" if refused is None else f"exact: {refused}"


def fixed_outputs(cfg, rom, index, most=PLOT_CODES):
    """Golden outputs of material ``index`` on the input codes 0 .. 1.0, for plots.

    Returns ``(x, y, path)``: values of the codes, output values, and
    :func:`golden_path`. With more than ``most`` codes, every k-th code
    (and 1.0) is taken so that at most ``most`` are. On the exact path the
    codes from the cutoff up are evaluated one by one; below the cutoff the
    datapath outputs 0 by definition (a compare of input codes).
    """
    one = cfg.x_sat.one
    step = -(-(one + 1) // most)
    codes = np.unique(np.append(np.arange(0, one + 1, step, dtype=np.int64), one))
    y = output_codes(cfg, rom, index, codes)
    return codes / one, y / cfg.out.one, golden_path(cfg)


#: The least time one measurement of a software method lasts: its batch is
#: run as many times over as that takes, so that the timer's resolution and
#: a busy machine's short interruptions are small against it.
MIN_MEASUREMENT_S = 0.2


def time_methods(timers, repeats, min_seconds=MIN_MEASUREMENT_S, progress=_quiet):
    """Time every method of ``timers`` per evaluation, the methods interleaved.

    ``timers`` maps a key to ``(fn, batch)``, where ``fn()`` evaluates
    ``batch`` inputs. Each method gets one untimed warm-up and one call that
    sizes its measurement: ``fn()`` run as many times over as it takes to
    last at least ``min_seconds``. Then ``repeats`` rounds each measure
    every method once, starting one method further on each round. A busy
    stretch of the machine so falls on every method alike, where timing one
    method after the other would put it on one of them alone.

    Returns
    -------
    dict
        Per key ``median``, ``lo`` and ``hi`` (the median, least and greatest
        of the measurements, seconds per evaluation), ``runs`` (``fn()`` calls
        per measurement as sized; a measurement that would end sooner than
        ``min_seconds`` runs on until it lasts that), ``shortest_s`` (the
        shortest measurement), ``repeats`` and ``batch``.
    """
    runs = {}
    for key, (fn, _) in timers.items():
        fn()
        t0 = time.perf_counter()
        fn()
        once = time.perf_counter() - t0
        runs[key] = max(1, math.ceil(min_seconds / once)) if once > 0 else 1
    keys = list(timers)
    times = {key: [] for key in keys}
    shortest = {key: math.inf for key in keys}
    for k in range(repeats):
        progress(f"timing round {k + 1}/{repeats}: {len(keys)} methods")
        for key in keys[k % len(keys):] + keys[:k % len(keys)] if keys else ():
            fn, batch = timers[key]
            t0 = time.perf_counter()
            for _ in range(runs[key]):
                fn()
            done, spent = runs[key], time.perf_counter() - t0
            # a method that got faster since its sizing call runs on until the measurement lasts
            # min_seconds (the tolerance: the timer's float sums)
            while spent < min_seconds * (1 - 1e-9):
                fn()
                done, spent = done + 1, time.perf_counter() - t0
            times[key].append(spent / (done * batch))
            shortest[key] = min(shortest[key], spent)
    return {key: {"median": statistics.median(v), "lo": min(v), "hi": max(v), "runs": runs[key],
                  "repeats": repeats, "batch": timers[key][1], "shortest_s": shortest[key]}
            for key, v in times.items()}


def machine():
    """What the software rows were timed on: CPU, cores, Python and numpy,
    and the threads a numpy elementwise function uses (one: ufuncs do not
    split their loops over threads)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), cpu)
    except OSError:
        pass
    return {"cpu": cpu, "cpus": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "threads": 1}


def _timed(timing):
    """The row keys of a :func:`time_methods` result (or of an exact time)."""
    if timing is None:
        return {"time_per_eval_s": None, "time_spread_s": None}
    if isinstance(timing, (int, float)):
        return {"time_per_eval_s": float(timing), "time_spread_s": [float(timing), float(timing)]}
    return {"time_per_eval_s": timing["median"], "time_spread_s": [timing["lo"], timing["hi"]]}


def _errors(x, y, n, r, l, weighted=False):
    """``zone_errors`` as a dict; ``weighted``: means over [0, 1] (``interval_weights``), for dense grids."""
    return zone_errors(x, y, n, r, l, weights=interval_weights(x) if weighted else None).as_dict()


def _float_rows(spec, r, l, batch, rng):
    """The float rows of one material (untimed), the cubics behind them, and
    the rows' timers for :func:`time_methods`, by row id.

    Errors on ``dense_grid``; its means are weighted by ``interval_weights``
    (means over [0, 1], as ``metrics.compare`` does), so that they compare
    with the fixed-point rows' means over the equally spaced input codes.
    """
    n = spec.n
    rows, cubics, timers = [], {}, {}
    xs = rng.random(batch)

    x = dense_grid(n, l)
    ref = exact(x, n)
    ld = np.power(x.astype(np.longdouble), np.longdouble(n))
    rounding = float(np.max(np.abs(ref.astype(np.longdouble) - ld)))
    rows.append({"id": "exact", "label": "exact x^n (float64 pow)", "kind": "reference",
                 "errors": _errors(x, ref, n, r, l, True), "grid": f"dense grid ({x.size} points)",
                 "pareto_error": rounding,
                 "note": f"the reference itself: its errors are 0 by definition; on the Pareto plot it sits at "
                         f"its float64 rounding error against long-double pow, {rounding:.2g}"})
    timers["exact"] = (lambda: exact(xs, n), batch)
    y = np.clip(schlick(x, n), 0.0, 1.0)
    err = _errors(x, y, n, r, l, True)
    rows.append({"id": "schlick", "label": "Schlick x/(n - n x + x) (float64)", "kind": "float",
                 "errors": err, "grid": f"dense grid ({x.size} points)",
                 "pareto_error": err["total_abs"], "note": "clamped to [0, 1], no cutoff"})
    timers["schlick"] = (lambda: schlick(xs, n), batch)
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
                     "pareto_error": err["total_abs"],
                     "coefficients": {"a": cu.a, "b": cu.b, "c": cu.c, "cutoff": cu.cutoff, "q": cu.q, "g": cu.g},
                     "note": "the scene's variant" if v == spec.variant else ""})
        timers[f"cubic-{v}"] = (lambda cu=cu: cu.unit(xs), batch)
    return rows, cubics, timers


def _width_plans(plan, deltas, structures, progress):
    """The golden-model configurations of the report: ``[(id, label, plan or None, refusal or None)]``.

    The scene's own plan (``fixed-scene``); the scene with the coefficient,
    ``x2``, ``x3`` and product fraction bits moved by each delta
    (``fixed-4``, ``fixed+4``); the scene in each other evaluation structure
    of ``structures`` at its own widths (``fixed-horner``, ...).
    """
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
        if "structure" in over and p.cfg.plugin is plan.cfg.plugin:
            continue    # resolved to the scene's own structure (e.g. every material exact)
        out.append((rid, label, p, None))
    return out


def _widths_text(cfg):
    return (f"x {cfg.x!r}, x2 {cfg.x2_format!r}, x3 {cfg.x3_format!r}, a {cfg.a!r}, b {cfg.b!r}, "
            f"c {cfg.c!r}, products {cfg.pa.frac_bits} frac, y {cfg.out!r}")


def _golden_timer(cfg, rom, batch, rng):
    """The golden model's timer at ``cfg``'s widths for :func:`time_methods`,
    and what its note says of the path it takes."""
    one = cfg.x_sat.one
    if numpy_refusal(cfg) is None:
        codes = rng.integers(0, one + 1, batch)
        mats = rng.integers(0, len(rom), batch)
        return (lambda: evaluate(cfg, rom, mats, codes), batch), "numpy int64 path"
    b = min(batch, EXACT_PATH_BATCH)
    codes = rng.integers(0, one + 1, b).tolist()
    mats = rng.integers(0, len(rom), b).tolist()
    return (lambda: evaluate_exact(cfg, rom, mats, codes), b), "exact Python-int path (numpy refuses these widths)"


def _time_note(path, t):
    return f"{path}, batch {t['batch']} x {t['runs']} per measurement, median of {t['repeats']}"


def _hardware(plan, fmax=None):
    """Latency, clock and throughput of the RTL unit."""
    st = pipeline(plan.unit)
    clock = float(plan.scene.hardware["clock_mhz"])
    source = ("assumed from the scene's hardware.clock_mhz, not measured: no synthesis of this unit was run "
              "or found cached (cubispec report without --no-synth, or cubispec synth SCENE, measures it)")
    if fmax is not None and fmax["fmax_mhz"] is not None:
        clock, source = float(fmax["fmax_mhz"]), fmax["source"]
    elif fmax is not None:
        source = f"assumed from the scene's hardware.clock_mhz; the resources: {fmax['source']}"
    period = 1.0 / (clock * 1e6)
    return {"target": _scene_target(plan), "latency_cycles": st.latency, "clock_mhz": clock,
            "clock_source": source, "assumed": fmax is None or fmax["fmax_mhz"] is None,
            "resources": None if fmax is None else fmax.get("resources"),
            "dsp18_needed": None if fmax is None else fmax.get("dsp18_needed"),
            "netlist": None if fmax is None else fmax.get("netlist"),
            "multiplier_stages": plan.multiplier_stages, "register_bits": st.register_bits,
            "rom_bits": st.rom_bits, "results_per_s": clock * 1e6, "time_per_result_s": period,
            "latency_s": st.latency * period,
            "scene_clock_mhz": float(plan.scene.hardware["clock_mhz"])}


#: The placement seeds of the report's own synthesis (those of ``cubispec synth``).
SYNTH_SEEDS = (1, 2, 3)


def _scene_target(plan):
    """The target string of ``plan``'s scene (``[hardware] target``, default the registry's)."""
    fpga, device = parse_target(plan.scene.hardware["target"])
    return fpga.name(device)


def _unit_synthesis(plan, cached_only, progress=None):
    res = flow.synthesize(verilog_text(plan.unit), "specular", target=_scene_target(plan),
                          clock_mhz=plan.scene.hardware["clock_mhz"], cached_only=cached_only,
                          seeds=None if cached_only else SYNTH_SEEDS, latency=pipeline(plan.unit).latency,
                          progress=progress)
    if res is None:
        return None
    how = "cached result" if res.cached else "synthesised now"
    fpga = res.fpga
    # The netlist proof's own cache holds it; a cache-only look runs no tool, so says nothing.
    netlist = None if cached_only else netlist_proof(plan.unit, target=_scene_target(plan), progress=progress)
    if not res.timed:       # resources alone: the clock stays the scene's
        return {"fmax_mhz": None, "source": f"{res.estimate} ({how}: {fpga.title}-{res.device}, synthesis alone)",
                "seeds": [], "resources": dict(res.resources), "dsp18_needed": unit_cost(plan.unit)["dsp18"],
                "fmax_min_mhz": None, "fmax_max_mhz": None, "netlist": netlist}
    return {"fmax_mhz": res.fmax_mhz, "source": f"measured Fmax ({how}: {type(fpga).__module__}, "
                                                f"{fpga.title}-{res.device} {res.package}, median of seeds "
                                                f"{', '.join(map(str, res.seeds))})",
            "seeds": list(res.seeds), "resources": dict(res.resources), "dsp18_needed": unit_cost(plan.unit)["dsp18"],
            "fmax_min_mhz": res.fmax_min, "fmax_max_mhz": res.fmax_max, "netlist": netlist}


def cached_fmax(plan):
    """The median Fmax (and resources) of this exact unit from the synthesis
    cache (:mod:`cubispec.tools.targets.flow`), whatever seeds made it, or ``None``
    when it is not cached. Never runs a tool."""
    return _unit_synthesis(plan, cached_only=True)


def synthesized_fmax(plan, progress=None):
    """The median Fmax and resources of this exact unit: synthesised, placed
    and routed with seeds :data:`SYNTH_SEEDS` (minutes), or taken from the cache."""
    return _unit_synthesis(plan, cached_only=False, progress=progress)


def fmax_from_json(path):
    try:
        data = json.loads(Path(path).read_text())
        v = float(data["unit"]["fmax_mhz"]["median"])
    except (OSError, ValueError, KeyError, TypeError, OverflowError) as e:   # Overflow: an int past float
        raise ConfigError(f"--synth-json: cannot read a median Fmax from {str(path)!r} "
                          f"(expected the output of 'cubispec synth --json': {e})") from None
    if not math.isfinite(v) or v <= 0:
        raise ConfigError(f"--synth-json: Fmax must be a positive number, not {v!r}")
    return {"fmax_mhz": v, "source": f"measured Fmax from {path}"}


def material_section(plan, index, width_plans, fixed_cache, hardware, batch, progress=_quiet, measured=None):
    """One material's rows and plot data, not yet timed.

    ``fixed_cache`` maps a material's index to the scene's golden outputs
    for its plots (:func:`fixed_outputs`) and is filled here; ``width_plans``
    comes from :func:`_width_plans`.

    Returns ``(section, cubics, timers)``: ``timers`` holds the float rows'
    timers by row id, for :func:`time_methods`; :func:`time_section` then
    gives the rows their times and the section its front.
    """
    spec = plan.scene.materials[index]
    name, cubic = plan.cubics[index]
    n = spec.n
    r, l, _, _ = zone_bounds(n, spec.q, spec.g)
    rng = np.random.default_rng(_SEED + index)
    progress(f"material {index + 1}/{len(plan.cubics)} {name} (n = {n:g}): float rows")
    rows, cubics, timers = _float_rows(spec, r, l, batch, rng)
    progress(f"material {index + 1}/{len(plan.cubics)} {name}: golden model on every input code")
    for rid, label, p, refused in width_plans:
        if p is None:
            rows.append({"id": rid, "label": label, "kind": "fixed", "errors": None,
                         **_timed(None), "pareto_error": None, "refused": refused,
                         "note": f"refused: {refused}"})
            continue
        if rid == "fixed-scene" and index not in fixed_cache:
            fixed_cache[index] = fixed_outputs(p.cfg, p.rom, index)
        undefined = p.undefined[index]        # n/a: a zone with too few input codes
        err = defined(code_errors(p.cfg, p.rom, index, n, r, l)[0].as_dict(), undefined)
        path = golden_path(p.cfg)
        codes = p.rom.codes(index)
        rows.append({"id": rid, "label": label, "kind": "fixed", "structure": p.cfg.structure, "errors": err,
                     "undefined": dict(undefined),
                     "grid": f"every input code ({p.cfg.x_sat.one + 1} codes)", "golden_path": path,
                     "pareto_error": err["total_abs"],
                     "widths": _widths_text(p.cfg), "datapath": p.cfg.describe(),
                     "codes": {"a": codes.a, "b": codes.b, "c": codes.c, "cutoff": codes.cutoff,
                               "adjust": codes.adjust},
                     "note": ("the golden model's run time per evaluation" if path == "numpy"
                              else "exact path: " + path.split(": ", 1)[1])})
    scene_fixed = next(row for row in rows if row["id"] == "fixed-scene")
    if measured is None:
        hw_errors = dict(scene_fixed["errors"])
        source = ("errors = the golden model's at the scene's widths (the RTL is proven bit-equal to it "
                  "on every input code by 'cubispec sim --exhaustive')")
    else:
        mine = measured["materials"][index]
        hw_errors = defined(mine["measured"], plan.undefined[index])
        source = ("errors measured on the output codes the simulated RTL delivered (exhaustive Verilator "
                  "proof), " + ("equal to the golden model's" if mine["equal"] else "NOT equal to the golden model's"))
    rows.append({"id": "hardware", "label": f"hardware unit ({hardware['clock_mhz']:g} MHz)", "kind": "hardware",
                 "errors": hw_errors, "undefined": scene_fixed["undefined"], "grid": scene_fixed["grid"],
                 "errors_measured_on_rtl": measured is not None,
                 **_timed(hardware["time_per_result_s"]), "pareto_error": hw_errors["total_abs"],
                 "latency_cycles": hardware["latency_cycles"], "latency_s": hardware["latency_s"],
                 "results_per_s": hardware["results_per_s"], "clock_mhz": hardware["clock_mhz"],
                 "clock_source": hardware["clock_source"],
                 "note": f"{source}; time per result = 1 / clock, "
                         f"one result per clock, latency {hardware['latency_cycles']} cycles"})
    return {"index": index, "name": name, "n": n, "variant": spec.variant, "q": spec.q, "g": spec.g,
            "zones": {"r": r, "l": l}, "rows": rows,
            "scene_cubic": {"a": cubic.a, "b": cubic.b, "c": cubic.c, "cutoff": cubic.cutoff}}, cubics, timers


def time_section(sec, own, golden):
    """Give ``sec``'s rows their times and the section its Pareto front and ties.

    ``own`` maps the float rows' ids to their :func:`time_methods` results;
    ``golden`` maps each golden-model row's id to ``(result, path)``, shared
    by every material (one timing per width set). Refused widths' rows have
    no time, and the hardware row's is exact: both come from
    :func:`material_section`.
    """
    for row in sec["rows"]:
        if row["id"] in own:
            row.update(_timed(own[row["id"]]), shortest_measurement_s=own[row["id"]]["shortest_s"])
        elif row["id"] in golden:
            t, path = golden[row["id"]]
            row.update(_timed(t), time_note=_time_note(path, t), shortest_measurement_s=t["shortest_s"])
    front, ties, beaten = front_verdicts([(row["id"], None if row["time_spread_s"] is None else
                                           (row["time_spread_s"][0], row["time_per_eval_s"], row["time_spread_s"][1]),
                                           row["pareto_error"]) for row in sec["rows"]])
    for row in sec["rows"]:
        row["on_front"] = row["id"] in front
        row["ties_with"] = ties.get(row["id"], [])
        row["dominated_by"] = beaten.get(row["id"], [])
    sec.update(pareto_front=front, pareto_ties=ties)
    return sec


def _beside(fn):
    """Start ``fn()`` in a forked process, beside this one; returns ``wait()``,
    which gives its result (or raises its exception).

    The report runs its stability study and the paper's claims so, after the
    timing (which must have the machine to itself) and while the plots are
    drawn: on two cores the two halves take about as long. Where ``fork`` is
    not there, ``fn`` runs here, at once.
    """
    if "fork" not in multiprocessing.get_all_start_methods():
        value = fn()
        return lambda: value
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)

    def child():
        try:
            send.send(("ok", fn()))
        except BaseException as e:     # handed to the parent, which raises it
            send.send(("error", e))

    # buffered output would be written once by each process
    sys.stdout.flush()
    sys.stderr.flush()
    proc = ctx.Process(target=child, daemon=True)
    proc.start()
    send.close()

    def wait():
        try:
            kind, value = recv.recv()
        except EOFError:
            proc.join()
            raise RuntimeError(f"the report's second process ended (exit code {proc.exitcode}) without a result") from None
        proc.join()
        if kind == "error":
            raise value
        return value
    return wait


class _Phases:
    """The report's phases, each timed (wall and CPU seconds) and closed by a
    progress line with its time: ``start(name)`` ends the phase before."""

    def __init__(self, progress):
        self.progress, self.times, self._open = progress, {}, None

    def start(self, name):
        self.end()
        self._open = (name, time.perf_counter(), time.process_time())

    def end(self):
        if self._open is None:
            return
        name, wall, cpu = self._open
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        self.times[name] = {"seconds": wall, "cpu_seconds": cpu}
        self.progress(f"{name}: {wall:.1f} s ({cpu:.1f} s CPU)")
        self._open = None

    def add(self, name, times, note):
        """A phase timed elsewhere (``{"seconds", "cpu_seconds"}``)."""
        self.times[name] = {**times, "note": note}
        self.progress(f"{name}: {times['seconds']:.1f} s ({times['cpu_seconds']:.1f} s CPU), {note}")


def build_report(plan, out_dir, deltas=DEFAULT_DELTAS, batch_log2=BATCH_LOG2, repeats=REPEATS, allowance=None,
                 claims=True, stability=True, render=True, fmax=None, progress=None, structures=None,
                 measured=None, min_seconds=MIN_MEASUREMENT_S, formal=None, synth="cached", proof=None):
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
        scene's widths (default: every one ``model.datapath.STRUCTURES`` has;
        ``"segmented"`` may be added: its units then join the cost chart).
    batch_log2, repeats : int
        Timing batch ``2^batch_log2`` and the number of measurements (their
        median, least and greatest are kept).
    min_seconds : float
        The least time of one measurement (:func:`time_methods`).
    allowance : float, optional
        The stability section's whole-range error allowed on top of each fit
        (default: the scene's ``[budget] total_abs``, else 1e-3;
        :func:`cubispec.analysis.stability.stability`).
    claims, stability, render : bool
        Include the paper's claims, the stability section, the rendered spheres.
    fmax : dict, optional
        ``{"fmax_mhz": ..., "source": ...}`` for the hardware row (a clock
        measured elsewhere); without it, ``synth`` decides.
    synth : True, False or "cached"
        ``True``: synthesise the unit (:func:`synthesized_fmax`, cached);
        ``"cached"``: only a cached synthesis (:func:`cached_fmax`);
        ``False``: none. Without a result every hardware number is assumed
        from the scene's ``clock_mhz``, and labelled so.
    progress : callable, optional
        One-line progress messages.
    measured : dict, optional
        The accuracy an exhaustive proof measured on the simulated RTL's
        outputs (:func:`cubispec.analysis.measure.rtl_accuracy`): the hardware
        rows then take their errors from it, and say so.
    formal : dict, optional
        The record of the unit's formal proof (``proof-formal.json``,
        :func:`cubispec.cli.prove.formal_record`): the page gives its verdict
        as one line.
    proof : dict, optional
        The exhaustive proof's ``verdict`` (``"PASS"`` / ``"FAIL"``),
        ``vectors`` and ``mismatches``, for the headline.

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
        structures = STRUCTURES
    structures = tuple(structures)
    progress = progress or _quiet
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    batch = 1 << batch_log2
    if synth not in (True, False, "cached"):
        raise ConfigError(f"synth must be True, False or 'cached', not {synth!r}")
    phases = _Phases(progress)
    phases.start("synthesis")
    if fmax is None and synth == "cached":
        progress("looking for cached synthesis results (no tool is run)")
        fmax = cached_fmax(plan)
    elif fmax is None and synth:
        progress(f"synthesising the unit on the {parse_target(plan.scene.hardware['target'])[0].title} "
                 "for its Fmax and resources (cached)")
        fmax = synthesized_fmax(plan, progress)
    hardware = _hardware(plan, fmax)

    phases.start("golden model and float rows")
    width_plans = _width_plans(plan, deltas, structures, progress)
    rng = np.random.default_rng(_SEED)
    timers, paths = {}, {}
    for rid, _, p, _ in width_plans:
        if p is not None:
            timers[("golden", rid)], paths[rid] = _golden_timer(p.cfg, p.rom, batch, rng)
    fixed_cache, sections = {}, []
    for i in range(len(plan.cubics)):
        sec, cubics, own = material_section(plan, i, width_plans, fixed_cache, hardware, batch, progress, measured)
        timers.update({(i, rid): t for rid, t in own.items()})
        sections.append((sec, cubics))
    phases.start("timing")
    progress(f"timing {len(timers)} software methods, interleaved: {repeats} rounds of at least "
             f"{min_seconds:g} s each per method")
    timed = time_methods(timers, repeats, min_seconds, progress)
    golden = {rid: (timed[("golden", rid)], paths[rid]) for rid in paths}

    def side():
        out, times = {}, {}
        for name, run, wanted in (("stability", lambda: run_stability(plan.scene, plan, allowance, progress=progress),
                                   stability), ("claims", paper_claims, claims)):
            if wanted:
                wall, cpu = time.perf_counter(), time.process_time()
                out[name] = run()
                times[name] = {"seconds": time.perf_counter() - wall, "cpu_seconds": time.process_time() - cpu}
        return out, times

    phases.end()
    if stability or claims:
        progress("the stability study" + (" and the paper's claims (n = 45, and the 17x search over n)" if claims
                                          else "") + ": in a second process, beside the plots")
    waiting = _beside(side) if stability or claims else (lambda: ({}, {}))

    phases.start("plots")
    materials, images = [], {}
    for i, (sec, cubics) in enumerate(sections):
        time_section(sec, {rid: t for (k, rid), t in timed.items() if k == i}, golden)
        fixed = fixed_cache[i]
        files = {"pareto": f"pareto_{i}", "curves": f"curves_{i}", "errors": f"errors_{i}"}
        progress(f"material {i + 1}/{len(plan.cubics)} {sec['name']}: plots")
        images[files["pareto"]] = _plot_pareto(sec)
        images[files["curves"]] = _plot_curves(sec, cubics, fixed)
        images[files["errors"]] = _plot_errors(sec, cubics, fixed)
        sec["plots"] = files
        materials.append(sec)

    phases.start("hardware cost")
    progress("hardware cost of each width set: Yosys resources" + {True: " (cached)", "cached": " from the cache",
                                                                   False: ": not synthesised (--no-synth)"}[synth])
    cost = unit_costs(width_plans, materials, synth, scene_resources=hardware["resources"], progress=progress,
                      target=hardware["target"])
    png = _plot_cost(cost)
    if png is not None:
        cost["plot"] = "cost"
        images["cost"] = png

    report = {
        "scene": plan.scene.path, "generator": "cubispec report", "tools": versions(),
        "datapath": plan.cfg.describe(), "widths": _widths_text(plan.cfg), "hardware": hardware,
        "timing": {"batch": batch, "repeats": repeats, "min_measurement_s": min_seconds,
                   "statistic": ("per method, the median, least and greatest of the measurements, each the "
                                 "time of runs x batch evaluations / (runs x batch); the methods measured "
                                 "in turn, once per round"),
                   "front_rule": FRONT_RULE,
                   "time_resolution": TIME_RESOLUTION, "exact_resolution": EXACT_RESOLUTION,
                   "machine": machine(),
                   "exact_path_batch": EXACT_PATH_BATCH},
        "deltas": list(deltas), "structures": list(structures), "materials": materials, "cost": cost,
        "formal": None if formal is None else {k: formal[k] for k in ("verdict", "passed", "solver", "checks")},
    }
    if render:
        phases.start("render")
        progress("rendering spheres")
        png = io.BytesIO()
        rr = render_scene(plan, png)
        images["render"] = png.getvalue()
        rr["image"] = "render"
        report["render"] = rr
    phases.start("waiting for the second process")
    side_out, side_times = waiting()
    phases.end()
    for name, t in side_times.items():
        phases.add(name, t, "in the second process, beside the plots")
    if stability:
        phases.start("stability plot")
        stab = side_out["stability"]
        png = _plot_stability(stab)
        if png is not None:
            stab["plot"] = "stability"
            images["stability"] = png
        report["stability"] = stab
    if claims:
        report["claims"] = side_out["claims"]
    phases.start("headline")
    if stability:
        budget = report["stability"]["budget"]
    else:
        budget = allowance if allowance is not None else (scene_budget(plan.scene) or (DEFAULT_ALLOWANCE,))[0]
    report["headline"] = headline(report, plan, variant_errors(plan), budget, proof)
    phases.end()
    report["plots"] = image_entries(images)
    # wall and CPU seconds per phase; writing the page and report.json, after them, is not in them
    report["phases"] = phases.times
    report["seconds"] = time.perf_counter() - t_start
    report = jsonable(report)
    text = json.dumps(report, indent=1, allow_nan=False)
    (out / "report.json").write_text(text + "\n", encoding="utf-8")
    (out / "index.html").write_text(render_html(report, images), encoding="utf-8")
    progress(f"wrote {out / 'index.html'} and {out / 'report.json'} in {report['seconds']:.1f} s")
    return report

