"""``cubispec sweep``: errors and cost over a grid of datapath parameters."""


from cubispec.cli.args import integer
from cubispec.cli.common import add_target, output_dir
from cubispec.model.errors import ConfigError
from cubispec.tools.files import write_atomic
from cubispec.tools.output import progress as _progress
from cubispec.analysis.sweep import point_text, csv_text, plot_cost, plot_width, run_sweep

__all__ = ["add_parser"]


def cmd_sweep(args):
    """``cubispec sweep``: returns the exit status."""
    if args.scheduler and args.jobs != 1:
        raise ConfigError("sweep: give --jobs N or --scheduler ADDRESS, not both")
    out = output_dir(args.output)
    rows, names = run_sweep(args.scene, args.vary, jobs=args.jobs, scheduler=args.scheduler,
                            progress=None if args.quiet else _progress,
                            synth_seeds=tuple(range(1, args.synth + 1)) if args.synth else None,
                            target=args.target)
    files = {"sweep.csv": csv_text(rows, names).encode(),
             "error_vs_width.png": plot_width(rows, names),
             "error_vs_cost.png": plot_cost(rows)}
    out.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        write_atomic(out / name, data)
    points = len({r["point"] for r in rows})
    print(f"sweep of {args.scene}: {points} point(s), {len(rows)} row(s): " + ", ".join(str(out / f) for f in files))
    best = {}
    for r in rows:
        if r["material"] not in best or r["total_abs"] < best[r["material"]]["total_abs"]:
            best[r["material"]] = r
    for mat, r in best.items():
        print(f"  {mat:12} best whole-range error {r['total_abs']:.5f} (fit {r['fit_total_abs']:.5f}) at "
              + point_text(tuple((k, r[k]) for k in names)) + f", {r['dsp18']} DSP18, {r['register_bits']} register bits")
    return 0


def add_parser(subparsers):
    """Add ``sweep`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = subparsers.add_parser("sweep", description='Evaluate the errors and the hardware cost over a grid of datapath parameters (--vary NAME=VALUES), in parallel, and write a CSV and plots.', help="errors and cost over a grid of datapath parameters (CSV, plots)")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    add_target(p, "every point is costed and synthesised for")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=VALUES",
                   help="a parameter and its values: a:b (inclusive), a:b:step or a,b,c; repeat for a grid; "
                        "NAME+NAME=VALUES ties parameters (x2_frac+x3_frac=20:30)")
    p.add_argument("--jobs", type=integer("--jobs", 1, 256), default=1, help="worker processes (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the points on this Dask distributed scheduler instead")
    p.add_argument("--synth", type=integer("--synth", 1, 50), nargs="?", const=1, default=None, metavar="SEEDS",
                   help="also synthesise every point on the scene's target (yosys + nextpnr, SEEDS placement seeds, "
                        "default 1): real LUT, FF, DSP counts and Fmax columns, cached, run in parallel")
    p.add_argument("-o", "--output", required=True, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_sweep)
    return p
