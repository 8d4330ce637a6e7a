"""The harness alone against the whole exhaustive proof, on one unit, in one run.

Shared by ``bench_sim.py`` (the default scene's unit) and ``bench_proof.py``
(its wide one-material units). For a scene:

* **harness only**: the unit's bulk harness streaming every vector of the
  exhaustive stimulus (its expected codes ready), with random back-pressure,
  in a random order as the proof streams it (the same work: in six runs
  of each, x rising and shuffled ran within the host's noise of each other),
  passes enough for at least ``min_vectors``: the simulation loop's own rate.
* **one pass**: the same, one pass in a process of its own (the
  executable), its start and exit counted: the most a proof of the unit
  could give with its harness in another process, as it had before the
  harness was loaded;
* **end to end**: ``sim.proof.prove`` of the same unit on one worker (its
  harness loaded into this process): the golden codes, the harness's runs,
  the outputs and the zone errors of every range (the build and the Verilog
  excluded, as the proof's own rate excludes them).

The harness loop is one thread, timed by the harness in wall time and in
its thread's CPU time. The proof is timed in wall time and in CPU time
(this process, its threads and its children), the second what a core gives
when the machine is shared. The ratios are the proof's rate over the
loop's, per wall second and per CPU-second ("per core").

The two are measured in turns, ``rounds`` of each, and each side's best
round is kept: on these virtual machines the same loop runs up to 1.6 times
slower for tens of milliseconds to seconds at a time, so one pass of each would compare
two moments of the host rather than the proof with its harness.

Even the best of five rounds is not always still (a round of 2^16 vectors
lasts 10 ms, and one of the two sides may catch a slow spell in every
round), and CPU time does not escape the host either: in one minute the
same loop gave 3.3 to 5.1 M vectors per CPU-second, and 5.8 M minutes
before. So each proof also times its own harness loop, range by range, in
the same moments as the rest of its work: **the loop's share**, the loop's
CPU seconds (its thread's) over the proof's CPU seconds, and the loop's wall
seconds over the proof's, the median of the rounds, is the ratio the host's
slow spells and the machine's other work do not move, and the one the floor
is judged on.
"""

import resource

import numpy as np

from cubispec.hw.pipeline import pipeline
from cubispec.model.golden import output_codes
from cubispec.model.scene import load_scene, plan
from cubispec.sim import proof
from cubispec.sim.verilator import run_harness

__all__ = ["cpu_seconds", "proof_rates", "describe", "floor_line"]

#: The least end-to-end rate over the harness loop's that issue 27 asks, per core.
FLOOR = 0.8


def cpu_seconds():
    """CPU seconds of this process and of its waited-for children so far."""
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def proof_rates(scene_path, rounds=5, min_vectors=1 << 22):
    """``{"vectors", "harness", "proof", "ratio", "ratio_cpu", ...}`` of the
    scene's unit: rates in vectors/s, each side's the best of ``rounds``
    taken in turns.

    The harness alone streams the stimulus as many times as make at least
    ``min_vectors``: its CPU time counts the process's start, which a few
    passes of 2^16 vectors would not dwarf."""
    if rounds < 1:
        raise ValueError(f"rounds must be at least 1, not {rounds!r}")
    p = plan(load_scene(scene_path))
    spec = p.unit
    zones = [(c.n, c.r, c.l) for _, c in p.cubics]
    proof._BINARIES.clear()                               # so that the one left is this unit's
    first = proof.prove(spec, zones, workers=1)           # builds (or finds in the cache) the harness
    if not first.passed:
        raise SystemExit(f"{scene_path}: the proof failed: {first.describe()}")
    (binary,) = proof._BINARIES.values()                  # no trace
    nm = len(spec.rom)
    codes = np.arange(spec.cfg.x.max_code + 1, dtype=np.int64)
    material, x = np.tile(np.arange(nm), codes.size), np.repeat(codes, nm)
    expected = output_codes(spec.cfg, spec.rom, material, x).astype(np.uint64)
    repeat = max(1, -(-min_vectors // x.size))
    latency = pipeline(spec).latency
    orig = proof._in_order                  # a one-worker proof's ranges, in this process
    spent = [0.0]

    def timed(*a):
        start = cpu_seconds()
        yield from orig(*a)
        spent[0] = cpu_seconds() - start

    harness, passes, proofs = [], [], []
    proof._in_order = timed
    try:
        def alone(times):
            # The harness alone, checked: its result and its vectors per CPU-second of its whole run.
            c0 = cpu_seconds()
            h = run_harness(binary, material, x, expected, seed=1, ready_prob=2 / 3, latency=latency, repeat=times,
                            shuffle=7)
            cpu = cpu_seconds() - c0
            if not h.passed:
                raise SystemExit(f"{scene_path}: the harness failed: {h.describe()}")
            return h, h.vectors / cpu if cpu > 0 else 0.0

        for _ in range(rounds):
            h = alone(repeat)[0]
            harness.append((h.vectors_per_second, h.vectors / h.cpu_seconds, h))
            passes.append(alone(1)[1])
            r = proof.prove(spec, zones, workers=1)
            if not r.passed:
                raise SystemExit(f"{scene_path}: the proof failed: {r.describe()}")
            loop_cpu, loop = (sum(g[k] for g in r.ranges) for k in ("cpu_seconds", "seconds"))
            proofs.append((r.vectors_per_second, r.vectors / spent[0] if spent[0] > 0 else 0.0, r,
                           loop_cpu / spent[0] if spent[0] > 0 else 0.0, loop / r.seconds))
    finally:
        proof._in_order = orig
    h_wall, h_cpu = max(t[0] for t in harness), max(t[1] for t in harness)
    p_wall, p_cpu = max(t[0] for t in proofs), max(t[1] for t in proofs)
    r, h = proofs[0][2], harness[0][2]
    return {"scene": str(scene_path), "vectors": r.vectors, "ranges": r.runs, "latency": r.latency,
            "rounds": rounds, "harness": h_wall, "harness_cpu": h_cpu, "one_pass_cpu": max(passes),
            "proof": p_wall, "proof_cpu": p_cpu,
            "ratio": p_wall / h_wall, "ratio_cpu": p_cpu / h_cpu,
            "loop_share_cpu": float(np.median([t[3] for t in proofs])),
            "loop_share": float(np.median([t[4] for t in proofs])),
            "cycles_per_vector": h.cycles / h.vectors}


def describe(row, label):
    """Lines for :func:`proof_rates`'s ``row``."""
    return [f"{label}: {row['vectors']:,} vectors in {row['ranges']} ranges, latency {row['latency']}; "
            f"the best of {row['rounds']} rounds of each, in turns",
            f"  harness loop     {row['harness']:>13,.0f} vectors/s wall   {row['harness_cpu']:>13,.0f} per CPU-s",
            f"  one pass, its process start and exit counted             {row['one_pass_cpu']:>13,.0f} per CPU-s",
            f"  end to end       {row['proof']:>13,.0f} vectors/s wall   {row['proof_cpu']:>13,.0f} per CPU-s",
            f"  end to end / harness loop: {row['ratio']:.2f} (wall), {row['ratio_cpu']:.2f} (per core: per CPU-s)",
            f"  the loop's share of each proof (its own loop, the same moments; median): "
            f"{row['loop_share_cpu']:.2f} of its CPU time, {row['loop_share']:.2f} of its wall time"]


def floor_line(row):
    """The verdict on :data:`FLOOR`: judged on the loop's share of the
    proof's CPU time (what a core gives), with the separate runs' ratio beside."""
    share, sep = row["loop_share_cpu"], row["ratio_cpu"]
    return (f"  floor {FLOOR}: {'MET' if share >= FLOOR else 'MISSED'} per core on the loop's share "
            f"({share:.2f}); {'met' if sep >= FLOOR else 'missed'} on the separate runs' best ({sep:.2f})")
