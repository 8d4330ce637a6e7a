"""Simulation throughput: the bulk C++ Verilator harness against cocotb (and Amaranth).

Measured in one run on the same three-material unit (n = 5, 45, 1000; the
default datapath, 12 fractional coefficient bits), every engine checking every
output against the golden model:

* harness, ``o_ready`` held high;
* harness, random back-pressure (``o_ready`` low a third of the time);
* harness, back-pressure and random input gaps (``i_valid`` high 80 %), the
  handshake the cocotb stream test uses;
* cocotb + Verilator, its random-handshake stream test;
* Amaranth's simulator, random handshake.

Then the default scene's unit (scenes/default.toml): its harness alone
beside the three-material depth-1 unit's, and its whole exhaustive proof
end to end against its harness alone, per second of wall time and of CPU
time (``proof_rates.py``); and the same, per CPU-second, for every scene of
the synthesis matrix (``--no-matrix`` skips it).

Rates are vectors checked per second of simulation, build time excluded and
reported apart; ratios are against cocotb. Run::

    python benchmarks/bench_sim.py [--repeat 20] [--cocotb-vectors 3000] [--no-matrix] [--json]
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from cubispec.analysis.synthesis import matrix_scenes
from cubispec.hw.verilog import verilog_text
from cubispec.model.fit import fit
from cubispec.model.datapath import DatapathConfig
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.model.unit import UnitSpec
from cubispec.sim.cocotb_bench import run_cocotb
from cubispec.sim.engines import exhaustive_stimulus, expected_codes, simulate
from cubispec.sim.verilator import build_harness, run_harness
from proof_rates import FLOOR, describe, floor_line, proof_rates

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENE = ROOT / "scenes" / "default.toml"


CUBICS = {"n5": fit(5), "n45": fit(45), "n1000": fit(1000)}


def scene():
    named = list(CUBICS.items())
    cfg = DatapathConfig()
    cfg = cfg.replace(**coefficient_formats([c for _, c in named], 12, cfg.coef_rounding))
    return cfg, build_rom(cfg, named)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=20,
                    help="passes over the exhaustive stimulus per harness measurement (default 20)")
    ap.add_argument("--cocotb-vectors", type=int, default=3000, help="random vectors for cocotb (default 3000)")
    ap.add_argument("--amaranth-vectors", type=int, default=2000, help="random vectors for Amaranth (default 2000)")
    ap.add_argument("--cache-dir", default="build/bench", help="build cache (default build/bench)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--scene", default=str(DEFAULT_SCENE), help="the scene whose unit is proven end to end "
                    "(default scenes/default.toml)")
    ap.add_argument("--no-matrix", action="store_true",
                    help="skip the harness alone against the proof on every scene of the synthesis matrix")
    args = ap.parse_args(argv)
    cache = Path(args.cache_dir).resolve()
    say = (lambda *a: print(*a, file=sys.stderr)) if args.json else print

    cfg, rom = scene()
    spec = UnitSpec(cfg, rom, 1)
    say(f"unit: {len(rom)} materials (n = {', '.join(f'{m.n:g}' for m in rom.materials)}), "
        f"x {cfg.x!r}, y {cfg.out!r}, coefficients {cfg.a!r} {cfg.b!r} {cfg.c!r}")

    # -- build (timed apart) ---------------------------------------------------
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "specular.v"
        src.write_text(verilog_text(spec))
        binary = build_harness(src, len(rom), cfg.x.width, cfg.out.width, cache_dir=cache / "verilator")
    harness_build = time.perf_counter() - t0
    material, x = exhaustive_stimulus(cfg, rom, seed=0)
    expected = expected_codes(cfg, rom, material, x)

    rows = {}
    for name, kw in (("harness, ready high", dict(ready_prob=1.0)),
                     ("harness, back-pressure", dict(ready_prob=2 / 3)),
                     ("harness, back-pressure + gaps", dict(ready_prob=2 / 3, valid_prob=0.8))):
        r = run_harness(binary, material, x, expected, repeat=args.repeat, latency=5, seed=1, **kw)
        if not r.passed:
            raise SystemExit(f"{name}: the harness failed: {r.describe()}")
        rows[name] = {"vectors": r.vectors, "seconds": r.seconds, "vectors_per_second": r.vectors_per_second,
                      "cycles": r.cycles, "latency": [r.min_latency, r.max_latency]}

    t0 = time.perf_counter()
    c = run_cocotb(spec, vectors=args.cocotb_vectors, seed=1, cache_dir=cache / "cocotb")
    cocotb_wall = time.perf_counter() - t0
    if not c.passed:
        raise SystemExit(f"cocotb failed: {c.failures} (log {c.log})")
    rows["cocotb + Verilator, back-pressure + gaps"] = {
        "vectors": c.vectors, "seconds": c.seconds, "vectors_per_second": c.vectors_per_second,
        "cycles": c.report["stream_random_handshake"]["cycles"]}

    a = simulate(spec, engine="amaranth", exhaustive=False, vectors=args.amaranth_vectors, seed=1,
                 valid_prob=0.8)
    if not a.passed:
        raise SystemExit(f"amaranth failed: {a.describe()}")
    rows["amaranth.sim, back-pressure + gaps"] = {"vectors": a.vectors, "seconds": a.seconds,
                                                  "vectors_per_second": a.vectors_per_second, "cycles": a.cycles}

    base = rows["cocotb + Verilator, back-pressure + gaps"]["vectors_per_second"]
    for row in rows.values():
        row["x_cocotb"] = row["vectors_per_second"] / base if base else None
    builds = {"harness_build_seconds": harness_build, "cocotb_build_seconds": c.build_seconds,
              "cocotb_total_seconds": cocotb_wall}
    stalled = rows["harness, back-pressure"]["vectors_per_second"]
    free = rows["harness, ready high"]["vectors_per_second"]

    scene_row = proof_rates(args.scene)
    matrix = [] if args.no_matrix else [proof_rates(f) for f in matrix_scenes(ROOT)]
    if args.json:
        print(json.dumps({"rows": rows, "builds": builds, "backpressure_cost": free / stalled,
                          "scene_unit": scene_row, "matrix": matrix}, indent=2))
        return 0
    print(f"\n{'engine':<42} {'vectors':>10} {'seconds':>9} {'vectors/s':>13} {'x cocotb':>10}")
    for name, row in rows.items():
        ratio = row["x_cocotb"]
        ratio = f"{ratio:>10,.0f}" if ratio >= 10 else f"{ratio:>10.2f}"
        print(f"{name:<42} {row['vectors']:>10,} {row['seconds']:>9.3f} {row['vectors_per_second']:>13,.0f} {ratio}")
    print(f"\nback-pressure costs the harness {free / stalled:.2f}x "
          f"({rows['harness, back-pressure']['cycles'] / rows['harness, back-pressure']['vectors']:.2f} cycles "
          f"per vector); latency {rows['harness, ready high']['latency'][0]} cycles")
    print(f"builds (not in the rates; about 1 s when cached): harness {harness_build:.1f} s, "
          f"cocotb {c.build_seconds:.1f} s")
    print(f"\nharness only, back-pressure: {Path(args.scene).name}'s unit {scene_row['harness']:,.0f} vectors/s "
          f"({scene_row['harness_cpu']:,.0f} per CPU-s), the depth-1 unit's {stalled:,.0f} vectors/s")
    for line in describe(scene_row, f"{Path(args.scene).name}'s unit, exhaustive proof on one worker"):
        print(line)
    print(floor_line(scene_row))
    if matrix:
        print(f"\nthe synthesis matrix, each scene's unit on one worker, per CPU-s: its harness loop, the one "
              f"pass and the proof, their ratio and the loop's share of the proof (each the best of "
              f"{matrix[0]['rounds']} rounds in turns):\n"
              f"{'scene':<28} {'vectors':>11} {'harness loop':>13} {'one pass':>10} {'end to end':>12} {'ratio':>6} "
              f"{'loop share':>10}")
        for row in matrix:
            print(f"{Path(row['scene']).relative_to(ROOT)!s:<28} {row['vectors']:>11,} {row['harness_cpu']:>13,.0f} "
                  f"{row['one_pass_cpu']:>10,.0f} {row['proof_cpu']:>12,.0f} {row['ratio_cpu']:>6.2f} "
                  f"{row['loop_share_cpu']:>10.2f}")
        worst = min(matrix, key=lambda r: r["loop_share_cpu"])
        print(f"worst loop share per core {worst['loop_share_cpu']:.2f} ({Path(worst['scene']).name}); "
              f"floor {FLOOR}: {'MET' if worst['loop_share_cpu'] >= FLOOR else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
