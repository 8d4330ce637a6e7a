"""``cubispec report``: the HTML and JSON report."""

import argparse
import sys
from pathlib import Path

from cubispec.analysis.netlist import record_text
from cubispec.cli.args import integer, number
from cubispec.cli.common import add_target, output_dir
from cubispec.model.errors import ConfigError
from cubispec.tools.output import progress as _progress
from cubispec.report.cost import fronts_line
from cubispec.report.headline import headline_lines
from cubispec.report.build import BATCH_LOG2, DEFAULT_DELTAS, MIN_MEASUREMENT_S, REPEATS, build_report, fmax_from_json
from cubispec.hw.cost import plan_scene
from cubispec.tools.targets.flow import SynthError

__all__ = ["add_parser"]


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
    p = subparsers.add_parser("report", description="Write an HTML and JSON report of the scene: every method's error against its run time, each width set's error against its hardware cost, pictures, the stability study and the paper's claims.", help="HTML + JSON report: every method's error against run time, "
                                             "plots, rendered spheres, stability, the paper's claims")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    add_target(p, "the report's unit is built and synthesised for")
    p.add_argument("-o", "--output", required=True, help="output directory (index.html, its images inside it; report.json)")
    p.add_argument("--deltas", type=_int_list, default=DEFAULT_DELTAS,
                   help="fraction-bit offsets of the extra golden-model rows (default -4,4; a list that starts "
                        "with a minus needs '=', as argparse takes -4,4 for an option: --deltas=-4,4)")
    p.add_argument("--batch-log2", type=integer("--batch-log2", 4, 26), default=BATCH_LOG2,
                   help=f"timing batch 2^K inputs (default {BATCH_LOG2}: 2^{BATCH_LOG2} float64 values stay in "
                        "the cache, where wider batches' page faults blur the times)")
    p.add_argument("--repeats", type=integer("--repeats", 1, 100), default=REPEATS,
                   help=f"measurements per row, the rows measured in turn each round: their median, least and "
                        f"greatest are reported (default {REPEATS})")
    p.add_argument("--min-seconds", type=number("--min-seconds", 0, 10), default=MIN_MEASUREMENT_S,
                   help="the least time of one measurement: the batch is run as many times over as that takes "
                        f"(default {MIN_MEASUREMENT_S:g})")
    p.add_argument("--budget", dest="allowance", type=number("--budget", 0, 1, lo_open=True, hi_open=True), default=None,
                   help="the stability section's whole-range allowance on top of each fit (default: the scene's "
                        "[budget] total_abs, else 1e-3)")
    p.add_argument("--fmax", type=number("--fmax", lo=0, lo_open=True, unit="of MHz"), default=None, help="the hardware row's clock in MHz (a measured Fmax)")
    p.add_argument("--synth-json", default=None, help="read the Fmax from 'cubispec synth --json' output")
    p.add_argument("--no-synth", action="store_true",
                   help="do not synthesise the unit: every hardware number is then assumed from the scene's "
                        "clock_mhz, and labelled so, and the cost chart counts DSP blocks by the tiling rule "
                        "(default: synthesise it on the scene's target, cached, for its measured Fmax and resources, and "
                        "run Yosys on each width set for the cost chart)")
    p.add_argument("--no-claims", action="store_true", help="leave out the paper's claims (about 10 s)")
    p.add_argument("--no-stability", action="store_true", help="leave out the stability section")
    p.add_argument("--no-render", action="store_true", help="leave out the rendered spheres")
    p.set_defaults(func=cmd_report)
    return p


def cmd_report(args):
    """``cubispec report``: writes the report; returns 0 (1 when synthesis
    fails, or its netlist is not the unit: the report is written and says so)."""
    if args.fmax is not None and args.synth_json is not None:
        raise ConfigError("cubispec report: give --fmax or --synth-json, not both")
    if args.no_synth and (args.fmax is not None or args.synth_json is not None):
        raise ConfigError("cubispec report: --no-synth assumes the scene's clock; give it or --fmax/--synth-json, "
                          "not both")
    output_dir(args.output)
    p = plan_scene(args.scene, _progress, target=args.target)   # a bad scene stops here, before any output
    fmax = None
    if args.fmax is not None:
        fmax = {"fmax_mhz": args.fmax, "source": "--fmax"}
    elif args.synth_json is not None:
        fmax = fmax_from_json(args.synth_json)
    try:
        rep = build_report(p, args.output, deltas=args.deltas, batch_log2=args.batch_log2, repeats=args.repeats,
                           allowance=args.allowance, claims=not args.no_claims, stability=not args.no_stability,
                           render=not args.no_render, fmax=fmax, progress=_progress, min_seconds=args.min_seconds,
                           synth=not args.no_synth)
    except SynthError as e:
        print(f"cubispec report: synthesis of the unit failed (--no-synth skips it): {e}", file=sys.stderr)
        return 1
    out = Path(args.output)
    for line in headline_lines(rep["headline"]):
        print(line)
    print(f"report: {out / 'index.html'} (one file, its {len(rep['plots'])} images inside; "
          f"numbers in {out / 'report.json'})")
    hw = rep["hardware"]
    print(f"  hardware: {hw['clock_mhz']:.1f} MHz, latency {hw['latency_cycles']} cycles; {hw['clock_source']}")
    for sec in rep["materials"]:
        front = ", ".join(next(r["label"] for r in sec["rows"] if r["id"] == i) for i in sec["pareto_front"])
        print(f"  {sec['name']:12} n = {sec['n']:<8g} Pareto front: {front}")
    print("  phases: " + ", ".join(f"{k} {v['seconds']:.1f} s" for k, v in rep["phases"].items())
          + f"; {rep['seconds']:.1f} s in all")
    print("  " + fronts_line(rep["cost"]))
    net = hw.get("netlist")
    if net is not None and net["proven"] is False:
        print(f"cubispec report: the synthesised netlist is {record_text(net)}", file=sys.stderr)
        return 1
    return 0

