"""Whether the report's run-time Pareto fronts come out the same run after run.

Runs the timing and fronts of ``cubispec report`` (:func:`cubispec.report.build.build_report`
without claims, stability and spheres; the hardware clock from the synthesis
cache, else the scene's ``clock_mhz``) several times in a row on each scene,
and prints per material the front of every run, whether the runs agree, and
the **margin** of each run: the front's rule (:data:`cubispec.model.verdicts.FRONT_RULE`)
keeps a row ``b`` only if it is measurably faster than every row at least as
accurate (strictly more accurate, or equal and faster); the verdict that
rests on the narrowest ratio is the closest call, given as the median-time
ratio ``t_a / t_b`` over the resolution (1.25x, or 4x against the hardware
row's exact time). A margin near 1 is a front that the next run may change.
Each run also checks that no row on the front is dominated by another, and
gives each method's median ratio to the scene cubic's: within one run the
methods are timed in turn, so these ratios hold where the times themselves drift.

Run::

    python benchmarks/bench_fronts.py [--runs 3] [--repeats 5] [SCENE ...]
"""

import argparse
import math
import sys
import tempfile
from pathlib import Path

from cubispec.model.scene import load_scene, plan as make_plan
from cubispec.report.build import build_report
from cubispec.model.verdicts import dominates
from cubispec.report.front import EXACT_RESOLUTION, TIME_RESOLUTION

ROOT = Path(__file__).resolve().parent.parent


def margin(rows, resolution, exact_resolution):
    """The closest call of a material: ``(ratio / resolution, a, b)``.

    A row ``b`` stays on the front only if it is measurably faster than
    every row ``a`` that is strictly more accurate (or as accurate): the
    binding rival is the one of the least median ratio ``t_a / t_b`` over the
    resolution of the pair. The closest call is the row whose binding ratio
    lies nearest the resolution: a margin near 1 is a row that the next run
    may move on or off the front.
    """
    timed = [r for r in rows if r["time_per_eval_s"] is not None and r["pareto_error"] is not None]
    best = None
    for b in timed:
        rivals = [a for a in timed if a is not b and a["pareto_error"] <= b["pareto_error"]
                  and not (a["time_spread_s"][0] == a["time_spread_s"][1]
                           and b["time_spread_s"][0] == b["time_spread_s"][1])]   # two exact times: sure
        if not rivals:
            continue

        def closeness(a):
            exact = a["time_spread_s"][0] == a["time_spread_s"][1] or b["time_spread_s"][0] == b["time_spread_s"][1]
            return a["time_per_eval_s"] / b["time_per_eval_s"] / (exact_resolution if exact else resolution)
        a = min(rivals, key=closeness)
        m = closeness(a)
        if best is None or abs(math.log(m)) < abs(math.log(best[0])):
            best = (m, a["id"], b["id"])
    return best


def dominated_on_front(section):
    """The pairs ``(a, b)`` of the front where ``a`` dominates ``b`` (none, if the front is right)."""
    pts = {r["id"]: ((r["time_spread_s"][0], r["time_per_eval_s"], r["time_spread_s"][1]), r["pareto_error"])
           for r in section["rows"] if r["time_per_eval_s"] is not None and r["pareto_error"] is not None}
    front = section["pareto_front"]
    return [(a, b) for a in front for b in front if a != b and dominates(pts[a], pts[b])]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*", default=[str(ROOT / "scenes/default.toml")])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    all_same = True
    for path in args.scenes:
        plan = make_plan(load_scene(path))
        fronts = []
        print(f"# {path}")
        for k in range(args.runs):
            with tempfile.TemporaryDirectory(prefix="bench-fronts-") as tmp:
                rep = build_report(plan, tmp, repeats=args.repeats, claims=False, stability=False, render=False)
            fronts.append([m["pareto_front"] for m in rep["materials"]])
            print(f"run {k + 1}: hardware {rep['hardware']['clock_mhz']:.1f} MHz "
                  f"({'assumed' if rep['hardware']['assumed'] else 'measured'})")
            for m in rep["materials"]:
                m_, a, b = margin(m["rows"], TIME_RESOLUTION, EXACT_RESOLUTION)
                ref = next(r for r in m["rows"] if r["id"] == f"cubic-{m['variant']}")["time_per_eval_s"]
                ratios = " ".join(f"{r['id']} {r['time_per_eval_s'] / ref:.2f}" for r in m["rows"]
                                  if r["time_per_eval_s"] is not None and r["kind"] != "fixed")
                bad = dominated_on_front(m)
                all_same &= not bad
                print(f"  {m['name']:10s} front {', '.join(m['pareto_front'])}"
                      + (f"; DOMINATED ON THE FRONT: {bad}" if bad else ""))
                print(f"  {'':10s} margin {m_:.2f} ({a} / {b}); time / the scene cubic's: {ratios}")
        same = all(f == fronts[0] for f in fronts)
        all_same &= same
        print(f"same fronts in all {args.runs} runs: {'yes' if same else 'NO'}\n")
    return 0 if all_same else 1


if __name__ == "__main__":
    sys.exit(main())
