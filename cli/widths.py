"""``cubispec widths``: the cheapest widths and structure for a scene's ``[budget]``."""

import math

from cubispec.tools.output import progress as _progress
from cubispec.analysis.widths import choose, formats_of
from cubispec.cli.common import add_target
from cubispec.hw.cost import COST_ORDER, retarget, unit_fit
from cubispec.hw.schedule import dsp_shape
from cubispec.model.errors import ConfigError
from cubispec.model.scene import load_scene
from cubispec.tools.output import dumps

__all__ = ["add_parser"]


def _num(v, rel=False):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{100 * v:.3f} %" if rel else f"{v:.5f}"


def report_text(choice):
    """The human summary of a :class:`~cubispec.model.widths.WidthChoice`."""
    p = choice.plan
    cfg = p.cfg
    lines = [f"scene {p.scene.path}: {len(p.rom)} material(s), input {cfg.x!r}, output {cfg.out!r}, "
             f"multiplier_stages {p.multiplier_stages}"]
    shape = dsp_shape(p.unit)
    blocks = f"{shape.a_bits}x{shape.b_bits}"
    label = "DSP18" if blocks == "18x18" else f"DSP {blocks}"
    where = "" if p.unit.target is None else f" of {p.unit.target}"
    lines.append("structures (cost = " + ", then ".join(COST_ORDER) + f"; {blocks} DSP rule{where} in docs/sweeps.md):")
    for o in choice.structures:
        if o.cost:
            c = o.cost
            what = (f"{c['dsp18']} {label}, {c['register_bits']} register bits, {c['rom_bits']} ROM bits; "
                    + ", ".join(f"{k} {v}" for k, v in o.widths.items()))
        else:
            what = o.note
        mark = "  <- chosen (cheapest that meets the budget)" if o.status == "chosen" else ""
        lines.append(f"  {o.structure:10} {o.status:11} {what}{mark}")
    lines.append(f"chosen: structure {choice.structure}; [datapath] "
                 + ", ".join(f"{k} = {v}" for k, v in choice.widths.items())
                 + (f" (unused by {choice.structure}: " + ", ".join(choice.fixed) + ")" if choice.fixed else ""))
    c = choice.cost
    lines.append("formats: " + ", ".join(f"{k} {v}" for k, v in formats_of(cfg).items()))
    lines.append(f"cost: {c['dsp18']} {blocks} DSP blocks ({c['multipliers']} multipliers: {c['multiplier_widths']}), "
                 f"{c['register_bits']} register bits, {c['rom_bits']} ROM bits, latency {c['latency']} cycles")
    lines.append(f"certified at every input code 0 .. {cfg.x_sat.one} of every material (golden model), "
                 "error (budget):")
    by_mat = {}
    for r in choice.requirements:
        by_mat.setdefault(r.material, {})[r.metric] = r
    lines.append(f"  {'material':12} {'n':>8} {'epicentre rel':>24} {'blooming abs':>22} {'total abs':>22}")
    reasons = []
    for (name, cu), e, undefined in zip(p.cubics, choice.errors, p.undefined):
        cells = []
        for metric in ("epicentre_rel", "blooming_abs", "total_abs"):
            rel = metric == "epicentre_rel"
            req = by_mat.get(name, {}).get(metric)
            value = "n/a" if metric in undefined else _num(e[metric], rel)
            cells.append(f"{value} ({_num(req.threshold, rel) if req else 'none'})")
        lines.append(f"  {name:12} {cu.n:8g} {cells[0]:>24} {cells[1]:>22} {cells[2]:>22}")
        reasons += [f"  n/a: {name} {metric}: {why}" for metric, why in undefined.items()
                    if metric in ("epicentre_rel", "blooming_abs")]
    lines += reasons
    lines.append("minimal: one bit less in any step breaks the budget:")
    for d in choice.drops:
        step = f"{d.key} {d.value} -> {d.value - 1}" if d.value > 0 else f"{d.key} 0"
        lines.append(f"  {step:22} {d.why}")
    lines.append(f"({choice.evaluations} configurations evaluated on every input code)")
    return "\n".join(lines)


def cmd_widths(args):
    """``cubispec widths``: exit status 0, or ConfigError (exit 2) for a bad
    or infeasible budget."""
    scene = load_scene(args.scene)
    if args.target is not None:
        scene = retarget(scene, args.target, None if args.quiet else _progress)
    choice = choose(scene, progress=None if args.quiet else _progress)
    # The search ranks units that do not fit the named device last: one that
    # still does not fit means none that meets the budget does.
    misfit = None if scene.hardware["target"] is None else unit_fit(choice.plan.unit)
    if misfit is not None:
        raise ConfigError(f"{scene.path}: no widths that meet the budget fit the device: {misfit}")
    if args.json:
        print(dumps(choice.as_dict()))
    else:
        print(report_text(choice))
    return 0


def add_parser(subparsers):
    """Add ``widths`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = subparsers.add_parser("widths", description="Search the cheapest widths and structure that meet the scene's [budget] on every input code of every material, and show that dropping any one bit breaks it.", help="the cheapest widths and structure that meet the scene's [budget]")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    add_target(p, "the widths are chosen for (only units that fit it)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_widths)
    return p
