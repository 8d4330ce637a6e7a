"""The streamed exhaustive proof at wide inputs: memory, rate per core, and the 32-bit projection.

For each input width, ``cubispec sim SCENE --exhaustive --json`` runs as a
user would run it, on a one-material unit (the shifted form, n = 1000,
multiplier_stages 4), while the peak resident memory of the whole process
tree (the command, its worker processes and their harness runs) is sampled
every 100 ms. At one width the proof also runs on 1 and on 2 worker processes,
alternately, and the ratio of the median rates is printed: both measured in
this run, on this machine. Optionally the width search (``cubispec widths``
of a two-material budget scene) is timed at two input widths.

Then, in this process, the harness alone against the whole proof of the
same unit (``proof_rates.py``) at 16, 20 and 24 bits, per wall second and
per CPU-second.

The projection for a 32-bit, two-material scene (2 x 2^32 vectors) on N
workers divides its vectors by N times the per-worker rate of the same
two-material shifted unit measured here at 30 bits (2^31 vectors, 2
workers; ``--projection-bits``); it assumes the cluster's workers are as
fast as this machine's cores and that the ranges spread evenly (they are at
most 2^20 vectors each, thousands of them).

Run::

    python benchmarks/bench_proof.py [--bits 20,24,26,28] [--scaling-bits 24] [--rates-bits 16,20,24]
                                     [--projection-bits 30] [--widths 20,24] [--json]
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil

from proof_rates import cpu_seconds, describe, floor_line, proof_rates

SCENE = """[datapath]
input_bits = {bits}
structure = "shifted"
[hardware]
multiplier_stages = 4
[[material]]
name = "m"
n = 1000
"""

# The projection's unit: the same shifted unit with a second material, as
# the 32-bit scene it stands for.
PROJECTION_SCENE = SCENE + """[[material]]
name = "plastic"
n = 45
"""

BUDGET_SCENE = """[datapath]
input_bits = {bits}
output_bits = 16
[budget]
total_abs = "fit + 4 ulp"
[[material]]
name = "plastic"
n = 45
[[material]]
name = "chrome"
n = 1000
"""


def tree_rss(proc):
    """Resident bytes of ``proc`` and every descendant now."""
    total = 0
    for p in [proc, *proc.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total


def run_measured(cmd, sample=True):
    """Run ``cmd``; returns (completed process, wall seconds, peak tree RSS in
    bytes, 0 without ``sample``: the sampler takes some of a core, which
    the runs that time workers against each other must not lose)."""
    if not sample:
        t0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True)
        return res, time.perf_counter() - t0, 0
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ps = psutil.Process(proc.pid)
    peak = [0]
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            try:
                peak[0] = max(peak[0], tree_rss(ps))
            except psutil.NoSuchProcess:
                return
            stop.wait(0.1)

    t = threading.Thread(target=sample, daemon=True)
    t.start()
    out, err = proc.communicate()
    stop.set()
    t.join()
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err), time.perf_counter() - t0, peak[0]


def prove(scene, workers=None, sample=True):
    cmd = [sys.executable, "-m", "cubispec.cli", "sim", str(scene), "--exhaustive", "--json"]
    if workers:
        cmd += ["--workers", str(workers)]
    res, wall, peak = run_measured(cmd, sample)
    if res.returncode != 0:
        raise SystemExit(f"bench_proof: {' '.join(cmd)} exited {res.returncode}: {res.stderr.strip()[-500:]}")
    d = json.loads(res.stdout)
    return {"vectors": d["vectors"], "passed": d["passed"], "rate": d["vectors_per_second"],
            "proof_seconds": d["seconds"], "wall_seconds": wall, "peak_rss_mb": peak / 2 ** 20,
            "workers": d["workers"], "ranges": d["runs"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bits", default="20,24,26,28", help="input widths to prove (default 20,24,26,28)")
    ap.add_argument("--scaling-bits", type=int, default=24, help="width of the 1 vs 2 worker runs (default 24)")
    ap.add_argument("--repeats", type=int, default=2, help="runs per worker count at --scaling-bits (default 2)")
    ap.add_argument("--widths", default="", help="input widths to time the width search at (e.g. 20,24)")
    ap.add_argument("--rates-bits", default="16,20,24",
                    help="widths of the harness-only against end-to-end comparison, in this process "
                         "(default 16,20,24)")
    ap.add_argument("--projection-bits", type=int, default=30,
                    help="width of the two-material proof the 32-bit projection is measured at, on 2 workers "
                         "(default 30; 0: project from the widest --bits row)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    say = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    out = {"machine": {"cpus": psutil.cpu_count(), "memory_gb": round(psutil.virtual_memory().total / 2 ** 30, 1)}}
    with tempfile.TemporaryDirectory(prefix="bench-proof-") as tmp:
        def scene(bits, text=SCENE):
            path = Path(tmp) / f"s{bits}-{abs(hash(text)) % 1000}.toml"
            path.write_text(text.format(bits=bits))
            return path

        # Every build first, so that the runs time the proof alone.
        widths = [int(b) for b in args.bits.split(",") if b]
        for bits in sorted({*widths, args.scaling_bits}):
            subprocess.run([sys.executable, "-m", "cubispec.cli", "sim", str(scene(bits)), "--vectors", "10"],
                           check=True, capture_output=True)

        say(f"{'input bits':>10} {'vectors':>14} {'proof s':>8} {'wall s':>8} {'vectors/s':>12} "
            f"{'peak RSS MB':>12} {'ranges':>7}")
        rows = []
        for bits in widths:
            r = prove(scene(bits))
            rows.append({"input_bits": bits, **r})
            say(f"{bits:>10} {r['vectors']:>14,} {r['proof_seconds']:>8.1f} {r['wall_seconds']:>8.1f} "
                f"{r['rate']:>12,.0f} {r['peak_rss_mb']:>12,.0f} {r['ranges']:>7}")
        out["widths"] = rows

        rates = {1: [], 2: []}
        for _ in range(args.repeats):
            for w in (1, 2):
                rates[w].append(prove(scene(args.scaling_bits), workers=w, sample=False)["rate"])
        one, two = statistics.median(rates[1]), statistics.median(rates[2])
        out["scaling"] = {"input_bits": args.scaling_bits, "rates_1": rates[1], "rates_2": rates[2],
                          "ratio": two / one}
        say(f"\n{args.scaling_bits}-bit proof: 1 worker {one:,.0f} vectors/s, 2 workers {two:,.0f} vectors/s: "
            f"{two / one:.2f}x (median of {args.repeats} each, {rates})")

        # The harness alone against the whole proof of the same unit, one
        # worker, per second of wall time and of CPU time (a core's share).
        out["harness_vs_proof"] = []
        for bits in (int(b) for b in args.rates_bits.split(",") if b):
            rates = proof_rates(scene(bits), rounds=5)
            out["harness_vs_proof"].append(rates)
            say("")
            for line in describe(rates, f"{bits}-bit unit, harness only against the exhaustive proof"):
                say(line)
            say(floor_line(rates))

        vectors = 2 * 2 ** 32
        if args.projection_bits:
            subprocess.run([sys.executable, "-m", "cubispec.cli", "sim",
                            str(scene(args.projection_bits, PROJECTION_SCENE)), "--vectors", "10"],
                           check=True, capture_output=True)
            r = prove(scene(args.projection_bits, PROJECTION_SCENE), workers=2, sample=False)
            base, measured = r["rate"] / 2, f"{args.projection_bits}-bit two-material proof ({r['vectors']:,} " \
                f"vectors in {r['proof_seconds']:.0f} s on 2 workers)"
            out["projection_run"] = {"input_bits": args.projection_bits, **r}
        else:
            base = rows[-1]["rate"] / rows[-1]["workers"] if rows else one
            measured = f"{rows[-1]['input_bits']}-bit proof" if rows else "scaling run"
        out["projection"] = {"vectors": vectors, "rate_per_worker": base,
                             "hours": {n: vectors / (base * n) / 3600 for n in (1, 2, 8, 32, 128)}}
        say(f"\n32-bit, two materials ({vectors:,} vectors) at {base:,.0f} vectors/s per worker, "
            f"the rate of the {measured}:")
        for n, h in out["projection"]["hours"].items():
            say(f"  {n:>4} workers: {h * 60:8.1f} min")
        two_min = out["projection"]["hours"][2] * 60
        say(f"  goal <= 15 min on 2 workers: {'MET' if two_min <= 15 else 'MISSED'}; "
            f"2 workers against 1 (at {args.scaling_bits} bits): {out['scaling']['ratio']:.2f}x, goal >= 1.8: "
            f"{'MET' if out['scaling']['ratio'] >= 1.8 else 'MISSED'}")

        if args.widths:
            say("\nwidth search (cubispec widths, two materials, total_abs <= fit + 4 ulp):")
            out["width_search"] = []
            for bits in (int(b) for b in args.widths.split(",")):
                cpu0 = cpu_seconds()
                res, wall, peak = run_measured([sys.executable, "-m", "cubispec.cli", "widths",
                                                str(scene(bits, BUDGET_SCENE)), "--json", "--quiet"])
                cpu = cpu_seconds() - cpu0
                d = json.loads(res.stdout) if res.returncode == 0 else {}
                evaluated = d.get("evaluations")
                out["width_search"].append({"input_bits": bits, "seconds": wall, "cpu_seconds": cpu,
                                            "peak_rss_mb": peak / 2 ** 20, "evaluated": evaluated,
                                            "returncode": res.returncode})
                say(f"  {bits} bits: {wall:.1f} s ({cpu:.1f} CPU-s), peak RSS {peak / 2 ** 20:,.0f} MB, "
                    f"{evaluated} configurations evaluated (exit {res.returncode})"
                    + (f"; goal <= 60 s: {'MET' if wall <= 60 else 'MISSED'}" if bits == 24 else ""))
    if args.json:
        print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
