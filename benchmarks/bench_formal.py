"""The formal proof (``cubispec prove``) over a matrix of units: time per check, per solver.

The matrix crosses every structure (direct, horner, shifted, exact, segmented), one
material and many, with and without user bits, pruned and generic, with
every depth (``multiplier_stages`` 0 .. 4). Each unit is proven with
:func:`cubispec.sim.formal.prove_formal`, as ``cubispec prove`` does: the
protocol BMC to latency + 4, the data model's base case and k-induction, and
the cover. Every proof must pass; the table gives the seconds of each check.
Times are of one process on one core; with ``--jobs 2`` two proofs share the
machine.

Run::

    python benchmarks/bench_formal.py [--solvers yices,boolector,bitwuzla] [--depths 0,1,2,3,4]
        [--other-solver-depths 1,4] [--jobs 1] [--json out.json] [--markdown out.md]
"""

import argparse
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from cubispec.hw.cost import plan_scene
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.formal import prove_formal

ROOT = Path(__file__).resolve().parent.parent

#: name -> scene text (or a scene file of the repository).
SCENES = {
    "one material, direct": ROOT / "scenes/one-material.toml",
    "5 materials, direct (default)": ROOT / "scenes/default.toml",
    "2 materials, 20 user bits": ROOT / "scenes/user-bits.toml",
    "2 materials, shifted": ROOT / "scenes/shifted.toml",
    "one material n = 1e4, shifted": ROOT / "scenes/large-n.toml",
    "3 materials, horner, generic, 4 user bits":
        '[datapath]\nstructure = "horner"\ninput_bits = 12\noutput_bits = 12\n[hardware]\nprune = false\n'
        'user_bits = 4\n[[material]]\nname = "a"\nn = 5\n[[material]]\nname = "b"\nn = 30\n'
        '[[material]]\nname = "c"\nn = 200\n',
    "n = 1 and 2, exact": '[[material]]\nname = "matte"\nn = 1\n[[material]]\nname = "dull"\nn = 2\n',
    "5 materials, segmented, 64 segments": ROOT / "scenes/segmented.toml",
    "one material n = 1e4, segmented": ROOT / "scenes/segmented/n10000.toml",
}


def _spec(scene):
    if isinstance(scene, Path):
        return plan_scene(scene).unit
    return plan(parse_scene(scene, "bench.toml")).unit


def prove_one(job):
    """One proof: ``job`` = (scene name, depth, solver); returns its row."""
    name, depth, solver = job
    spec = _spec(SCENES[name]).at_depth(depth)
    with tempfile.TemporaryDirectory(prefix="bench-formal-") as tmp:
        t0 = time.perf_counter()
        res = prove_formal(spec, tmp, solver=solver)
        total = time.perf_counter() - t0
    by = {(c.model, c.kind): c for c in res.checks}
    return {"scene": name, "structure": spec.cfg.structure, "materials": len(spec.rom), "user_bits": spec.user_bits,
            "prune": spec.prune, "dsp": spec.dsp, "depth": depth, "latency": res.latency, "solver": solver, "passed": res.passed,
            "verdict": res.verdict, "model_s": res.model_seconds,
            "bmc_depth": by["protocol", "bmc"].depth, "bmc_s": by["protocol", "bmc"].seconds,
            "base_s": by["data", "bmc"].seconds, "induction_s": by["data", "induction"].seconds,
            "cover_s": by["protocol", "cover"].seconds, "total_s": total}


def markdown(rows):
    out = ["| unit | structure | materials | user bits | depth | dsp | latency | solver | protocol BMC | "
           "base case (k = 2) | k-induction | cover | whole proof | verdict |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scene']} | {r['structure']} | {r['materials']} | {r['user_bits']} | {r['depth']} | "
                   f"{r['dsp']} | "
                   f"{r['latency']} | {r['solver']} | {r['bmc_s']:.1f} s (to {r['bmc_depth']}) | "
                   f"{r['base_s']:.1f} s | {r['induction_s']:.1f} s | {r['cover_s']:.1f} s | {r['total_s']:.1f} s | "
                   f"{r['verdict']} |")
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solvers", default="yices,boolector,bitwuzla")
    ap.add_argument("--depths", default="0,1,2,3,4", help="depths proven with the first solver")
    ap.add_argument("--other-solver-depths", default="1,4", help="depths proven with the other solvers")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", default=None, help="write the rows here")
    ap.add_argument("--markdown", default=None, help="write the table here")
    args = ap.parse_args(argv)
    solvers = args.solvers.split(",")
    depths = [int(d) for d in args.depths.split(",")]
    other = [int(d) for d in args.other_solver_depths.split(",") if d]
    jobs = [(s, d, solvers[0]) for s in SCENES for d in depths]
    jobs += [(s, d, v) for v in solvers[1:] for s in SCENES for d in other]
    rows = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for row in pool.map(prove_one, jobs):
            rows.append(row)
            print(f"{row['scene']}, depth {row['depth']}, {row['solver']}: {row['verdict']} in {row['total_s']:.1f} s",
                  file=sys.stderr, flush=True)
    table = markdown(rows)
    print(table)
    failed = [r for r in rows if not r["passed"]]
    worst = max(rows, key=lambda r: r["total_s"])
    print(f"{len(rows)} proofs, {len(failed)} not passed; the longest: {worst['scene']}, depth {worst['depth']}, "
          f"{worst['solver']}, {worst['total_s']:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    if args.markdown:
        Path(args.markdown).write_text(table)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
