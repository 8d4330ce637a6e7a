"""A scene's unit on the FPGA: synthesised at its depth (or at every depth, to choose the cheapest
that meets a clock), against the bare multiplier measured in the same run.
"""

from dataclasses import asdict, dataclass
from pathlib import Path

from cubispec.model.errors import ConfigError
from cubispec.model.unit import INFERRED, dsp_at
from cubispec.tools.targets import ESTIMATE, default_target, dsp_modes, parse_target
from cubispec.tools.targets.flow import TARGET_MHZ, DeviceMisfit, check_options, synthesize, synthesize_baseline
from cubispec.tools.versions import versions
from cubispec.tools.yowasp import ToolError
from cubispec.tools.output import progress as _progress
from cubispec.hw.cost import plan_scene, unit_cost, unit_fit
from cubispec.hw.pipeline import pipeline
from cubispec.hw.verilog import verilog_text
from cubispec.analysis.netlist import SYNTHESIS, netlist_proof, skipped_record, unproven_record

__all__ = ["DepthChoice", "choose_depth", "unit_for", "scene_target", "synth_scene", "scene_report", "MATRIX",
           "matrix_scenes", "matrix_unit", "synth_matrix", "counted"]


# -- choosing the pipeline depth ---------------------------------------------
@dataclass(frozen=True)
class DepthChoice:
    """The outcome of :func:`choose_depth`."""

    depth: int
    met: bool
    reason: str


def choose_depth(fmax_by_depth, register_bits_by_depth, clock_mhz):
    """The pipeline depth (``multiplier_stages``) to build for ``clock_mhz``.

    Parameters
    ----------
    fmax_by_depth : mapping int -> float
        Measured Fmax (MHz) per depth.
    register_bits_by_depth : mapping int -> int
        Flip-flops per depth (same keys).
    clock_mhz : float
        The clock to meet.

    Returns
    -------
    DepthChoice
        Among the depths whose Fmax reaches the clock, the one with the fewest
        register bits (ties: the shallower one), ``met=True``. If none reaches
        it, the fastest depth (ties: fewer registers), ``met=False``.
    """
    if not fmax_by_depth:
        raise ConfigError("choose_depth needs at least one measured depth")
    missing = set(fmax_by_depth) - set(register_bits_by_depth)
    if missing:
        raise ConfigError(f"no register count for depth(s) {sorted(missing)}")
    if isinstance(clock_mhz, bool) or not isinstance(clock_mhz, (int, float)) or not clock_mhz > 0:
        raise ConfigError(f"clock_mhz must be a positive number, not {clock_mhz!r}")
    ok = [d for d, f in fmax_by_depth.items() if f >= clock_mhz]
    if ok:
        d = min(ok, key=lambda d: (register_bits_by_depth[d], d))
        return DepthChoice(d, True, f"multiplier_stages = {d} meets {clock_mhz:g} MHz "
                                    f"({fmax_by_depth[d]:.1f} MHz) with the fewest registers "
                                    f"({register_bits_by_depth[d]} bits)")
    d = max(fmax_by_depth, key=lambda d: (fmax_by_depth[d], -register_bits_by_depth[d], -d))
    return DepthChoice(d, False, f"no depth tried meets {clock_mhz:g} MHz; the fastest is "
                                 f"multiplier_stages = {d} ({fmax_by_depth[d]:.1f} MHz)")


def unit_verilog(spec):
    """The Verilog text and the latency of the unit ``spec``, whole."""
    return verilog_text(spec), pipeline(spec).latency


def unit_for(spec, fpga, device):
    """The unit ``spec`` built for ``device`` of the target ``fpga`` (whose
    DSP shape sets the timed schedule's limbs): its ``target`` that one, and
    a ``dsp`` that names another family's primitive ``"inferred"``."""
    if parse_target(spec.target) == (fpga, device):
        return spec
    return spec.replace(target=fpga.name(device), dsp=spec.dsp if spec.dsp in (INFERRED, fpga.family) else INFERRED)


def scene_target(plan, device=None):
    """The target string (``"<family>-<device>"``) of ``plan``'s scene:
    its ``[hardware] target`` (default: the registry's default target), with
    ``device`` in place of the scene's device when given.

    Raises
    ------
    ConfigError
        A target that names no family's device (``hardware.target``), or a
        ``device`` the family does not have.
    """
    fpga, named = parse_target(plan.scene.hardware["target"])
    return fpga.name(named if device is None else fpga.check_device(device))


def synth_scene(plan, clock_mhz=None, device=None, package=None, seeds=(1, 2, 3), cache_dir=None,
                progress=None, max_stages=4, baseline=True, target_mhz=TARGET_MHZ, unit=None, target=None,
                prove_netlist=True):
    """Synthesise a scene's unit (and the baseline multiplier).

    ``unit``: the :class:`~cubispec.model.unit.UnitSpec` to build (default
    the scene's, ``plan.unit``); the scene gives the target (``target``, a
    ``"<family>-<device>"``, replaces it; ``device`` replaces its device;
    ``package``: default the family's) and the clock.
    Without ``clock_mhz``, the unit's own ``multiplier_stages`` is built and
    checked against the scene's ``clock_mhz``. With it, ``multiplier_stages``
    0, 1, ... ``max_stages`` are tried in turn (register bits grow with the
    depth, so the first depth that meets the clock is the cheapest; the search
    stops there) and :func:`choose_depth` picks one. The chosen unit's
    netlist after synthesis is proven against the golden model
    (:func:`cubispec.analysis.netlist.netlist_proof`, cached) unless
    ``prove_netlist`` is false.

    The unit is built for the target (its DSP shape; a ``dsp`` of another
    family's primitive becomes ``"inferred"``) and refused before synthesis
    when it does not fit the device (:func:`cubispec.hw.cost.unit_fit`). On a
    target that is not timed the results have resources and no Fmax
    (``estimate`` says :data:`~cubispec.tools.targets.base.ESTIMATE`), and
    ``clock_mhz`` is refused.

    Returns
    -------
    dict
        ``unit`` (the chosen :class:`SynthResult`), ``stages``, ``tried``
        (depth -> :class:`SynthResult`), ``choice`` (:class:`DepthChoice` or
        ``None``), ``baseline`` (:class:`SynthResult` or ``None``) and
        ``ratio`` (unit median Fmax / baseline median Fmax), ``dsp18_needed``
        (the DSP blocks of its target that its product widths need by the rule of
        :func:`cubispec.hw.cost.unit_cost`, against the DSP blocks it uses),
        ``estimate`` (``None`` on a timed target), ``netlist`` (the chosen
        unit's netlist record: proven, failed, skipped or not provable, and why).

    Raises
    ------
    ConfigError
        A bad option, a unit that does not fit the device, or ``clock_mhz``
        on a target that is not timed.
    """
    target = scene_target(plan, device) if target is None else target
    fpga, device, package, seeds = check_options(target, device, package, seeds, clock_mhz, target_mhz)
    opts = dict(target=fpga.name(device), device=device, package=package, seeds=seeds, cache_dir=cache_dir,
                progress=progress, target_mhz=target_mhz)
    spec = unit_for(plan.unit if unit is None else unit, fpga, device)
    if clock_mhz is not None and not fpga.timed:
        raise ConfigError(f"--clock needs a timed target: {fpga.name(device)} is an {ESTIMATE}")
    misfit = unit_fit(spec)
    if misfit is not None:
        raise ConfigError(misfit)
    tried, choice = {}, None
    if clock_mhz is None:
        depths = [spec.multiplier_stages]
        clock = plan.scene.hardware["clock_mhz"]
    else:
        if not isinstance(max_stages, int) or max_stages < 0:
            raise ConfigError(f"max_stages must be an integer >= 0, not {max_stages!r}")
        depths = list(range(max_stages + 1))
        clock = clock_mhz
    for k in depths:
        text, latency = unit_verilog(spec.at_depth(k))
        tried[k] = synthesize(text, "specular", clock_mhz=clock, latency=latency,
                              label=f"unit, multiplier_stages = {k}", **opts)
        if clock_mhz is not None and tried[k].fmax_mhz >= clock_mhz:
            break
    if clock_mhz is not None:
        choice = choose_depth({k: r.fmax_mhz for k, r in tried.items()},
                              {k: r.resources["ff"] for k, r in tried.items()}, clock_mhz)
        if progress is not None:
            progress(choice.reason)
        stages = choice.depth
    else:
        stages = depths[0]
    base = synthesize_baseline(**opts) if baseline else None
    unit = tried[stages]
    netlist = (netlist_proof(spec.at_depth(stages), target=opts["target"], cache_dir=cache_dir, progress=progress)
               if prove_netlist else skipped_record())
    return {"unit": unit, "stages": stages, "tried": tried, "choice": choice, "baseline": base,
            "ratio": unit.fmax_mhz / base.fmax_mhz if base and fpga.timed else None,
            "dsp18_needed": unit_cost(spec.at_depth(stages))["dsp18"], "estimate": unit.estimate,
            "netlist": netlist}


def scene_report(out, scene_path):
    """The JSON-ready report of :func:`synth_scene`'s result (stable keys)."""
    u, b = out["unit"], out["baseline"]
    return {
        "scene": str(scene_path), "multiplier_stages": out["stages"],
        "choice": None if out["choice"] is None else asdict(out["choice"]),
        "unit": u.as_dict(),
        "tried": {str(k): {"fmax_mhz": r.fmax_mhz, "fmax_min": r.fmax_min, "fmax_max": r.fmax_max,
                           "ff": r.resources["ff"], "latency_cycles": r.latency_cycles}
                  for k, r in out["tried"].items()},
        "baseline": None if b is None else b.as_dict(),
        "fmax_ratio_to_baseline": out["ratio"],
        "dsp18_needed": out["dsp18_needed"], "estimate": out["estimate"],
        "netlist": out["netlist"],
        "tools": versions(),
    }


# -- the scene matrix --------------------------------------------------------
#: The scenes of the synthesis matrix, relative to the repository: the default
#: scene and every scene of ``scenes/matrix/`` (one material and many, every
#: structure, pruned and generic, n from 1 to 1e4, narrow and wide widths,
#: constant coefficients, user bits).
MATRIX = ("scenes/default.toml", "scenes/matrix")


def matrix_scenes(root="."):
    """The matrix's scene files under ``root``, in a fixed order."""
    out = []
    for entry in MATRIX:
        p = Path(root) / entry
        out += sorted(p.glob("*.toml")) if p.is_dir() else [p]
    return out


def matrix_unit(plan, dsp=None):
    """The unit of a matrix scene: the scene's own, or with ``dsp`` where its
    schedule is the timed one (``None``: as the scene says)."""
    unit = plan.unit
    return unit if dsp is None else unit.replace(dsp=dsp_at(dsp, unit.multiplier_stages))


def _matrix_row(job):
    """One scene of the matrix, synthesised at its own depth: a JSON-ready row.
    ``progress``: ``None`` or, in a worker process (which a caller's callable
    cannot reach), ``True`` for :func:`cubispec.tools.output.progress`."""
    path, seeds, cache_dir, target, dsp, progress, proof = job
    plan = plan_scene(path)
    unit = matrix_unit(plan, dsp)
    name = Path(path).stem
    fpga, device = parse_target(target)
    def unsynthesised(misfit=None, failed=None):      # a row that says why, and no numbers
        return {"scene": str(path), "name": name, "structure": plan.cfg.structure, "materials": len(plan.rom),
                "prune": unit.prune, "dsp": unit.dsp, "multiplier_stages": unit.multiplier_stages, "fmax_mhz": None,
                "fmax_min": None, "fmax_max": None, "resources": None, "dsp18_needed": None,
                "latency_cycles": None, "critical_path": None, "misfit": misfit, "failed": failed,
                "netlist": unproven_record(SYNTHESIS, f"not synthesised: {misfit or failed}")}
    misfit = unit_fit(unit_for(unit, fpga, device))
    if misfit is not None:
        return unsynthesised(misfit=misfit)
    say = _progress if progress is True else progress
    try:
        out = synth_scene(plan, target=target, seeds=seeds, cache_dir=cache_dir, baseline=False, unit=unit,
                          progress=None if say is None else lambda m: say(f"{name}: {m}"), prove_netlist=proof)
    except DeviceMisfit as e:
        # What only synthesis knows (the LUTs): the row says it, as a misfit
        # found before synthesis does.
        return unsynthesised(misfit=e.misfit)
    except ToolError as e:
        # One scene's tool crash (nextpnr-himbaechel-gatemate's wasm trap on
        # one unit, for one) is that row's result, not the whole matrix's end.
        cause = [ln.strip() for ln in e.tail if "trap" in ln or "ERROR" in ln][-1:]     # the tool's own last word
        return unsynthesised(failed="; ".join([e.summary] + cause))
    u = out["unit"]
    return {"scene": str(path), "name": name, "structure": plan.cfg.structure, "materials": len(plan.rom),
            "prune": unit.prune, "dsp": unit.dsp, "multiplier_stages": out["stages"], "fmax_mhz": u.fmax_mhz,
            "fmax_min": u.fmax_min, "fmax_max": u.fmax_max, "resources": u.resources,
            "dsp18_needed": out["dsp18_needed"], "latency_cycles": u.latency_cycles,
            "critical_path": u.critical_path, "misfit": None, "failed": None, "netlist": out["netlist"]}


def synth_matrix(paths, seeds=(1, 2, 3), jobs=2, target=None, cache_dir=None, progress=None, dsp=None,
                 prove_netlist=True):
    """Every scene of ``paths`` synthesised at its own depth on ``target``
    (``"<family>-<device>"``; default: the registry's default target), against
    the bare multiplier of the same run, in ``jobs`` worker processes (cached);
    ``dsp``: every timed unit's limb products written so (``None``: as each
    scene says; :func:`cubispec.tools.targets.dsp_modes`); ``prove_netlist``:
    as in :func:`synth_scene`, each row's ``netlist`` record. With ``jobs`` > 1,
    the workers report through :func:`cubispec.tools.output.progress` when
    ``progress`` is given (a callable cannot reach another process).

    Returns
    -------
    dict
        ``target`` (the target string), ``baseline`` (the bare multiplier's
        :class:`SynthResult`), ``rows`` (per scene, in the order of ``paths``:
        structure, materials, Fmax median, min and max, ``ratio`` to the bare
        multiplier's median, resources, ``dsp18_needed``, latency and critical
        path, ``netlist``) and ``worst`` (the row of the lowest ratio among
        those that :func:`counted`).
    """
    # The process pool (multiprocessing, logging: 5 to 10 ms) only here, not on
    # the start of every command (cli/main imports this module).
    from concurrent.futures import ProcessPoolExecutor
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"jobs must be an integer >= 1, not {jobs!r}")
    if dsp is not None and dsp not in dsp_modes():
        raise ConfigError(f"dsp must be None or one of {', '.join(map(repr, dsp_modes()))}, not {dsp!r}")
    target = default_target().name() if target is None else target
    base = synthesize_baseline(target=target, seeds=seeds, cache_dir=cache_dir, progress=progress)
    if jobs == 1:
        rows = [_matrix_row((str(p), tuple(seeds), cache_dir, target, dsp, progress, prove_netlist)) for p in paths]
    else:
        work = [(str(p), tuple(seeds), cache_dir, target, dsp, None if progress is None else True, prove_netlist)
                for p in paths]
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            rows = list(pool.map(_matrix_row, work))
    for row in rows:
        row["ratio"] = None if row["fmax_mhz"] is None else row["fmax_mhz"] / base.fmax_mhz
    timed = [r for r in rows if counted(r)]
    return {"target": target, "baseline": base, "rows": rows,
            "worst": min(timed, key=lambda r: r["ratio"]) if timed else None}


def counted(row):
    """Whether a matrix row's ratio counts (in the worst ratio and in the
    scenes that reach the floor): it has one, and its netlist after synthesis
    is not shown to be another circuit than the unit (an Fmax of that
    netlist is not the unit's)."""
    return row["ratio"] is not None and row.get("netlist", {}).get("proven") is not False
