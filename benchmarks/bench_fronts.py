"""Whether the report's run-time Pareto fronts come out the same run after run.

Runs the timing and fronts of ``cubispec report`` (:func:`cubispec.report.build.build_report`
without claims, stability and spheres; the hardware clock from the synthesis
cache, else the scene's ``clock_mhz``) several times in a row on each scene,
and prints per material the front of every run, whether the runs agree, and
the **margin** of each run: of every pair whose verdict rests on the times
(one at least as accurate as the other), the median-time ratio nearest the
1.25x line of :data:`cubispec.report.front.TIME_RESOLUTION`, as
``ratio / 1.25``. A margin near 1 is a front that the next run may change.
Each run also gives each method's median ratio to the scene cubic's: within
one run the methods are timed in turn, so these ratios hold where the times
themselves drift.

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
from cubispec.report.front import EXACT_RESOLUTION, TIME_RESOLUTION

ROOT = Path(__file__).resolve().parent.parent


def margin(rows, resolution, exact_resolution):
    """The closest call of a material: ``(ratio / resolution, a, b)``.

    A row ``b`` leaves the front when some row ``a`` at least as accurate is
    faster by the resolution (and beyond the spreads); its strongest such
    ``a`` is the one of the greatest median ratio ``t_b / t_a`` over the
    resolution of the pair. The closest
    call is the row whose strongest ratio lies nearest the resolution: a
    margin near 1 is a row that the next run may move on or off the front.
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
            return b["time_per_eval_s"] / a["time_per_eval_s"] / (exact_resolution if exact else resolution)
        a = max(rivals, key=closeness)
        m = closeness(a)
        if best is None or abs(math.log(m)) < abs(math.log(best[0])):
            best = (m, a["id"], b["id"])
    return best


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
                print(f"  {m['name']:10s} front {', '.join(m['pareto_front'])}")
                print(f"  {'':10s} margin {m_:.2f} ({b} / {a}); time / the scene cubic's: {ratios}")
        same = all(f == fronts[0] for f in fronts)
        all_same &= same
        print(f"same fronts in all {args.runs} runs: {'yes' if same else 'NO'}\n")
    return 0 if all_same else 1


if __name__ == "__main__":
    sys.exit(main())
