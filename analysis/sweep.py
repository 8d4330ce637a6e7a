"""``cubispec sweep``: what each bit buys, over a grid of datapath parameters.

``cubispec sweep SCENE --vary coef_frac=8:24 --vary x_frac=10:20 -o DIR``
evaluates the scene's unit at every point of the grid (the product of the
``--vary`` lists) and, per material, records the errors of the fixed-point
unit against ``x**n`` at every input code (zone metrics), the float fit's own
error, and the cost (multipliers and their operand widths, 18x18 DSP blocks,
ROM bits, register bits, latency; ``hw/cost.py``). It writes
``DIR/sweep.csv`` and two plots, ``DIR/error_vs_width.png`` and
``DIR/error_vs_cost.png`` (one curve per material).

Points run in parallel in processes (``--jobs N``, ``concurrent.futures``),
or on a Dask distributed cluster (``--scheduler ADDRESS``; its workers need
``cubispec`` importable). Every point is planned before any runs, so a bad
``--vary`` (an unknown parameter, a bad range, a width the scene cannot
have) is one line and exit status 2 with nothing written; the files are
written through temporary files and renames. ``docs/sweeps.md`` lists the
parameters and the CSV columns.
"""

import copy
import csv
import io
import itertools
import tomllib
import json
import math
import re
from dataclasses import replace
from pathlib import Path

from cubispec.model.errors import ConfigError
from cubispec.model.scene import DEFAULTS, STEP_NAMES, load_scene, parse_scene, plan as make_plan
from cubispec.model.unit import dsp_at
from cubispec.tools.output import quiet
from cubispec.tools.targets import RESOURCE_KEYS
from cubispec.tools.targets.flow import synthesize
from cubispec.hw.cost import retarget, unit_cost, unit_fit
from cubispec.hw.pipeline import pipeline
from cubispec.hw.verilog import verilog_text
from cubispec.analysis.measure import material_rows
from cubispec.analysis.widths import formats_of

__all__ = ["MAX_POINTS", "COLUMNS", "SYNTH_COLUMNS", "PARAMETERS", "parse_vary", "toml_text", "grid", "sweep_point", "run_sweep", "csv_text", "plot_width", "plot_cost"]


#: No sweep has more points than this.
MAX_POINTS = 20000


#: Per-material error columns (the unit against x^n at every input code) and
#: the same for the float fit (prefixed ``fit_``).
ERROR_COLUMNS = ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs", "mean_abs", "rms", "monotone")


FIT_COLUMNS = tuple("fit_" + c for c in ERROR_COLUMNS)


FORMAT_COLUMNS = ("structure", "x", "z", "x2", "x3", "a", "b", "c", "out")


COST_COLUMNS = ("multipliers", "const_multipliers", "multiplier_widths", "max_operand_width", "dsp18",
                "rom_bits", "register_bits", "latency", "multiplier_stages")


#: Every column after the varied parameters (``point`` comes first, then one
#: column per ``--vary`` parameter, in the order given).
COLUMNS = FORMAT_COLUMNS + ("material", "n", "variant") + ERROR_COLUMNS + FIT_COLUMNS + COST_COLUMNS


#: With ``--synth``: the point's unit synthesised, placed and routed on the
#: scene's target (``tools/targets/flow.py``; one result per point, repeated on
#: its material rows): the normalised resource record
#: (:data:`~cubispec.tools.targets.base.RESOURCE_KEYS`) and the Fmax.
#: ``synth_target`` names the target, ``synth_native`` holds the family's own
#: cell counts (JSON), ``synth_status`` is ``timed``, or "estimate: no open
#: timing" on a target that is not timed (no Fmax then), or "does not fit:
#: ..." for a point that does not fit the device and was not synthesised
#: (``hw/cost.py``'s ``unit_fit``; no numbers then).
SYNTH_COLUMNS = (*(f"synth_{key}" for key in RESOURCE_KEYS), "synth_fmax_mhz", "synth_fmax_min", "synth_fmax_max",
                 "synth_target", "synth_native", "synth_status")


def _parameters():
    """``{name: (where, key, kind)}`` of every parameter ``--vary`` takes."""
    params = {}
    for key, default in DEFAULTS["datapath"].items():
        if isinstance(default, dict):
            continue
        if key == "coef_int":
            kind = "int_or_auto"
        elif isinstance(default, bool):
            kind = "bool"
        elif isinstance(default, int):
            kind = "int"
        elif isinstance(default, float):
            kind = "float"
        else:
            kind = "str"
        params[key] = ("datapath", key, kind)
    params["x_frac"] = ("datapath", "input_bits", "x_frac")       # input_bits - 1
    for step in STEP_NAMES:
        params[f"{step}_rounding"] = ("step_rounding", step, "str")
    params["multiplier_stages"] = ("hardware", "multiplier_stages", "int")
    params["variant"] = ("material", "variant", "str")            # every material's fit
    return params


PARAMETERS = tuple(_parameters())


_INT = re.compile(r"^[+-]?\d+$")


def _ints(name, spec):
    out = []
    for item in spec.split(","):
        item = item.strip()
        parts = item.split(":")
        if len(parts) == 1 and _INT.match(item):
            out.append(int(item))
            continue
        if len(parts) in (2, 3) and all(_INT.match(p.strip()) for p in parts):
            a, b = int(parts[0]), int(parts[1])
            s = int(parts[2]) if len(parts) == 3 else 1
            if s < 1:
                raise ConfigError(f"--vary {name}={spec}: the step of {item!r} must be >= 1")
            if a > b:
                raise ConfigError(f"--vary {name}={spec}: range {item!r} is empty (start > end)")
            if (b - a) // s + 1 > MAX_POINTS:
                raise ConfigError(f"--vary {name}={spec}: range {item!r} has more than {MAX_POINTS} values")
            out.extend(range(a, b + 1, s))
            continue
        raise ConfigError(f"--vary {name}={spec}: expected integers as a:b, a:b:step or a,b,c, not {item!r}")
    return out


def parse_vary(text, params=None):
    """``"NAME=SPEC"`` -> ``(name, [values])``: integers as ``a:b`` (inclusive),
    ``a:b:step`` or ``a,b,c`` (ranges may be listed: ``8:12,16``); other
    parameters as comma lists (``rounding=floor,half_up``, ``output_one_bit=true,false``)."""
    params = params or _parameters()
    if "=" not in text:
        raise ConfigError(f"--vary {text}: expected NAME=VALUES, like coef_frac=8:24")
    name, spec = (t.strip() for t in text.split("=", 1))
    if name not in params:
        raise ConfigError(f"--vary {text}: unknown parameter {name!r} (expected one of {', '.join(params)})")
    if not spec:
        raise ConfigError(f"--vary {text}: no values")
    kind = params[name][2]
    if kind in ("int", "x_frac"):
        values = _ints(name, spec)
    elif kind == "int_or_auto":
        values = []
        for item in spec.split(","):
            values += ["auto"] if item.strip() == "auto" else _ints(name, item)
    elif kind == "bool":
        values = []
        for item in spec.split(","):
            low = item.strip().lower()
            if low not in ("true", "false"):
                raise ConfigError(f"--vary {text}: expected true or false, not {item.strip()!r}")
            values.append(low == "true")
    elif kind == "float":
        values = []
        for item in spec.split(","):
            try:
                values.append(float(item))
            except ValueError:
                raise ConfigError(f"--vary {text}: expected numbers, not {item.strip()!r}") from None
    else:
        values = [item.strip() for item in spec.split(",")]
        if any(not v for v in values):
            raise ConfigError(f"--vary {text}: an empty value in the list")
    if len(set(map(repr, values))) != len(values):
        raise ConfigError(f"--vary {text}: a value is listed twice")
    return name, values


# -- scenes for grid points ---------------------------------------------------------
def _key(k):
    return k if re.match(r"^[A-Za-z0-9_-]+$", k) else json.dumps(k)


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"not a finite number: {v!r}")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise ConfigError(f"cannot write {v!r} as TOML")


def toml_text(data):
    """A TOML document for ``data`` (tables, arrays of tables and scalars)."""
    out = []

    def table(prefix, d):
        scalars = [(k, v) for k, v in d.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))]
        if prefix and (scalars or not d):
            out.append(f"[{prefix}]")
        for k, v in scalars:
            out.append(f"{_key(k)} = {_value(v)}")
        for k, v in d.items():
            name = f"{prefix}.{_key(k)}" if prefix else _key(k)
            if isinstance(v, dict):
                table(name, v)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for item in v:
                    out.append(f"[[{name}]]")
                    for ik, iv in item.items():
                        out.append(f"{_key(ik)} = {_value(iv)}")
    table("", data)
    return "\n".join(out) + "\n"


def _raw_scene(path):
    """The scene file as TOML data, once it has passed as a scene whole: a
    bad scene is refused with its own key and reason (an unknown key, a
    ``[datapath]`` that is not a table, a NaN), not as a grid point's."""
    load_scene(path)
    return tomllib.loads(Path(path).read_bytes().decode("utf-8"))


def _apply(raw, assignment, params):
    """The raw scene dict with the grid point's values set."""
    data = copy.deepcopy(raw)
    data.pop("budget", None)          # a sweep evaluates the widths it is given
    for name, value in assignment:
        where, key, kind = params[name]
        if where == "datapath":
            data.setdefault("datapath", {})[key] = value + 1 if kind == "x_frac" else value
        elif where == "step_rounding":
            data.setdefault("datapath", {}).setdefault("step_rounding", {})[key] = value
        elif where == "hardware":
            hw = data.setdefault("hardware", {})
            hw[key] = value
            if key == "multiplier_stages" and "dsp" in hw:
                hw["dsp"] = dsp_at(hw["dsp"], value)
        elif where == "material":
            for m in data.get("material", []):
                if isinstance(m, dict):
                    m[key] = value
    return data


def _plan_point(raw, path, assignment, params):
    text = toml_text(_apply(raw, assignment, params))
    return make_plan(parse_scene(text, str(path)))


def point_text(assignment):
    return ", ".join(f"{k}={'true' if v is True else 'false' if v is False else v}" for k, v in assignment)


def grid(scene_path, varies, progress=None):
    """Every point of the grid, planned: a list of ``(assignment, Plan)``
    where ``assignment`` is ``((name, value), ...)`` in ``--vary`` order.

    ``varies`` is a list of ``"NAME=SPEC"`` strings. Raises
    :class:`ConfigError` (one line) for a bad ``--vary`` or a point the scene
    cannot have, before anything is evaluated.
    """
    params = _parameters()
    if not varies:
        raise ConfigError("sweep: give at least one --vary NAME=VALUES")
    parsed = []
    for text in varies:
        head, eq, spec = text.partition("=")
        if "+" in head and eq:
            # Tied parameters: every one of them takes each value in turn.
            group = [parse_vary(f"{h.strip()}={spec}", params) for h in head.split("+")]
            if any(vs != group[0][1] for _, vs in group):
                raise ConfigError(f"--vary {text}: tied parameters must take the same kind of values")
            parsed.append((tuple(n for n, _ in group), group[0][1]))
        else:
            name, values = parse_vary(text, params)
            parsed.append(((name,), values))
    names = [n for group, _ in parsed for n in group]
    for n in set(names):
        if names.count(n) > 1:
            raise ConfigError(f"--vary {n}: given twice (list its values in one --vary)")
    if "x_frac" in names and "input_bits" in names:
        raise ConfigError("--vary x_frac and --vary input_bits set the same width; give one of them")
    count = math.prod(len(vs) for _, vs in parsed)
    if count > MAX_POINTS:
        raise ConfigError(f"sweep: {count} points is more than {MAX_POINTS}; narrow the --vary ranges")
    raw = _raw_scene(scene_path)
    # Each value on its own first, so that an error names the one bad value.
    for group, values in parsed:
        for v in values:
            one = tuple((name, v) for name in group)
            try:
                _plan_point(raw, scene_path, one, params)
            except ConfigError as e:
                raise ConfigError(f"--vary {'+'.join(group)}: value {point_text(one[:1]).split('=', 1)[1]}: {e}") from None
    points = []
    for combo in itertools.product(*(vs for _, vs in parsed)):
        assignment = tuple((name, v) for (group, _), v in zip(parsed, combo) for name in group)
        try:
            points.append((assignment, _plan_point(raw, scene_path, assignment, params)))
        except ConfigError as e:
            raise ConfigError(f"--vary: point {point_text(assignment)}: {e}") from None
        if progress and len(points) % 200 == 0:
            progress(f"sweep: planned {len(points)}/{count} points")
    return points


# -- one point ------------------------------------------------------------------
def _synth_columns(plan, seeds):
    misfit = unit_fit(plan.unit)
    if misfit is not None:
        return {**dict.fromkeys(SYNTH_COLUMNS), "synth_target": plan.scene.hardware["target"],
                "synth_status": f"does not fit: {misfit}"}
    res = synthesize(verilog_text(plan.unit), "specular", target=plan.scene.hardware["target"], seeds=seeds,
                     clock_mhz=plan.scene.hardware["clock_mhz"], latency=pipeline(plan.unit).latency)
    cols = {f"synth_{key}": res.resources[key] for key in RESOURCE_KEYS}
    cols.update(synth_fmax_mhz=res.fmax_mhz, synth_fmax_min=res.fmax_min, synth_fmax_max=res.fmax_max,
                synth_target=res.target, synth_native=json.dumps(res.resources["native"], sort_keys=True),
                synth_status=res.estimate or "timed")
    return cols


def sweep_point(index, assignment, plan, synth_seeds=None):
    """The CSV rows (one per material, as dicts) of one grid point. Runs in
    a worker process (or a Dask worker): it only needs the arguments. With
    ``synth_seeds``, the point's unit is also synthesised (cached by
    ``tools/targets/flow.py``) and :data:`SYNTH_COLUMNS` are filled."""
    cfg = plan.cfg
    cost = unit_cost(plan.unit)
    cost["multiplier_stages"] = plan.multiplier_stages
    has = formats_of(cfg)       # the steps this structure has; the others stay empty
    formats = {"structure": cfg.structure, **{k: has.get(k, "") for k in FORMAT_COLUMNS[1:]}}
    synth = _synth_columns(plan, synth_seeds) if synth_seeds else {}
    rows = []
    for r in material_rows(plan):
        row = {"point": index, **formats, "material": r["name"], "n": r["n"], "variant": r["variant"]}
        for c in ERROR_COLUMNS:
            row[c] = r["errors"][c]
            row["fit_" + c] = r["float_errors"][c]
        row.update({c: cost[c] for c in COST_COLUMNS})
        row.update(synth)
        row.update(assignment)       # a varied parameter's column holds the value asked for
        rows.append(row)
    return rows


def _run_local(points, jobs, progress, synth_seeds=None):
    results = {}
    if jobs <= 1:
        for i, (assignment, plan) in enumerate(points):
            results[i] = sweep_point(i, assignment, plan, synth_seeds)
            progress(len(results))
        return results
    # The process pool (multiprocessing, logging: 5 to 10 ms) only for jobs > 1,
    # not on the start of every command (cli/main imports this module).
    from concurrent.futures import ProcessPoolExecutor, as_completed
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(sweep_point, i, a, p, synth_seeds): i for i, (a, p) in enumerate(points)}
        for f in as_completed(futures):
            results[futures[f]] = f.result()
            progress(len(results))
    return results


def _run_dask(points, address, progress, synth_seeds=None):
    try:
        # Dask is optional (a dev extra; 0.35 s to import): only --scheduler needs it.
        from distributed import Client
    except ImportError:
        raise ConfigError("--scheduler needs the 'distributed' package (pip install dask distributed)") from None
    try:
        client = Client(address, timeout="20s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise ConfigError(f"--scheduler {address}: cannot connect to the Dask scheduler ({e})") from None
    try:
        futures = [client.submit(sweep_point, i, a, p, synth_seeds, pure=False) for i, (a, p) in enumerate(points)]
        results = {}
        for i, f in enumerate(futures):          # progress in grid order
            results[i] = f.result()
            progress(len(results))
        return results
    finally:
        client.close()


def run_sweep(scene_path, varies, jobs=1, scheduler=None, progress=None, synth_seeds=None, target=None):
    """All rows of a sweep, in grid order (point, then ROM order), and the
    names of the varied parameters. ``synth_seeds``: also synthesise every
    point with these nextpnr seeds (:data:`SYNTH_COLUMNS`). ``target``
    (``"<family>-<device>"``): every point built, costed and synthesised for
    it instead of the scene's ``hardware.target``
    (:func:`cubispec.hw.cost.retarget`)."""
    say = progress or quiet
    points = grid(scene_path, varies, progress=say)
    if target is not None:
        points = [(a, replace(p, scene=retarget(p.scene, target, say if i == 0 else None)))
                  for i, (a, p) in enumerate(points)]
    names = [n for n, _ in points[0][0]]
    n = len(points)
    say(f"sweep: {n} point(s) x {len(points[0][1].rom)} material(s)"
        + (f" on Dask scheduler {scheduler}" if scheduler else f", {jobs} process(es)" if jobs > 1 else ""))
    step = max(1, n // 20)

    def tick(done):
        if done == n or done % step == 0:
            say(f"sweep: {done}/{n} points")

    results = (_run_dask(points, scheduler, tick, synth_seeds) if scheduler
               else _run_local(points, jobs, tick, synth_seeds))
    return [row for i in range(n) for row in results[i]], names


def _cell(v):
    if v is None:                  # a metric that is n/a (model.scene.undefined_metrics)
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return str(v)


def csv_text(rows, names):
    """The CSV: ``point``, the varied parameters, then :data:`COLUMNS`
    (less those a varied parameter already names: ``structure``, ``variant``,
    ``multiplier_stages``)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    header = ["point", *names, *(c for c in COLUMNS if c not in names)]
    header += [c for c in SYNTH_COLUMNS if rows and c in rows[0]]
    w.writerow(header)
    for row in rows:
        w.writerow([_cell(row[c]) for c in header])
    return buf.getvalue()


def _figure(ncols, width=5.2, height=4.0):
    # matplotlib (about 0.45 s) only when a plot is drawn: every command imports this module (cli/main).
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width * ncols, height), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]


def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _materials(rows):
    seen = {}
    for r in rows:
        seen.setdefault(r["material"], r["n"])
    return list(seen.items())


def _positive(v):
    return max(v, 1e-9)


def plot_width(rows, names):
    """PNG bytes: the whole-range max abs error against each varied
    parameter, the best over the other parameters, one curve per material;
    dashed, the float fit's own error."""
    groups = []
    for name in names:          # tied parameters (equal in every row) share one panel
        for g in groups:
            if all(r[name] == r[g[0]] for r in rows):
                g.append(name)
                break
        else:
            groups.append([name])
    fig, axes = _figure(len(groups))
    for ax, group in zip(axes, groups):
        name = group[0]
        values = []
        for r in rows:
            if r[name] not in values:
                values.append(r[name])
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        xs = values if numeric else list(range(len(values)))
        for mat, n in _materials(rows):
            best = [min(r["total_abs"] for r in rows if r["material"] == mat and r[name] == v) for v in values]
            line, = ax.plot(xs, [_positive(b) for b in best], marker="o", ms=3, label=f"{mat} (n = {n:g})")
            fit = min(r["fit_total_abs"] for r in rows if r["material"] == mat)
            ax.axhline(_positive(fit), color=line.get_color(), ls="--", lw=0.8)
        if not numeric:
            ax.set_xticks(xs, [str(v) for v in values])
        elif all(isinstance(v, int) for v in values):
            ax.xaxis.get_major_locator().set_params(integer=True)
        ax.set_yscale("log")
        ax.set_xlabel(" = ".join(group))
        ax.set_ylabel("whole-range max |y - x^n|")
        ax.set_title(f"error vs {' = '.join(group)}\n(best over the other parameters; dashed: float fit)", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    return _png(fig)


def plot_cost(rows):
    """PNG bytes: the whole-range max abs error against register bits and
    against 18x18 DSP blocks: every point, and each material's Pareto front."""
    fig, axes = _figure(2)
    for ax, key, label in ((axes[0], "register_bits", "register bits"), (axes[1], "dsp18", "18x18 DSP blocks")):
        for mat, n in _materials(rows):
            pts = sorted((r[key], r["total_abs"]) for r in rows if r["material"] == mat)
            sc = ax.scatter([p[0] for p in pts], [_positive(p[1]) for p in pts], s=8, alpha=0.35)
            front, best = [], math.inf
            for c, e in pts:
                if e < best:
                    best = e
                    front.append((c, e))
            front.append((pts[-1][0], best))      # the front holds to the largest cost
            ax.step([p[0] for p in front], [_positive(p[1]) for p in front], where="post",
                    color=sc.get_facecolor()[0][:3], label=f"{mat} (n = {n:g})")
        ax.set_yscale("log")
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.set_xlabel(label)
        ax.set_ylabel("whole-range max |y - x^n|")
        ax.set_title(f"error vs cost ({label}); line: best at that cost or less", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    return _png(fig)
