"""Throughput of the golden model, measured in one run.

    python benchmarks/bench_golden.py [--log2n 22] [--repeats 5]

Compares on 2**22 inputs of a 4-material scene (16-bit in and out, the
default scene's widths and rounding):

* numpy   - ``model.golden.evaluate`` (int64, bit-accurate)
* exact   - ``model.golden.evaluate_exact`` (Python ints), on a subsample, scaled
* float64 - the same cubic in float64 numpy: Horner, clamp to [0, 1], cutoff
* apytypes - the same fixed-point datapath in ``apytypes.APyFixedArray``,
  asserted bit-exact against the golden model before it is timed (single
  thread, and also with apytypes' default thread pool)

Prints values/s, the ratios numpy/float64 and numpy/apytypes, whether the
floors (numpy >= float64, numpy >= 3x apytypes) are met, and, if the
first floor is missed, a line-level profile of ``evaluate``.
"""

import argparse
import statistics
import sys
import time
from collections import defaultdict

import apytypes
import numpy as np

from cubispec.model import fixedpoint as fp_mod
from cubispec.model import golden as golden_mod
from cubispec.model.cubic import Cubic
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.fixedpoint import Format, Rounding
from cubispec.model.golden import evaluate, evaluate_exact
from cubispec.model.quantize import build_rom, coefficient_formats

Q, G = 0.5, 1 / 18


def interp_cubic(n):
    """Variant 1 (three-point interpolation), from the paper summary's closed
    form f(x) = x p(x), p the quadratic through (1, 1), (r, Q/r), (l, G/l)."""
    r, l = Q ** (1 / n), G ** (1 / n)
    pts = [(1.0, 1.0), (r, Q / r), (l, G / l)]
    # Lagrange basis, expanded to p(x) = a x^2 + b x + c
    a = b = c = 0.0
    for i, (xi, yi) in enumerate(pts):
        xj, xk = (p[0] for j, p in enumerate(pts) if j != i)
        w = yi / ((xi - xj) * (xi - xk))
        a += w
        b += -w * (xj + xk)
        c += w * xj * xk
    return Cubic(n, "interp", a, b, c, l, Q, G, r, l)


SCENE = [("rubber", 5), ("plastic", 45), ("ceramic", 120.5), ("chrome", 1000)]


def make_scene(rounding="half_up"):
    cubics = [(name, interp_cubic(n)) for name, n in SCENE]
    cfg = DatapathConfig(x=Format(False, 1, 15), x2=Step(30, rounding), x3=Step(30, rounding),
                         pa=Step(20, rounding), pb=Step(20, rounding), pc=Step(20, rounding),
                         out=Format(False, 0, 16), out_rounding=rounding)
    cfg = cfg.replace(**coefficient_formats([c for _, c in cubics], 12, cfg.coef_rounding))
    return cfg, build_rom(cfg, cubics), cubics


# -- float64 -------------------------------------------------------------------

def float64_unit(coef, x_codes, mat, one):
    """Float64 Horner + clamp + cutoff, per-element coefficients gathered by material."""
    a, b, c, t = (coef[i][mat] for i in range(4))
    x = np.minimum(x_codes, one) * (1.0 / one)
    y = ((a * x + b) * x + c) * x
    np.clip(y, 0.0, 1.0, out=y)
    y[x < t] = 0.0
    return y


# -- apytypes ------------------------------------------------------------------

APY_Q = {Rounding.FLOOR: "TRN", Rounding.HALF_UP: "RND", Rounding.HALF_EVEN: "RND_CONV"}


def apytypes_unit(apy, cfg, table, x_codes, mat):
    """The datapath of docs/fixed-point.md in APyFixedArray arithmetic.

    apytypes formats are all signed, so each unsigned UQi.f value is held in
    SQ(i+1).f. Input saturation and the cutoff compare integer input codes
    (numpy); every multiply, rounding, add, clamp and the output
    saturation are apytypes operations.
    """
    A = apy.APyFixedArray
    qm = {r: getattr(apy.QuantizationMode, name) for r, name in APY_Q.items()}
    xf = cfg.x.frac_bits
    xs_codes = np.minimum(x_codes, 1 << xf)
    xs = A(xs_codes, int_bits=2, frac_bits=xf)
    ca = A(table[mat, 0], bits=cfg.a.width, frac_bits=cfg.a.frac_bits)
    cb = A(table[mat, 1], bits=cfg.b.width, frac_bits=cfg.b.frac_bits)
    cc = A(table[mat, 2], bits=cfg.c.width, frac_bits=cfg.c.frac_bits)
    x2 = (xs * xs).cast(int_bits=2, frac_bits=cfg.x2.frac_bits, quantization=qm[cfg.x2.rounding])
    x3 = (x2 * xs).cast(int_bits=2, frac_bits=cfg.x3.frac_bits, quantization=qm[cfg.x3.rounding])
    pa = (ca * x3).cast(int_bits=cfg.a.int_bits + 1, frac_bits=cfg.pa.frac_bits, quantization=qm[cfg.pa.rounding])
    pb = (cb * x2).cast(int_bits=cfg.b.int_bits + 1, frac_bits=cfg.pb.frac_bits, quantization=qm[cfg.pb.rounding])
    pc = (cc * xs).cast(int_bits=cfg.c.int_bits + 1, frac_bits=cfg.pc.frac_bits, quantization=qm[cfg.pc.rounding])
    s = pa + pb + pc
    s[s < 0] = apy.APyFixed(0, int_bits=s.int_bits, frac_bits=s.frac_bits)
    s[s > 1] = apy.APyFixed(1 << s.frac_bits, int_bits=s.int_bits, frac_bits=s.frac_bits)
    of = cfg.out.frac_bits
    y = s.cast(int_bits=2, frac_bits=of, quantization=qm[cfg.out_rounding])
    if cfg.out.int_bits == 0:  # UQ0.f: 1.0 saturates to the all-ones code, SQ1.f's maximum
        y = y.cast(int_bits=1, frac_bits=of, overflow=apy.OverflowMode.SAT)
    codes = y.to_bits(numpy=True).astype(np.int64)  # y >= 0: the bit pattern is the code
    codes[xs_codes < table[mat, 3]] = 0
    return codes


# -- timing --------------------------------------------------------------------

def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def line_profile(fn, files):
    """Exclusive wall time per source line of the Python functions in ``files``.

    A tiny ``sys.settrace`` tracer: the time between two trace events is
    charged to the line on top of the stack, so a line that calls another
    traced function (``shift_round``) is charged only for its own numpy work.
    The lines are whole-array operations, so the tracer's overhead is small.
    """
    acc = defaultdict(float)
    hits = defaultdict(int)
    stack = []
    last = [time.perf_counter()]

    def charge():
        now = time.perf_counter()
        if stack:
            acc[stack[-1]] += now - last[0]
        last[0] = now

    def key(frame):
        return frame.f_code.co_filename, frame.f_lineno, frame.f_code.co_name

    def local(frame, event, arg):
        if event == "line":
            charge()
            stack[-1] = key(frame)
            hits[stack[-1]] += 1
        elif event == "return":
            charge()
            stack.pop()
        return local

    def on_call(frame, event, arg):
        if frame.f_code.co_filename not in files:
            return None
        charge()
        stack.append(key(frame))
        return local

    sys.settrace(on_call)
    try:
        t0 = time.perf_counter()
        fn()
        total = time.perf_counter() - t0
    finally:
        sys.settrace(None)
    return total, acc, hits


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log2n", type=int, default=22)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--exact-n", type=int, default=1 << 14, help="subsample for the exact path")
    ap.add_argument("--profile", action="store_true", help="profile golden.evaluate even if the floor is met")
    args = ap.parse_args(argv)

    n = 1 << args.log2n
    cfg, rom, cubics = make_scene()
    table = rom.table()
    one = cfg.x_sat.one
    rng = np.random.default_rng(2024)
    x = rng.integers(0, 1 << cfg.x.width, size=n, dtype=np.int64)
    mat = rng.integers(0, len(rom), size=n, dtype=np.int64)
    coef = [np.array([getattr(cu, k) for _, cu in cubics]) for k in ("a", "b", "c", "cutoff")]

    print(f"scene: {', '.join(f'{name} n={cu.n:g}' for name, cu in cubics)}")
    print(f"config: {cfg!r}")
    print(f"inputs: 2^{args.log2n} = {n} (random codes of {cfg.x!r}, random materials); "
          f"median of {args.repeats}; numpy {np.__version__}")

    # ---- correctness before timing -------------------------------------
    apy = apytypes
    sample = slice(0, 1 << 16)
    ref = evaluate(cfg, rom, mat[sample], x[sample])
    ex = np.array(evaluate_exact(cfg, rom, mat[:4096].tolist(), x[:4096].tolist()))
    assert np.array_equal(ref[:4096], ex), "numpy path != exact path"
    got = apytypes_unit(apy, cfg, table, x[sample], mat[sample])
    assert np.array_equal(got, ref), f"apytypes != golden at {int(np.flatnonzero(got != ref)[0])}"
    for rmode in ("floor", "half_even"):  # the translation holds for every rounding mode
        c2, r2, _ = make_scene(rmode)
        t2 = r2.table()
        s2 = slice(0, 1 << 14)
        assert np.array_equal(apytypes_unit(apy, c2, t2, x[s2], mat[s2]), evaluate(c2, r2, mat[s2], x[s2])), rmode
    fl = float64_unit(coef, x[sample], mat[sample], one)
    print(f"checks: apytypes == golden bit for bit on {1 << 16} + 2x{1 << 14} vectors (3 rounding modes); "
          f"numpy == exact on 4096; max |golden/fs - float64| = "
          f"{np.max(np.abs(ref / cfg.full_scale - fl)):.2e}")

    # ---- timing ----------------------------------------------------------
    results = {}
    results["numpy (golden.evaluate)"] = n / median_time(lambda: evaluate(cfg, rom, mat, x), args.repeats)
    results["float64 numpy"] = n / median_time(lambda: float64_unit(coef, x, mat, one), args.repeats)
    default_threads = apy.n_threads()
    apy.reset_thread_pool(1)
    results["apytypes (1 thread)"] = n / median_time(lambda: apytypes_unit(apy, cfg, table, x, mat), args.repeats)
    apy.reset_thread_pool(0)
    threads = apy.n_threads()
    results[f"apytypes ({threads} threads)"] = n / median_time(lambda: apytypes_unit(apy, cfg, table, x, mat),
                                                               args.repeats)
    apy.reset_thread_pool(default_threads)
    m = min(args.exact_n, n)
    xl, ml = x[:m].tolist(), mat[:m].tolist()
    results[f"exact (golden.evaluate_exact, {m} scaled)"] = m / median_time(
        lambda: evaluate_exact(cfg, rom, ml, xl), max(1, args.repeats // 2))

    print()
    width = max(len(k) for k in results)
    for k, v in results.items():
        print(f"  {k:<{width}}  {v / 1e6:10.3f} M values/s")
    v_np = results["numpy (golden.evaluate)"]
    v_fl = results["float64 numpy"]
    v_apy1 = results["apytypes (1 thread)"]
    v_apyn = results[f"apytypes ({threads} threads)"]
    v_ex = results[f"exact (golden.evaluate_exact, {m} scaled)"]
    r_fl = v_np / v_fl
    r_apy1 = v_np / v_apy1
    r_apyn = v_np / v_apyn
    print()
    print(f"  numpy / float64            = {r_fl:7.3f}   floor >= 1:     {'MET' if r_fl >= 1 else 'MISSED'}")
    print(f"  numpy / apytypes (1 thr)   = {r_apy1:7.3f}   floor >= 3:     {'MET' if r_apy1 >= 3 else 'MISSED'}")
    print(f"  numpy / apytypes ({threads} thr)   = {r_apyn:7.3f}   floor >= 3:     "
          f"{'MET' if r_apyn >= 3 else 'MISSED'}")
    print(f"  numpy / exact              = {v_np / v_ex:7.1f}")

    if r_fl < 1 or args.profile:
        why = "misses" if r_fl < 1 else "meets"
        print(f"\nnumpy path {why} float64's rate; line profile of golden.evaluate "
              f"(one call, 2^{args.log2n} inputs)")
        files = {golden_mod.__file__, fp_mod.__file__}
        total, acc, hits = line_profile(lambda: evaluate(cfg, rom, mat, x), files)
        src = {}
        for f in files:
            with open(f) as fh:
                src[f] = fh.read().splitlines()
        rows = sorted(acc.items(), key=lambda kv: -kv[1])
        print(f"  total {total * 1e3:.1f} ms traced, {sum(acc.values()) * 1e3:.1f} ms attributed to lines "
              f"(exclusive time; numpy work is charged to the line that calls it)")
        for (f, line, func), t in rows[:20]:
            name = "golden.py" if f == golden_mod.__file__ else "fixedpoint.py"
            print(f"  {t * 1e3:8.1f} ms {100 * t / total:5.1f}%  x{hits[(f, line, func)]:<2d} "
                  f"{name}:{line:<4d} {func:<12} {src[f][line - 1].strip()[:70]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
