"""Helpers shared by the test modules: generated pages, the command line run in
this process, the one stream driver of the RTL in Amaranth's simulator, and
the independent fixed-point models of docs/fixed-point.md (``Spec``, ``Doc``)."""

import contextlib
import io
import random
import re
import sys
import traceback
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import pytest
from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from cubispec.sim.stream import user_tag
from cubispec.tools.versions import stale

ROOT = Path(__file__).resolve().parent.parent

# A report's scene: 14 bits keep every golden-model row cheap and are the
# fewest that give n = 1000's epicentre its 4 codes (model.scene.MIN_ZONE_CODES);
# n = 1000 gives the x axis three decimals ("1.000" at its right end), where a
# narrow margin used to clip it.
REPORT_SCENE = """
[datapath]
input_bits = 14
output_bits = 12
coef_frac = 10
x2_frac = 22
x3_frac = 22
product_frac = 16

[hardware]
multiplier_stages = 1
clock_mhz = 125

[[material]]
name = "matte"
n = 8

[[material]]
name = "chrome"
n = 1000
"""


def check_generated(rel, regenerate=None):
    """Fail unless the generated page ``rel`` (relative to the repository) was
    made with the installed tools and, when ``regenerate`` (a callable giving
    the generator's text now) is given, equals that text.

    A page made with other tools fails with one line that names the tool, both
    versions and ``make docs``: its numbers are never compared with another
    toolchain's.
    """
    text = (ROOT / rel).read_text(encoding="utf-8")
    why = stale(text, rel)
    if why:
        pytest.fail(why, pytrace=False)
    if regenerate is not None:
        assert text == regenerate(), f"{rel} is not its generator's output: regenerate it with 'make docs'"


# -- the command line in this process ----------------------------------------------

@dataclass(frozen=True)
class MainResult:
    """What :func:`run_main` saw: the exit status, both streams, and the
    traceback of an exception that escaped ``main`` (``None`` if none did)."""

    returncode: int | None
    stdout: str
    stderr: str
    escaped: str | None

    def error_lines(self):
        """The non-empty lines of stderr that are not ``[cubispec] `` progress."""
        return [ln for ln in self.stderr.splitlines() if ln.strip() and not ln.startswith("[cubispec] ")]


def run_main(argv, stdin=b""):
    """``cubispec.cli.main.main(argv)`` in this process, without a fresh
    interpreter's second of start-up: stdout, stderr and stdin replaced, every
    warning a user would see shown on the captured stderr, and an
    exception that escapes ``main`` (a traceback for a user) caught and
    returned instead of raised. ``stdin``: bytes (or text, as UTF-8), read
    through ``sys.stdin`` or its ``buffer`` as from a pipe."""
    from cubispec.cli.main import main
    out, err = io.StringIO(), io.StringIO()
    escaped, rc = None, None
    old_stdin = sys.stdin
    sys.stdin = io.TextIOWrapper(io.BytesIO(stdin.encode() if isinstance(stdin, str) else stdin), encoding="utf-8")
    try:
        with warnings.catch_warnings(record=True) as caught, \
                contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            warnings.simplefilter("always")
            # hidden by the interpreter's default filters: a user never sees these
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.filterwarnings("ignore", category=category)
            try:
                rc = main([str(a) for a in argv])
            except SystemExit as e:        # argparse's --help and --version
                rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
            except Exception:              # a user would see its traceback
                escaped = traceback.format_exc()
    finally:
        sys.stdin = old_stdin
    text = err.getvalue() + "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno)
                                    for w in caught)
    return MainResult(rc, out.getvalue(), text, escaped)


# -- the stream driver ------------------------------------------------------------

class Trace:
    """What the bench saw, cycle by cycle, and the transfers."""

    def __init__(self):
        self.cycles = []      # (rst, i_valid, i_ready, o_valid, o_ready, o_y, o_user)
        self.accepted = []    # (cycle, segment, item index)
        self.taken = []       # (cycle, segment, y, user)


def drive(unit, items, *, p_valid=1.0, p_ready=1.0, resets=(), seed=0, tail=None):
    """Stream ``items`` through ``unit`` (its ``i`` and ``o`` streams);
    ``resets`` are ``(cycle, length)`` pulses of ``rst``. Item ``k`` carries
    the user bits ``user_tag(k, unit.user_bits)``. Stops when every item is
    in and every result of the last segment is out (or after a generous
    cycle limit)."""
    rnd = random.Random(seed)
    top = Module()
    top.domains.sync = cd = ClockDomain("sync")
    top.submodules.dut = unit
    sim = Simulator(top)
    sim.add_clock(1e-6)
    reset_cycles = {c + i for c, n in resets for i in range(n)}
    last_reset = max(reset_cycles, default=-1)
    limit = 30 * len(items) + 50 * unit.latency + last_reset + 100
    trace = Trace()

    async def bench(ctx):
        i, segment, prev_rst = 0, 0, False
        for cycle in range(limit):
            rst = cycle in reset_cycles
            if rst and not prev_rst:
                segment += 1
            prev_rst = rst
            pending = sum(1 for a in trace.accepted if a[1] == segment) - \
                sum(1 for t in trace.taken if t[1] == segment)
            if i >= len(items) and pending == 0 and cycle > last_reset:
                break
            ctx.set(cd.rst, rst)
            offer = i < len(items) and rnd.random() < p_valid
            ctx.set(unit.i.valid, offer)
            if offer:
                m, x = items[i]
                ctx.set(unit.i.payload.x, x)
                if unit.has_rom:
                    ctx.set(unit.i.payload.material, m)
                if unit.user_bits:
                    ctx.set(unit.i.payload.user, user_tag(i, unit.user_bits))
            ready = rnd.random() < p_ready
            ctx.set(unit.o.ready, ready)
            i_ready, o_valid, o_y = ctx.get(unit.i.ready), ctx.get(unit.o.valid), ctx.get(unit.o.payload.y)
            o_user = ctx.get(unit.o.payload.user) if unit.user_bits else 0
            trace.cycles.append((rst, offer, i_ready, o_valid, ready, o_y, o_user))
            if offer and i_ready:
                trace.accepted.append((cycle, segment, i))
                i += 1
            if o_valid and ready:
                trace.taken.append((cycle, segment, o_y, o_user))
            await ctx.tick()
        else:
            raise AssertionError(f"the stream did not finish in {limit} cycles")

    sim.add_testbench(bench)
    sim.run()
    return trace


def check_protocol(unit, trace):
    """Cycle-by-cycle rules of the handshake."""
    for t, (rst, _, i_ready, o_valid, o_ready, o_y, o_user) in enumerate(trace.cycles):
        assert i_ready == ((not o_valid or o_ready) and not rst), f"cycle {t}: i_ready"
        if rst:
            assert not o_valid, f"cycle {t}: o_valid during reset"
        if t and not rst:
            p_rst, _, _, p_valid, p_ready, p_y, p_user = trace.cycles[t - 1]
            if p_valid and not p_ready and not p_rst:
                assert o_valid and (o_y, o_user) == (p_y, p_user), f"cycle {t}: a stalled result changed"


# =============================================================================
# The independent fixed-point models, from docs/fixed-point.md only
# =============================================================================
# Third models of the unit (beside the golden model's numpy and exact paths),
# each written from the page alone, with Fraction arithmetic and its own
# rounding code: ``Spec`` the direct form ("The direct form, step by step"),
# ``Doc`` the horner, shifted and exact structures. Both also re-derive the ROM
# codes (coefficients, cutoff, full-scale adjust, the shift). Two authors, two
# rounders: they share no code with each other or with cubispec.

HALF = Fraction(1, 2)


def spec_round(v, f, mode):
    """docs, "Rounding modes": bring the rational v to f fractional bits."""
    t = Fraction(v) * 2 ** f
    fl = t.numerator // t.denominator          # floor(t)
    frac = t - fl                              # in [0, 1)
    if mode == "floor":
        return fl
    if mode == "half_up":                      # floor(t + 1/2)
        return fl + 1 if frac >= HALF else fl
    if mode == "half_even":                    # nearest, ties to even
        if frac > HALF or (frac == HALF and fl % 2 != 0):
            return fl + 1
        return fl
    raise AssertionError(mode)


def spec_ceil(v):
    v = Fraction(v)
    return -((-v.numerator) // v.denominator)


class Spec:
    """The unit, step by step as docs/fixed-point.md says ("The direct form")."""

    def __init__(self, cfg):
        # Only the named parameters of the configuration are read.
        self.xf = cfg.x.frac_bits
        self.x_max = 2 ** (cfg.x.int_bits + cfg.x.frac_bits) - 1
        self.x2f, self.m_x2 = cfg.x2.frac_bits, cfg.x2.rounding.value
        self.x3f, self.m_x3 = cfg.x3.frac_bits, cfg.x3.rounding.value
        self.af, self.bf, self.cf = cfg.a.frac_bits, cfg.b.frac_bits, cfg.c.frac_bits
        self.coef_formats = {n: getattr(cfg, n) for n in "abc"}
        self.paf, self.m_pa = cfg.pa.frac_bits, cfg.pa.rounding.value
        self.pbf, self.m_pb = cfg.pb.frac_bits, cfg.pb.rounding.value
        self.pcf, self.m_pc = cfg.pc.frac_bits, cfg.pc.rounding.value
        self.of, self.m_out = cfg.out.frac_bits, cfg.out_rounding.value
        self.m_coef = cfg.coef_rounding.value
        # "Derived widths": PA, PB, PC are SQ(i+1).pf, s is SQ(max(i)+1+2).sf
        ints = {n: getattr(cfg, n).int_bits for n in "abc"}
        self.p_int = {"a": ints["a"] + 1, "b": ints["b"] + 1, "c": ints["c"] + 1}
        self.s_int = max(ints.values()) + 1 + 2
        self.sf = max(self.paf, self.pbf, self.pcf)
        # "For UQ0.f outputs 1.0 becomes the largest code (all ones); for UQ1.f it is 2^f."
        self.out_max = 2 ** (cfg.out.int_bits + cfg.out.frac_bits) - 1
        self.full_scale = 2 ** self.of - 1 if cfg.out.int_bits == 0 else 2 ** self.of

    def __call__(self, X, A, B, C, T):
        assert 0 <= X <= self.x_max
        one = 2 ** self.xf
        Xs = min(X, one)                                           # 1. saturate
        xs = Fraction(Xs, one)
        X2 = spec_round(xs * xs, self.x2f, self.m_x2)              # 2. square
        x2 = Fraction(X2, 2 ** self.x2f)
        X3 = spec_round(x2 * xs, self.x3f, self.m_x3)              # 3. cube, from the rounded square
        x3 = Fraction(X3, 2 ** self.x3f)
        a, b, c = Fraction(A, 2 ** self.af), Fraction(B, 2 ** self.bf), Fraction(C, 2 ** self.cf)
        PA = spec_round(a * x3, self.paf, self.m_pa)               # 4. products
        PB = spec_round(b * x2, self.pbf, self.m_pb)
        PC = spec_round(c * xs, self.pcf, self.m_pc)
        s = Fraction(PA, 2 ** self.paf) + Fraction(PB, 2 ** self.pbf) + Fraction(PC, 2 ** self.pcf)  # 5.
        # "No step of the datapath can overflow": each result fits its documented format
        assert 0 <= X2 <= 2 ** self.x2f and 0 <= X3 <= 2 ** self.x3f      # UQ1.x2f, UQ1.x3f, <= 1
        for P, n, f in ((PA, "a", self.paf), (PB, "b", self.pbf), (PC, "c", self.pcf)):
            w = self.p_int[n] + f
            assert -2 ** (w - 1) <= P <= 2 ** (w - 1) - 1, f"P{n.upper()} overflows SQ{self.p_int[n]}.{f}"
        S, w = s * 2 ** self.sf, self.s_int + self.sf
        assert S.denominator == 1 and -2 ** (w - 1) <= S <= 2 ** (w - 1) - 1, "sum overflows"
        s = min(max(s, Fraction(0)), Fraction(1))                  # 6. clamp
        Y = min(spec_round(s, self.of, self.m_out), self.out_max)  # 7. output
        return 0 if Xs < T else Y                                  # 8. cutoff

    # -- "From float coefficients to codes" --------------------------------
    def codes(self, cubic):
        """(A, B, C, T, adjust) of one material."""
        got = {}
        for n, frac in (("a", self.af), ("b", self.bf), ("c", self.cf)):
            k = spec_round(Fraction(getattr(cubic, n)), frac, self.m_coef)
            fmt = self.coef_formats[n]
            w = fmt.int_bits + fmt.frac_bits
            assert -2 ** (w - 1) <= k <= 2 ** (w - 1) - 1, f"coefficient {n} does not fit"
            got[n] = k
        T = spec_ceil(Fraction(cubic.cutoff) * 2 ** self.xf)
        one = 2 ** self.xf

        def full(adj):
            return self(one, got["a"], got["b"], got["c"] + adj, T) == self.full_scale

        # "C is raised by one ulp at a time until it is [full scale]": the
        # smallest adj >= 0 with full(adj). At x = 1.0 every step before the
        # sum is exact except PC = round(C * 1), which is non-decreasing in C,
        # and the sum, clamp, rounding and min are non-decreasing too, so
        # full(adj) is monotone in adj: a galloping + bisection search finds
        # the same smallest adj as the one-ulp loop, in log time.
        if full(0):
            return got["a"], got["b"], got["c"], T, 0
        hi = 1
        while not full(hi):
            hi *= 2
            assert hi < 2 ** 40
        lo = hi // 2  # full(lo) is false (or lo == 0, checked above)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if full(mid):
                hi = mid
            else:
                lo = mid
        fmt = self.coef_formats["c"]
        w = fmt.int_bits + fmt.frac_bits
        assert got["c"] + hi <= 2 ** (w - 1) - 1, "adjusted c does not fit"
        return got["a"], got["b"], got["c"] + hi, T, hi


def spec_coef_formats(cubics, frac_bits, mode):
    """docs: "each coefficient format gets the fewest integer bits that hold
    every material's code with two ulps of head-room"."""
    out = {}
    for n in "abc":
        codes = [spec_round(Fraction(getattr(cu, n)), frac_bits, mode) for cu in cubics]
        lo, hi = min(codes) - 2, max(codes) + 2
        i = 0
        while not (i + frac_bits >= 2 and -2 ** (i + frac_bits - 1) <= lo and hi <= 2 ** (i + frac_bits - 1) - 1):
            i += 1
        out[n] = (i, frac_bits)
    return out



def doc_round(v, f, mode):
    """"Rounding modes": the rational v to f fractional bits, as an integer code."""
    t = Fraction(v) * 2 ** f
    fl = t.numerator // t.denominator
    rest = t - fl
    if mode == "floor":
        return fl
    if mode == "half_up":
        return fl + (rest >= HALF)
    assert mode == "half_even"
    return fl + (rest > HALF or (rest == HALF and fl % 2 == 1))


def doc_ceil(v):
    v = Fraction(v)
    return -((-v.numerator) // v.denominator)


def doc_floor(v):
    v = Fraction(v)
    return v.numerator // v.denominator


def doc_signed_int_bits(lo_code, hi_code, f):
    """"the narrowest signed format (at least one integer bit) with f fractional bits holding both"."""
    i = 1
    while not (-2 ** (i + f - 1) <= lo_code and hi_code <= 2 ** (i + f - 1) - 1):
        i += 1
    return i


class Doc:
    """The horner, shifted and exact structures of docs/fixed-point.md."""

    def __init__(self, cfg):
        # Only named parameters of the configuration are read.
        self.structure = cfg.structure
        self.xf = cfg.x.frac_bits
        self.one = 2 ** self.xf
        self.x_max = 2 ** (cfg.x.int_bits + cfg.x.frac_bits) - 1
        self.coef = {n: (getattr(cfg, n).int_bits, getattr(cfg, n).frac_bits) for n in "abc"}
        self.step = {s: (getattr(cfg, s).frac_bits, getattr(cfg, s).rounding.value) for s in ("pa", "pb", "pc")}
        self.of, self.m_out = cfg.out.frac_bits, cfg.out_rounding.value
        self.m_coef = cfg.coef_rounding.value
        self.out_max = 2 ** (cfg.out.int_bits + cfg.out.frac_bits) - 1
        self.full_scale = 2 ** self.of - 1 if cfg.out.int_bits == 0 else 2 ** self.of
        if self.structure in ("horner", "shifted"):
            self.formats = self._derived_formats()

    # -- "Derived widths of the Horner structures" --------------------------
    def _derived_formats(self):
        def coef_interval(n):
            i, f = self.coef[n]
            return Fraction(-2 ** (i - 1)), Fraction(2 ** (i - 1)) - Fraction(1, 2 ** f)

        def product(iv, f):
            lo, hi = doc_floor(min(iv[0], 0) * 2 ** f), doc_ceil(max(iv[1], 0) * 2 ** f)
            return (doc_signed_int_bits(lo, hi, f), f), (Fraction(lo, 2 ** f), Fraction(hi, 2 ** f))

        def add(iv1, iv2, f):
            iv = (iv1[0] + iv2[0], iv1[1] + iv2[1])
            return (doc_signed_int_bits(iv[0] * 2 ** f, iv[1] * 2 ** f, f), f), iv

        out = {}
        paf, pbf, pcf = (self.step[s][0] for s in ("pa", "pb", "pc"))
        out["pa"], iv = product(coef_interval("a"), paf)
        out["ua"], iv = add(iv, coef_interval("b"), max(paf, self.coef["b"][1]))
        out["pb"], iv = product(iv, pbf)
        out["ub"], iv = add(iv, coef_interval("c"), max(pbf, self.coef["c"][1]))
        out["pc"], iv = product(iv, pcf)
        if self.structure == "shifted":
            out["sum"], _ = add(iv, (Fraction(1), Fraction(1)), pcf)
        else:
            out["sum"] = out["pc"]
        return out

    def _fits(self, name, value):
        i, f = self.formats[name]
        code = value * 2 ** f
        assert code.denominator == 1, (name, value)
        assert -2 ** (i + f - 1) <= code <= 2 ** (i + f - 1) - 1, f"{name} = {value} overflows SQ{i}.{f}"

    # -- the steps ------------------------------------------------------------
    def __call__(self, X, A, B, C, T, K=0):
        assert 0 <= X <= self.x_max
        Xs = min(X, self.one)                                   # 1. saturate
        xs = Fraction(Xs, self.one)
        if self.structure == "exact":
            S = self.square_bit(A, B, C)
            v = xs * xs if S else xs                              # 2. output
            Y = min(doc_round(v, self.of, self.m_out), self.out_max)
            return 0 if Xs < T else Y                             # 3. cutoff
        if self.structure == "shifted":
            D = self.one - Xs                                     # 2. z, exact
            Z = min(D * 2 ** K, self.one)
            t = Fraction(Z, self.one)
        else:
            t = xs
        a, b, c = (Fraction(code, 2 ** self.coef[n][1]) for code, n in ((A, "a"), (B, "b"), (C, "c")))
        paf, m_pa = self.step["pa"]
        pbf, m_pb = self.step["pb"]
        pcf, m_pc = self.step["pc"]
        pa = Fraction(doc_round(a * t, paf, m_pa), 2 ** paf)       # first product
        ua = pa + b                                                # first sum, exact
        pb = Fraction(doc_round(ua * t, pbf, m_pb), 2 ** pbf)      # second product
        ub = pb + c                                                # second sum
        pc = Fraction(doc_round(ub * t, pcf, m_pc), 2 ** pcf)      # third product
        s = 1 + pc if self.structure == "shifted" else pc          # the sum
        for name, value in (("pa", pa), ("ua", ua), ("pb", pb), ("ub", ub), ("pc", pc), ("sum", s)):
            self._fits(name, value)
        s = min(max(s, Fraction(0)), Fraction(1))                  # clamp
        Y = min(doc_round(s, self.of, self.m_out), self.out_max)  # output
        return 0 if Xs < T else Y                                  # cutoff

    def square_bit(self, A, B, C):
        """"A, B, C must be the codes of 0, 0, 1 (x) or 0, 1, 0 (x^2), from which S follows"."""
        ones = {n: 2 ** self.coef[n][1] for n in "abc"}
        assert (A, B, C) in ((0, 0, ones["c"]), (0, ones["b"], 0))
        return int(B == ones["b"])

    # -- "From float coefficients to codes" --------------------------------
    def _code(self, value, n):
        i, f = self.coef[n]
        k = doc_round(Fraction(value), f, self.m_coef)
        assert -2 ** (i + f - 1) <= k <= 2 ** (i + f - 1) - 1, f"coefficient {n} does not fit"
        return k

    def codes(self, cubic):
        """(A, B, C, T, adjust, K) of one material."""
        T = doc_ceil(Fraction(cubic.cutoff) * self.one)
        if self.structure == "exact":
            power = {(0, 0, 1): 1, (0, 1, 0): 2}[(cubic.a, cubic.b, cubic.c)]
            ones = {n: 2 ** self.coef[n][1] for n in "abc"}
            return (0, ones["b"] if power == 2 else 0, ones["c"] if power == 1 else 0, T, 0, 0)
        if self.structure == "shifted":
            K = max(k for k in range(self.xf + 1) if (self.one - T) * 2 ** k <= self.one)
            a, b, c = (Fraction(getattr(cubic, n)) for n in "abc")
            p1, p2, p3 = -(3 * a + 2 * b + c), 3 * a + b, -a
            q1, q2, q3 = p1 / 2 ** K, p2 / 2 ** (2 * K), p3 / 2 ** (3 * K)
            A, B, C = self._code(q3, "a"), self._code(q2, "b"), self._code(q1, "c")
            assert self(self.one, A, B, C, T, K) == self.full_scale     # "z = 0 gives exactly 1"
            return A, B, C, T, 0, K
        A, B, C = (self._code(getattr(cubic, n), n) for n in "abc")
        adjust = 0
        while self(self.one, A, B, C + adjust, T) != self.full_scale:  # "raised by one ulp at a time"
            adjust += 1
            assert adjust < 10_000
        return A, B, C + adjust, T, adjust, 0


def doc_coef_formats(cubics, frac_bits, mode, structure, xf):
    """"the fewest integer bits that hold every material's code with two ulps
    of head-room", of the values each structure codes."""
    values = []
    for cu in cubics:
        if structure == "shifted":
            T = doc_ceil(Fraction(cu.cutoff) * 2 ** xf)
            one = 2 ** xf
            K = max(k for k in range(xf + 1) if (one - T) * 2 ** k <= one)
            a, b, c = (Fraction(getattr(cu, n)) for n in "abc")
            values.append({"a": -a / 2 ** (3 * K), "b": (3 * a + b) / 2 ** (2 * K),
                           "c": -(3 * a + 2 * b + c) / 2 ** K})
        else:
            values.append({n: Fraction(getattr(cu, n)) for n in "abc"})
    out = {}
    for n in "abc":
        codes = [doc_round(v[n], frac_bits, mode) for v in values]
        out[n] = (doc_signed_int_bits(min(codes) - 2, max(codes) + 2, frac_bits), frac_bits)
    return out


# The small representative unit each FPGA family's test synthesises (one
# material, 8-bit input, one seed): seconds per family, cold
# (tests/tools/test_target_*.py).
TINY_SYNTH_SCENE = """
[datapath]
input_bits = 8
output_bits = 8
x2_frac = 8
x3_frac = 8
coef_frac = 6
product_frac = 8

[hardware]
multiplier_stages = 1
clock_mhz = 50

[[material]]
name = "dull"
n = 5
"""


def operand_registers(verilog):
    """Width of every operand-limb register (``*_op_*``) that ``verilog`` declares."""
    return [int(hi) + 1 for hi in re.findall(r"reg (?:signed )?\[(\d+):0\] \w*_op_\w*", verilog)]


def tiny_synth(target, cache_dir, baseline=False):
    """:func:`cubispec.analysis.synthesis.synth_scene` of :data:`TINY_SYNTH_SCENE`
    on ``target`` (one seed, cache ``cache_dir``), and the unit's pipeline."""
    from cubispec.analysis.synthesis import synth_scene
    from cubispec.hw.cost import plan_scene
    from cubispec.hw.pipeline import pipeline
    from cubispec.model.scene import parse_scene
    p = plan_scene(parse_scene(TINY_SYNTH_SCENE, "tiny.toml"), target=target)
    return synth_scene(p, seeds=(1,), cache_dir=cache_dir, baseline=baseline), pipeline(p.unit)


#: A small segmented unit of three materials and 8 segments: the table's last
#: 8 addresses are past the last material's (they read zero, so that the formal
#: induction's arbitrary state reads a defined word).
SEGMENTED_SCENE = ('[datapath]\nstructure = "segmented"\nsegments = 8\ninput_bits = 11\noutput_bits = 8\n'
                   'coef_frac = 12\nproduct_frac = 12\nx2_frac = 6\n[[material]]\nname = "a"\nn = 5\n'
                   '[[material]]\nname = "b"\nn = 45\n[[material]]\nname = "c"\nn = 300\n')


#: The C++ main of a Verilator testbench of top module ``tb`` with a ``clk``
#: input: it toggles the clock until the testbench calls $finish.
TB_MAIN = ("#include \"Vtb.h\"\n#include \"verilated.h\"\n"
           "int main(int argc, char **argv) {\n  Verilated::commandArgs(argc, argv);\n  Vtb *tb = new Vtb;\n"
           "  tb->clk = 0; tb->eval();\n"
           "  while (!Verilated::gotFinish()) { tb->clk = !tb->clk; tb->eval(); }\n"
           "  tb->final(); delete tb;\n  return 0;\n}\n")
