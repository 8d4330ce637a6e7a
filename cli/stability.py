"""``cubispec stability``: numerical stability of the fit and the direct form."""

import json
import sys

from cubispec.cli.args import number
from cubispec.tools.output import progress as _progress
from cubispec.analysis.stability import stability
from cubispec.hw.cost import plan_scene
from cubispec.model.scene import load_scene
from cubispec.model.verdicts import EXCEEDS, MEETS, REFUSED, legend_lines
from cubispec.tools.output import jsonable

__all__ = ["add_parser"]


def _e(v, fmt=".2e"):
    return "-" if v is None else format(v, fmt)


def render_text(res):
    """The human summary of :func:`stability`'s result."""
    lines = [f"stability: budget {res['budget']:g} ({res.get('budget_source', 'given')}) whole-range abs on top "
             "of the float fit's error; "
             f"widths of {res['scene'] or 'the defaults'}; reference mpmath {res['mpmath']} ({res['mp_digits']} digits)"]
    head = (f"{'case':44} {'coef rel':>9} {'cond':>9} {'max|abc|':>9} {'max|q|':>7} {'k':>3} "
            f"{'floor':>9} {'x bits':>6} {'x2/x3':>7} {'scene err':>9}  verdict")
    lines += [head, "-" * len(head)]
    for c in res["cases"]:
        if "fits" not in c:
            lines.append(f"{c['label'][:44]:44} {c['message']}")
            continue
        f = c["fits"][c["variant"]]
        sc = c["scene_config"]
        x23 = c["widths"]["x23_frac"]
        lines.append(
            f"{c['label'][:44]:44} {_e(f.get('normwise_rel'))} {_e(f.get('cond'), '9.2e')} "
            f"{c['direct']['max_abs_coef']:9.3g} {c['shifted']['max_abs_q']:7.3g} {c['shifted']['k']:3d} "
            f"{c['input']['floor']:9.2e} {c['input']['frac_needed']:6d} "
            f"{(str(x23) + '/' + str(c['widths']['estimate']['x23_frac'])) if x23 else '-':>7} "
            f"{_e(sc.get('quant_err'), '9.2e') if sc.get('ok') else REFUSED:>9}  "
            f"{c['status']}")
    lines.append("")
    lines.append("x bits: input fraction bits the floor needs (one full step); x2/x3: fraction bits "
                 "measured / estimated (2 log2 n + 8); scene err: max |fixed - float unit| with the scene's widths")
    lines += [f"verdict {line}" for line in legend_lines([MEETS, EXCEEDS, REFUSED])]
    lines.append("")
    for c in res["cases"]:
        if c["status"] != MEETS:
            lines.append(f"- {c['label']}: {c['message']}")
        for note in c.get("notes", []):
            lines.append(f"  note: {note}")
    if res["edges"]:
        lines.append("")
        for e in res["edges"]:
            codes = ", ".join(f"{r['code']}->{r['exact']}" for r in e["codes"])
            lines.append(f"edge codes {e['material']}: {'ok' if e['ok'] else 'PROBLEM'} ({codes})"
                         + ("" if e["int64"] is None else "; numpy refuses, exact path only")
                         + ("" if e["ok"] else ": " + "; ".join(e["problems"])))
    lines.append("")
    lines += [f"* {s}" for s in res["breaks"]]
    return "\n".join(lines) + "\n"


def cmd_stability(args):
    """``cubispec stability``: 0 when every case ran (a case that exceeds the budget is a finding, not a failure)."""
    scene = plan = None
    if args.scene is not None:
        scene = load_scene(args.scene)
        plan = plan_scene(scene, _progress)
    res = stability(scene, plan, args.allowance, progress=_progress)
    if args.json:
        print(json.dumps(jsonable(res), indent=2, allow_nan=False))
    else:
        sys.stdout.write(render_text(res))
    return 0


def add_parser(subparsers):
    """Add ``stability`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = subparsers.add_parser("stability", description='Study the numerical stability of the fit and of the fixed-point datapath over n: which widths hold a budget, where the input floor or the coefficient growth exceeds it.', help="numerical stability of the fit and the direct form, "
                                                "n from 1 to 1e5, Q and G near their limits")
    p.add_argument("scene", nargs="?", default=None, help="scene whose widths are judged (default: the defaults)")
    p.add_argument("--budget", dest="allowance", type=number("--budget", 0, 1, lo_open=True, hi_open=True), default=None,
                   help="whole-range abs error allowed on top of the float fit's (default: the scene's "
                        "[budget] total_abs, else 1e-3)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.set_defaults(func=cmd_stability)
    return p
