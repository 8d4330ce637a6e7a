"""``cubispec fit``: the cubic of one n, against x^n and Schlick."""

from cubispec.cli.args import number
from cubispec.cli.common import print_json
from cubispec.model.fit import MAX_N, VARIANTS, fit
from cubispec.model.metrics import compare

__all__ = ["add_parser"]


def cmd_fit(args):
    cubic = fit(args.n, args.variant, q=args.q, g=args.g)
    report = compare(cubic)
    if args.json:
        print_json(report)
        return 0
    print(f"n = {cubic.n:g}, variant {cubic.variant}, Q = {report['q']}, G = {report['g']}")
    print(f"f(x) = {cubic.a:.10g} x^3 + {cubic.b:.10g} x^2 + {cubic.c:.10g} x;  0 below x = {cubic.cutoff:.8f}")
    print(f"zones: epicentre x >= r = {cubic.r:.8f}, blooming {cubic.l:.8f} <= x < r")
    print(f"{'':10} {'epi abs':>10} {'epi rel':>10} {'bloom abs':>10} {'total abs':>10} {'mean abs':>10}")
    for label, e in (("cubic", report["errors"]), ("Schlick", report["schlick"])):
        print(f"{label:10} {e['epicentre_abs']:10.5f} {100 * e['epicentre_rel']:9.3f}% {e['blooming_abs']:10.5f} "
              f"{e['total_abs']:10.5f} {e['mean_abs']:10.6f}")
    return 0


def add_parser(sub):
    """Add ``fit`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("fit", description="Fit the cubic a x^3 + b x^2 + c x to x^n for one exponent n (the paper's fit, or a variant), and print its zone errors next to x^n's and Schlick's approximation.", help="fit the cubic for one n and compare it with x^n and Schlick")
    p.add_argument("--n", required=True, type=number("--n", lo=1, hi=MAX_N),
                   help=f"shininess exponent, real in [1, {MAX_N}]")
    p.add_argument("--variant", default="interp", choices=VARIANTS,
                   help="how the cubic is fitted (docs/fitting.md; default interp, the paper's)")
    p.add_argument("--q", type=number("--q", 0, 1, lo_open=True, hi_open=True), default=None,
                   help="epicentre level Q (default 0.5)")
    p.add_argument("--g", type=number("--g", 0, 1, lo_open=True, hi_open=True), default=None,
                   help="blooming level G (default 1/18)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.set_defaults(func=cmd_fit)
    return p
