"""The golden model against exact arithmetic and against docs/fixed-point.md.

* ``Spec`` (``tests/util.py``) is a third model of the unit, written from
  ``docs/fixed-point.md`` alone: Fraction arithmetic and its own rounding code.
  It also re-derives the ROM codes (coefficients, cutoff, full-scale adjust).
* ``evaluate`` (numpy int64) is compared with ``evaluate_exact`` (Python ints)
  on every 16-bit input code for several configurations, and on random samples
  for more.
* The full-scale guarantee, the cutoff, the int64 refusal and the float error
  budget are checked from first principles.
"""

from fractions import Fraction
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from cubispec.model.cubic import Cubic
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fixedpoint import Format
from cubispec.model.golden import check_int64, evaluate, evaluate_exact
from cubispec.model import quantize as quantize_mod
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.model.rom import MaterialCodes, Rom
from util import Spec, spec_coef_formats, spec_round



# =============================================================================
# Materials and configurations
# =============================================================================

def hand_cubic(n, a, b, c, cutoff):
    return Cubic(n, "interp", a, b, c, cutoff, 0.5, 1 / 18, 0.5 ** (1 / n), (1 / 18) ** (1 / n))


CUBICS = {
    "n1": hand_cubic(1, 0.0, 0.0, 1.0, 0.0),
    "n5": hand_cubic(5, 3.992, -4.180, 1.187, 0.56),
    "n45": hand_cubic(45, 364.0, -690.3, 327.3, 0.93),
    "n1000": hand_cubic(1000, 1.796e5, -3.584e5, 178801.0, 0.9971),
}
# n = 1000 uses c = 178801 rather than the 4-digit 1.788e5: with 1.788e5 the
# coefficients sum to 0, not 1, and quantize() refuses the material (its
# adjust is capped; see test_quantize_refuses_a_cubic_far_from_f1_eq_1).
ORIGINAL_N1000 = hand_cubic(1000, 1.796e5, -3.584e5, 1.788e5, 0.9971)
# The same cubics with c = 1 - a - b exactly, so that f(1) = 1 in float.
CONSISTENT = {
    name + "f1": hand_cubic(cu.n, cu.a, cu.b, 1.0 - cu.a - cu.b, cu.cutoff) for name, cu in CUBICS.items()
}

UQ = lambda i, f: Format(False, i, f)  # noqa: E731

CONFIGS = {
    # the defaults: x2/x3 30 bits, products 20 bits (more than the coefficient's 12), half_up, UQ0.16 out
    "default": (dict(), 12),
    # all floor, UQ1.15 output, products fewer frac bits (10) than the coefficients (14)
    "floor_uq1": (dict(x2=Step(28, "floor"), x3=Step(26, "floor"), pa=Step(10, "floor"), pb=Step(10, "floor"),
                       pc=Step(10, "floor"), out=UQ(1, 15), out_rounding="floor", coef_rounding="floor"), 14),
    # all half_even, coarse x2/x3, products coarser than the coefficients
    "even_coarse": (dict(x2=Step(12, "half_even"), x3=Step(10, "half_even"), pa=Step(8, "half_even"),
                         pb=Step(9, "half_even"), pc=Step(7, "half_even"), out=UQ(0, 16),
                         out_rounding="half_even", coef_rounding="half_even"), 13),
    # every step a different mode; pa finer, pb coarser, pc finer than the coefficient
    "mixed": (dict(x2=Step(29, "floor"), x3=Step(31, "half_even"), pa=Step(24, "half_up"), pb=Step(11, "floor"),
                   pc=Step(16, "half_even"), out=UQ(1, 15), out_rounding="half_even", coef_rounding="half_up"), 12),
    # steps that keep more bits than their operand (exact left shifts): x2 (32 > 30), pc (30 > 10 + 15)
    "left_shift": (dict(x2=Step(32, "half_even"), x3=Step(30, "floor"), pa=Step(20, "half_up"),
                        pb=Step(20, "half_even"), pc=Step(30, "floor"), out=UQ(0, 16)), 10),
    # coarse x2 and x3, narrow output
    "coarse_out8": (dict(x2=Step(14, "half_up"), x3=Step(13, "floor"), pa=Step(14, "half_even"),
                         pb=Step(12, "half_up"), pc=Step(14, "floor"), out=UQ(0, 8), out_rounding="half_up"), 11),
    # an input format with two integer bits: 3/4 of the codes are above 1.0
    "wide_x": (dict(x=UQ(2, 14), x2=Step(28, "half_up"), x3=Step(28, "half_even"), out=UQ(1, 12),
                    out_rounding="floor"), 12),
    # every rounding step drops exactly one bit, so half the products are exact
    # ties (negative ones included), and the output keeps every sum bit
    "ties_up": (dict(x2=Step(7, "half_up"), x3=Step(6, "half_up"), pa=Step(9, "half_up"), pb=Step(10, "half_up"),
                     pc=Step(18, "half_up"), out=UQ(1, 15), out_rounding="half_up", coef_rounding="half_up"), 4),
    "ties_even": (dict(x2=Step(7, "half_even"), x3=Step(6, "half_even"), pa=Step(9, "half_even"),
                       pb=Step(10, "half_even"), pc=Step(18, "half_even"), out=UQ(1, 15), out_rounding="half_even",
                       coef_rounding="half_even"), 4),
}
EXHAUSTIVE = ("default", "mixed", "even_coarse", "ties_up")
ALL_16BIT = np.arange(1 << 16, dtype=np.int64)


@cache
def setup(config_name, materials="hand"):
    kw, coef_frac = CONFIGS[config_name]
    cubics = CUBICS if materials == "hand" else CONSISTENT
    cfg = DatapathConfig(**kw)
    cfg = cfg.replace(**coefficient_formats(list(cubics.values()), coef_frac, cfg.coef_rounding))
    rom = build_rom(cfg, list(cubics.items()))
    return cfg, rom, cubics


def sample_codes(cfg, rom, index, k, seed):
    """Edge codes for one material plus k random ones."""
    one = cfg.x_sat.one
    T = rom.codes(index).cutoff
    edges = {0, 1, 2, T - 2, T - 1, T, T + 1, T + 2, one - 2, one - 1, one, one + 1, cfg.x.max_code,
             (one * 3) // 4, one // 2}
    rng = np.random.default_rng(seed)
    rand = rng.integers(0, cfg.x.max_code + 1, size=k).tolist()
    # denser near the top, where x^n lives for large n
    near = rng.integers(max(0, T - 64), one + 1, size=k // 2).tolist()
    return sorted(c for c in edges | set(rand) | set(near) if 0 <= c <= cfg.x.max_code)


# =============================================================================
# The ROM codes against the spec
# =============================================================================

@pytest.mark.parametrize("name", list(CONFIGS))
def test_rom_codes_follow_spec(name):
    cfg, rom, cubics = setup(name)
    spec = Spec(cfg)
    for i, (mname, cu) in enumerate(cubics.items()):
        m = rom.codes(i)
        assert m.name == mname and m.n == cu.n
        assert (m.a, m.b, m.c, m.cutoff, m.adjust) == spec.codes(cu), mname


@pytest.mark.parametrize("name", list(CONFIGS))
def test_coefficient_formats_follow_spec(name):
    cfg, _, cubics = setup(name)
    want = spec_coef_formats(list(cubics.values()), CONFIGS[name][1], cfg.coef_rounding.value)
    for n in "abc":
        fmt = getattr(cfg, n)
        assert fmt.signed and (fmt.int_bits, fmt.frac_bits) == want[n], n


@pytest.mark.parametrize("name", list(CONFIGS))
def test_derived_formats_follow_doc(name):
    cfg, _, _ = setup(name)
    xf = cfg.x.frac_bits
    assert cfg.x_sat == UQ(1, xf)
    assert cfg.x2_format == UQ(1, cfg.x2.frac_bits) and cfg.x3_format == UQ(1, cfg.x3.frac_bits)
    for n in "abc":
        assert cfg.product_format(n) == Format(True, getattr(cfg, n).int_bits + 1, getattr(cfg, "p" + n).frac_bits)
    sf = max(cfg.pa.frac_bits, cfg.pb.frac_bits, cfg.pc.frac_bits)
    assert cfg.sum_format == Format(True, max(getattr(cfg, n).int_bits for n in "abc") + 1 + 2, sf)
    assert cfg.full_scale == Spec(cfg).full_scale


# =============================================================================
# Spec model == exact path == numpy path
# =============================================================================

@pytest.mark.parametrize("name", list(CONFIGS))
def test_spec_vs_golden_sampled(name):
    cfg, rom, _ = setup(name)
    spec = Spec(cfg)
    for i in range(len(rom)):
        m = rom.codes(i)
        codes = sample_codes(cfg, rom, i, 300, seed=i)
        want = [spec(x, m.a, m.b, m.c, m.cutoff) for x in codes]
        assert evaluate_exact(cfg, rom, i, codes) == want, m.name
        got = evaluate(cfg, rom, np.full(len(codes), i), np.array(codes)).tolist()
        assert got == want, m.name


@pytest.mark.parametrize("name", EXHAUSTIVE)
def test_numpy_equals_exact_exhaustive(name):
    cfg, rom, _ = setup(name)
    assert cfg.x.width == 16
    for i in range(len(rom)):
        fast = evaluate(cfg, rom, i, ALL_16BIT)
        assert fast.dtype == np.int64 and fast.shape == ALL_16BIT.shape
        exact = np.array(evaluate_exact(cfg, rom, i, range(1 << 16)), dtype=np.int64)
        bad = np.flatnonzero(fast != exact)
        assert bad.size == 0, (rom.codes(i).name, int(bad[0]), int(fast[bad[0]]), int(exact[bad[0]]))


@pytest.mark.parametrize("name", [n for n in CONFIGS if n not in EXHAUSTIVE])
def test_numpy_equals_exact_random(name):
    cfg, rom, _ = setup(name)
    rng = np.random.default_rng(7)
    x = rng.integers(0, cfg.x.max_code + 1, size=4096)
    mat = rng.integers(0, len(rom), size=4096)
    fast = evaluate(cfg, rom, mat, x)
    exact = evaluate_exact(cfg, rom, mat.tolist(), x.tolist())
    assert fast.tolist() == exact


def test_numpy_broadcasts_material():
    cfg, rom, _ = setup("default")
    x = np.arange(0, 1 << 16, 97)
    for i in range(len(rom)):
        assert evaluate(cfg, rom, i, x).tolist() == evaluate(cfg, rom, np.full(x.shape, i), x).tolist()
    x2d = x[: 40 * 10].reshape(40, 10)
    assert evaluate(cfg, rom, 2, x2d).shape == (40, 10)
    assert evaluate_exact(cfg, rom, 2, int(x[5])) == int(evaluate(cfg, rom, 2, x)[5])


def test_bad_inputs():
    cfg, rom, _ = setup("default")
    with pytest.raises(ConfigError, match="x code"):
        evaluate(cfg, rom, 0, np.array([-1]))
    with pytest.raises(ConfigError, match="x code"):
        evaluate(cfg, rom, 0, np.array([1 << 16]))
    with pytest.raises(ConfigError, match="material"):
        evaluate(cfg, rom, len(rom), np.array([5]))
    with pytest.raises(ConfigError, match="material"):
        evaluate(cfg, rom, -1, np.array([5]))
    with pytest.raises(ConfigError, match="x code"):
        evaluate_exact(cfg, rom, 0, 1 << 16)
    with pytest.raises(ConfigError, match="x code"):
        evaluate_exact(cfg, rom, 0, -1)


# -- random configurations ------------------------------------------------------

mode = st.sampled_from(["floor", "half_up", "half_even"])


@st.composite
def random_config(draw):
    x = draw(st.sampled_from([UQ(1, 15), UQ(1, 12), UQ(2, 14), UQ(1, 10)]))
    out = UQ(draw(st.integers(0, 1)), draw(st.integers(6, 16)))
    kw = dict(x=x, out=out, out_rounding=draw(mode), coef_rounding=draw(mode))
    for step in ("x2", "x3", "pa", "pb", "pc"):
        kw[step] = Step(draw(st.integers(4, 34)), draw(mode))
    coef_frac = draw(st.integers(5, 11))
    names = draw(st.lists(st.sampled_from(sorted(CUBICS)), min_size=1, max_size=4, unique=True))
    return kw, coef_frac, names


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_config(), st.integers(0, 2**32 - 1))
def test_random_configs(drawn, seed):
    kw, coef_frac, names = drawn
    cubics = [(n, CUBICS[n]) for n in names]
    cfg = DatapathConfig(**kw)
    cfg = cfg.replace(**coefficient_formats([c for _, c in cubics], coef_frac, cfg.coef_rounding))
    spec = Spec(cfg)
    try:
        rom = build_rom(cfg, cubics)
    except ConfigError as e:
        # the only allowed refusal: no c code reaches full scale, either because
        # the adjusted c leaves its format (the doc's rule) or because the adjust
        # would exceed the cap quantize.py puts on it (not in the doc)
        assert "full scale" in str(e)
        event("refused: no c reaches full scale")
        limit = quantize_mod.MAX_ADJUST << (cfg.c.frac_bits - min(cfg.c.frac_bits, cfg.pc.frac_bits,
                                                                  cfg.out.frac_bits))
        refused = False
        for _, cu in cubics:
            try:
                refused |= spec.codes(cu)[4] >= limit
            except AssertionError as fit:
                assert "does not fit" in str(fit)
                refused = True
        assert refused
        return
    event("numpy" if max(cfg.raw_bits().values()) <= 63 else "exact only")
    for i, (_, cu) in enumerate(cubics):
        m = rom.codes(i)
        assert (m.a, m.b, m.c, m.cutoff, m.adjust) == spec.codes(cu)
        codes = sample_codes(cfg, rom, i, 40, seed)
        want = [spec(x, m.a, m.b, m.c, m.cutoff) for x in codes]
        assert evaluate_exact(cfg, rom, i, codes) == want
        if max(cfg.raw_bits().values()) <= 63:
            assert evaluate(cfg, rom, i, np.array(codes)).tolist() == want
    if max(cfg.raw_bits().values()) <= 63:
        rng = np.random.default_rng(seed)
        x = rng.integers(0, cfg.x.max_code + 1, size=1500)
        mat = rng.integers(0, len(rom), size=1500)
        assert evaluate(cfg, rom, mat, x).tolist() == evaluate_exact(cfg, rom, mat.tolist(), x.tolist())


# =============================================================================
# int64 limits of the numpy path
# =============================================================================

def _wide(**kw):
    """A config with the given changes and a ROM of all four materials."""
    cfg = DatapathConfig(**kw)
    if "a" not in kw:
        cfg = cfg.replace(**coefficient_formats(list(CUBICS.values()), 12, cfg.coef_rounding))
    return cfg, build_rom(cfg, list(CUBICS.items()))


#: Products wider than int64 that the numpy path holds in halves (mul_round).
WIDE_PRODUCTS = [
    # 40-bit coefficients: a * x3 needs 40 + 31 bits
    (dict(a=Format(True, 28, 12), b=Format(True, 28, 12), c=Format(True, 28, 12)), "a*x3"),
    # only b wide: 34 + 31 = 65
    (dict(a=Format(True, 20, 12), b=Format(True, 22, 12), c=Format(True, 20, 12)), "b*x2"),
    # only c wide: 48 + 16 = 64
    (dict(a=Format(True, 20, 12), b=Format(True, 20, 12), c=Format(True, 36, 12)), "c*x"),
    # a fine square: x2 * x needs 51 + 16 = 67
    (dict(x2=Step(50), a=Format(True, 6, 6), b=Format(True, 6, 6), c=Format(True, 6, 6)), "x2*x"),
]


def _config_of(kw):
    if "a" in kw and kw["a"].int_bits < 10:
        cubics = {k: CUBICS[k] for k in ("n1", "n5")}  # small enough for 6 integer bits
        cfg = DatapathConfig(**kw)
        return cfg, build_rom(cfg, list(cubics.items())), cubics
    return (*_wide(**kw), CUBICS)


@pytest.mark.parametrize("kw, step", WIDE_PRODUCTS)
def test_numpy_holds_products_wider_than_int64(kw, step):
    cfg, rom, cubics = _config_of(kw)
    assert cfg.raw_bits()[step] > 63 and check_int64(cfg) is None
    spec = Spec(cfg)
    for i, cu in enumerate(cubics.values()):
        m = rom.codes(i)
        codes = sample_codes(cfg, rom, i, 400, seed=5)
        want = [spec(x, m.a, m.b, m.c, m.cutoff) for x in codes]
        assert evaluate(cfg, rom, i, np.array(codes)).tolist() == want
        assert evaluate_exact(cfg, rom, i, codes) == want


@pytest.mark.parametrize("kw, step", [
    # 64-bit coefficients: a * x3 needs 64 + 31 bits
    (dict(a=Format(True, 52, 12), b=Format(True, 20, 12), c=Format(True, 20, 12)), "a*x3"),
    # only b too wide: 52 + 31 = 83
    (dict(a=Format(True, 20, 12), b=Format(True, 40, 12), c=Format(True, 20, 12)), "b*x2"),
    # only c too wide: 67 + 16 = 83
    (dict(a=Format(True, 20, 12), b=Format(True, 20, 12), c=Format(True, 55, 12)), "c*x"),
    # a fine square: x2 * x needs 67 + 16 = 83
    (dict(x2=Step(66), a=Format(True, 6, 6), b=Format(True, 6, 6), c=Format(True, 6, 6)), "x2*x"),
    # a square of 61 bits: every product holds it, but not a rounded result of a wide one
    (dict(x2=Step(60), a=Format(True, 6, 6), b=Format(True, 6, 6), c=Format(True, 6, 6)), "x2"),
    # a fine product: the sum needs 23 + 41 = 64 bits
    (dict(pa=Step(41)), "sum"),
])
def test_numpy_refuses_wide_configs(kw, step):
    cfg, rom, cubics = _config_of(kw)
    with pytest.raises(ConfigError) as e:
        evaluate(cfg, rom, 0, np.arange(10))
    assert repr(step) in str(e.value) or step in str(e.value)
    assert "int64" in str(e.value)
    # the exact path still works, and follows the spec
    spec = Spec(cfg)
    for i, cu in enumerate(cubics.values()):
        m = rom.codes(i)
        assert (m.a, m.b, m.c, m.cutoff, m.adjust) == spec.codes(cu)
        codes = sample_codes(cfg, rom, i, 100, seed=3)
        assert evaluate_exact(cfg, rom, i, codes) == [spec(x, m.a, m.b, m.c, m.cutoff) for x in codes]
        top = list(range(cfg.x_sat.one, cfg.x.max_code + 1, 97)) + [cfg.x_sat.one, cfg.x.max_code]
        assert evaluate_exact(cfg, rom, i, top) == [spec.full_scale] * len(top)


def test_numpy_at_the_int64_edge():
    # a * x3 and b * x2 need exactly 32 + 31 = 63 bits: accepted, and exact with
    # the extreme codes of the coefficient formats
    cfg = DatapathConfig(a=Format(True, 20, 12), b=Format(True, 20, 12), c=Format(True, 20, 12),
                         pa=Step(40, "half_even"), pb=Step(30, "half_up"), pc=Step(22, "floor"))
    bits = cfg.raw_bits()
    assert max(bits.values()) == 63
    lo, hi = cfg.a.min_code, cfg.a.max_code
    rom = Rom(cfg, [MaterialCodes("m0", 1, lo, hi, lo, 0), MaterialCodes("m1", 1, hi, lo, hi, 0),
                    MaterialCodes("m2", 1, lo, lo, lo, 0), MaterialCodes("m3", 1, hi, hi, hi, 0)])
    spec = Spec(cfg)
    rng = np.random.default_rng(11)
    x = np.concatenate([rng.integers(0, 1 << 16, 3000), [0, 1, 32767, 32768, 65535]])
    x[-200:-5] = rng.integers(0, 1 << 16, 195)
    for i in range(len(rom)):
        m = rom.codes(i)
        fast = evaluate(cfg, rom, i, x).tolist()
        assert fast == evaluate_exact(cfg, rom, i, x.tolist())
        assert fast[-200:] == [spec(int(v), m.a, m.b, m.c, m.cutoff) for v in x[-200:]]
    # one more bit is refused
    with pytest.raises(ConfigError, match="int64"):
        evaluate(cfg.replace(a=Format(True, 21, 12)), rom, 0, x)


def test_numpy_never_wraps_on_wide_output():
    cfg = DatapathConfig(out=UQ(0, 63))
    rom = Rom(cfg, [MaterialCodes("lin", 1, 0, 0, 1 << 12, 0)])
    x = np.array([0, 1 << 14, 1 << 15])
    try:
        fast = evaluate(cfg, rom, 0, x).tolist()
    except ConfigError:
        return  # refusing is fine
    assert fast == evaluate_exact(cfg, rom, 0, x.tolist())


# =============================================================================
# Full scale and cutoff
# =============================================================================

@pytest.mark.parametrize("materials", ["hand", "consistent"])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_full_scale_and_minimal_adjust(name, materials):
    cfg, rom, cubics = setup(name, materials)
    spec = Spec(cfg)
    assert cfg.full_scale == spec.full_scale
    one = cfg.x_sat.one
    assert one == 2 ** cfg.x.frac_bits
    top = np.arange(one, cfg.x.max_code + 1)
    for i in range(len(rom)):
        m = rom.codes(i)
        assert evaluate(cfg, rom, i, top).tolist() == [spec.full_scale] * top.size, m.name
        assert evaluate_exact(cfg, rom, i, one) == spec.full_scale
        assert spec(one, m.a, m.b, m.c, m.cutoff) == spec.full_scale
        assert m.adjust >= 0
        if m.adjust > 0:
            # one ulp less would not reach full scale (so no smaller adjust would)
            assert spec(one, m.a, m.b, m.c - 1, m.cutoff) < spec.full_scale, m.name
        # the adjust is recorded relative to the rounded coefficient
        c0 = spec_round(Fraction(cubics[m.name].c), cfg.c.frac_bits, cfg.coef_rounding.value)
        assert m.c - m.adjust == c0


@pytest.mark.parametrize("name", list(CONFIGS))
def test_cutoff(name):
    cfg, rom, cubics = setup(name)
    one = cfg.x_sat.one
    x = np.arange(cfg.x.max_code + 1)
    for i, cu in enumerate(cubics.values()):
        T = rom.codes(i).cutoff
        t = Fraction(cu.cutoff)
        assert Fraction(T, one) >= t
        assert T == 0 or Fraction(T - 1, one) < t
        y = evaluate(cfg, rom, i, x)
        assert not y[:T].any()
        # from the cutoff code on, the output is the arithmetic result (not forced to 0)
        spec = Spec(cfg)
        m = rom.codes(i)
        for code in range(T, min(T + 3, cfg.x.max_code + 1)):
            assert int(y[code]) == spec(code, m.a, m.b, m.c, m.cutoff) == spec(code, m.a, m.b, m.c, 0)


def test_cutoff_exact_cases():
    # a cutoff exactly on a code is that code; one ulp above is the next code
    cfg = DatapathConfig()
    cfg = cfg.replace(**coefficient_formats([CUBICS["n5"]], 12, cfg.coef_rounding))
    for t, want in ((0.5, 16384), (0.5 + 2 ** -16, 16385), (0.5 - 2 ** -17, 16384), (0.0, 0), (1.0, 32768)):
        cu = hand_cubic(5, 3.992, -4.180, 1.187, t)
        m = build_rom(cfg, [("m", cu)]).codes(0)
        assert m.cutoff == want
        rom = build_rom(cfg, [("m", cu)])
        y = evaluate(cfg, rom, 0, np.arange(1 << 16))
        assert not y[:want].any()
        assert y[32768:].tolist() == [cfg.full_scale] * 32768


# =============================================================================
# The fixed-point unit against the float cubic
# =============================================================================

def step_error(mode, frac_bits, exact):
    """Largest |rounded - exact| of one rounding step, in value units: 0 when
    the step keeps at least its operand's fractional bits; one ulp for floor;
    half an ulp for the two nearest modes."""
    if exact:
        return 0.0
    return 2.0 ** -frac_bits if mode == "floor" else 2.0 ** -(frac_bits + 1)


def error_budget(cfg, m, xs):
    """Bound on |Y / full_scale - cubic.unit(x)| for the material m at the
    saturated input values xs (float array in [0, 1]).

    Derivation (real arithmetic; ea = step_error of the step, and so on):
    1. Coefficients: |A/2^af - a| <= qa (coef_rounding at af bits), the same
       for b; c also carries the adjust: |C/2^cf - c| <= qc + adjust * 2^-cf.
       So the cubic with the ROM's coefficients differs from the float one by
       at most qa x^3 + qb x^2 + (qc + adjust 2^-cf) x.
    2. Datapath, with the ROM's coefficients aq, bq, cq:
       x2 = x^2 + d2, |d2| <= e2;  x3 = x2 x + d3 = x^3 + d2 x + d3;
       PA = aq x3 + da, PB = bq x2 + db, PC = cq x + dc, so
       |s - f_q(x)| <= |aq| (e2 x + e3) + ea + |bq| e2 + eb + ec.
    3. The clamp to [0, 1] is 1-Lipschitz, and the cutoff is the same on both
       sides (x < t  <=>  X < ceil(t 2^xf)), so 1 + 2 bound the clamped sum.
    4. Output: Y0 = round(w 2^of), |Y0/2^of - w| <= eo. For UQ1.f, Y = Y0 and
       full_scale = 2^of. For UQ0.f, Y = min(Y0, 2^of - 1) moves by at most
       2^-of, and Y/(2^of - 1) - Y/2^of = Y/(2^of (2^of - 1)) is in [0, 2^-of):
       together at most eo + 2^-of.
    5. cubic.unit is float64 Horner with |coefficients| up to ~4e5: allow
       16 eps (|a| + |b| + |c|), far above its real rounding error.
    """
    cu = CUBIC_OF[m.name]
    xf, x2f, x3f = cfg.x.frac_bits, cfg.x2.frac_bits, cfg.x3.frac_bits
    af, bf, cf = cfg.a.frac_bits, cfg.b.frac_bits, cfg.c.frac_bits
    cm = cfg.coef_rounding.value
    qa, qb, qc = (step_error(cm, f, False) for f in (af, bf, cf))
    e2 = step_error(cfg.x2.rounding.value, x2f, x2f >= 2 * xf)
    e3 = step_error(cfg.x3.rounding.value, x3f, x3f >= x2f + xf)
    ea = step_error(cfg.pa.rounding.value, cfg.pa.frac_bits, cfg.pa.frac_bits >= af + x3f)
    eb = step_error(cfg.pb.rounding.value, cfg.pb.frac_bits, cfg.pb.frac_bits >= bf + x2f)
    ec = step_error(cfg.pc.rounding.value, cfg.pc.frac_bits, cfg.pc.frac_bits >= cf + xf)
    sf = max(cfg.pa.frac_bits, cfg.pb.frac_bits, cfg.pc.frac_bits)
    of = cfg.out.frac_bits
    eo = step_error(cfg.out_rounding.value, of, of >= sf) + (2.0 ** -of if cfg.out.int_bits == 0 else 0.0)
    aq, bq = abs(m.a) * 2.0 ** -af, abs(m.b) * 2.0 ** -bf
    coef = qa * xs ** 3 + qb * xs ** 2 + (qc + m.adjust * 2.0 ** -cf) * xs
    dp = aq * (e2 * xs + e3) + ea + bq * e2 + eb + ec
    fl = 16 * np.finfo(float).eps * (abs(cu.a) + abs(cu.b) + abs(cu.c)) + 1e-15
    return coef + dp + eo + fl


CUBIC_OF = {**CUBICS, **CONSISTENT}


@pytest.mark.parametrize("materials", ["hand", "consistent"])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_close_to_float_cubic(name, materials):
    cfg, rom, cubics = setup(name, materials)
    x = np.arange(cfg.x.max_code + 1)
    xs_val = np.minimum(x, cfg.x_sat.one) / cfg.x_sat.one
    for i, cu in enumerate(cubics.values()):
        m = rom.codes(i)
        y = evaluate(cfg, rom, i, x) / cfg.full_scale
        err = np.abs(y - cu.unit(x / cfg.x_sat.one))
        budget = error_budget(cfg, m, xs_val)
        worst = int(np.argmax(err - budget))
        assert (err <= budget).all(), (m.name, worst, err[worst], budget[worst])


def test_budget_is_tight_enough_to_matter():
    # The budget must be able to fail: for the consistent cubics in the default
    # configuration it is well under 1e-3 everywhere, so a one-ulp slip in a
    # coefficient or a lost rounding bit in a product would exceed it.
    cfg, rom, _ = setup("default", "consistent")
    xs = np.linspace(0, 1, 1001)
    for i in range(len(rom)):
        assert error_budget(cfg, rom.codes(i), xs).max() < 1e-3
    # a wrong coefficient (b one whole unit off) is caught
    m = rom.codes(2)
    bad = Rom(cfg, [MaterialCodes(m.name, m.n, m.a, m.b + (1 << cfg.b.frac_bits), m.c, m.cutoff, m.adjust)])
    x = np.arange(1 << 16)
    y = evaluate(cfg, bad, 0, x) / cfg.full_scale
    err = np.abs(y - CONSISTENT[m.name].unit(x / 32768))
    assert (err > error_budget(cfg, m, np.minimum(x, 32768) / 32768)).any()


# =============================================================================
# ROM words and dump
# =============================================================================

def unpack(rom, word):
    out = {}
    for name, (lsb, width) in rom.field_slices().items():
        raw = (word >> lsb) & ((1 << width) - 1)
        if name in "abc" and raw >> (width - 1):
            raw -= 1 << width
        out[name] = raw
    return out


@pytest.mark.parametrize("name", list(CONFIGS))
def test_rom_words_round_trip(name):
    cfg, rom, _ = setup(name)
    fields = rom.field_slices()
    # layout from the doc: A, B, C, then T in xf + 1 bits, LSB first, contiguous
    assert list(fields) == ["a", "b", "c", "cutoff"]
    widths = [cfg.a.width, cfg.b.width, cfg.c.width, cfg.x.frac_bits + 1]
    assert [w for _, w in fields.values()] == widths
    assert [lsb for lsb, _ in fields.values()] == [0, widths[0], widths[0] + widths[1], sum(widths[:3])]
    assert rom.word_width == sum(widths)
    words = rom.words()
    assert len(words) == len(rom)
    assert any(rom.codes(i).b < 0 for i in range(len(rom)))  # negative coefficients are in there
    for i, w in enumerate(words):
        assert 0 <= w < 1 << rom.word_width
        m = rom.codes(i)
        assert unpack(rom, w) == {"a": m.a, "b": m.b, "c": m.c, "cutoff": m.cutoff}


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_rom_words_round_trip_any_codes(data):
    i = data.draw(st.integers(1, 24))
    cfg = DatapathConfig(x=data.draw(st.sampled_from([UQ(1, 15), UQ(2, 14), UQ(1, 8)])),
                         a=Format(True, i, 12), b=Format(True, data.draw(st.integers(1, 24)), 8),
                         c=Format(True, data.draw(st.integers(1, 24)), 16))
    mats = []
    for k in range(data.draw(st.integers(1, 6))):
        codes = [data.draw(st.integers(getattr(cfg, n).min_code, getattr(cfg, n).max_code)) for n in "abc"]
        cutoff = data.draw(st.integers(0, cfg.x_sat.one))
        mats.append(MaterialCodes(f"m{k}", 1.0, *codes, cutoff))
    rom = Rom(cfg, mats)
    for m, w in zip(mats, rom.words()):
        assert unpack(rom, w) == {"a": m.a, "b": m.b, "c": m.c, "cutoff": m.cutoff}
    assert rom.bits == (0 if len(mats) == 1 else len(mats) * rom.word_width)


def test_rom_rejects_codes_that_do_not_fit():
    cfg = DatapathConfig()
    with pytest.raises(ConfigError, match="coefficient b"):
        Rom(cfg, [MaterialCodes("m", 1, 0, cfg.b.max_code + 1, 0, 0)])
    with pytest.raises(ConfigError, match="cutoff"):
        Rom(cfg, [MaterialCodes("m", 1, 0, 0, 0, cfg.x_sat.one + 1)])
    with pytest.raises(ConfigError):
        Rom(cfg, [])


@pytest.mark.parametrize("name", list(CONFIGS))
def test_rom_dump(name):
    cfg, rom, _ = setup(name)
    lines = rom.dump().splitlines()
    body = lines[1:]
    assert len(body) == len(rom)
    for i, (line, w) in enumerate(zip(body, rom.words())):
        m = rom.codes(i)
        tokens = line.split()
        assert int(tokens[0]) == i and int(tokens[1], 16) == w and tokens[2] == m.name
        for field in (f"a={m.a}", f"b={m.b}", f"c={m.c}", f"cutoff={m.cutoff}"):
            assert field in tokens, (field, line)
        if m.adjust:
            assert "adjust" in line and f"{m.adjust:+d}" in line
        else:
            assert "adjust" not in line


def test_rom_dump_shows_adjust():
    # floor everywhere loses value on the way, so c had to be raised
    _, rom, _ = setup("floor_uq1")
    adjusted = [m for m in rom.materials if m.adjust]
    assert adjusted
    text = rom.dump()
    for m in adjusted:
        line = next(ln for ln in text.splitlines() if f" {m.name} " in ln)
        assert f"{m.adjust:+d}" in line


def test_quantize_refuses_a_cubic_far_from_f1_eq_1():
    # a + b + c = 0 for the 4-digit n = 1000 coefficients: full scale would
    # need c raised by a whole 1.0; quantize() refuses, naming the material.
    # (docs/fixed-point.md only says "C is raised by one ulp at a time until
    # it is"; the cap is a code policy the doc does not state.)
    cfg = DatapathConfig()
    cfg = cfg.replace(**coefficient_formats([ORIGINAL_N1000], 12, cfg.coef_rounding))
    with pytest.raises(ConfigError, match="n1000"):
        build_rom(cfg, [("n1000", ORIGINAL_N1000)])


def test_quantize_adjust_cap_counts_every_product():
    # n = 45 sums to exactly 1; with pa and pb at 6 floor bits the sum at x = 1.0
    # loses up to 2 * 2^-6, which the spec makes up by raising c (it fits).
    cu = CUBICS["n45"]
    cfg = DatapathConfig(pa=Step(6, "floor"), pb=Step(6, "floor"))
    cfg = cfg.replace(**coefficient_formats([cu], 12, cfg.coef_rounding))
    want = Spec(cfg).codes(cu)
    m = build_rom(cfg, [("n45", cu)]).codes(0)
    assert (m.a, m.b, m.c, m.cutoff, m.adjust) == want


# ---------------------------------------------------------------- output_codes: the one dispatch
def _two_material_unit(x2_frac, out_bits=16, input_bits=12):
    from cubispec.model.fit import fit
    cubics = [("a", fit(45)), ("b", fit(1000))]
    base = DatapathConfig(x=Format(False, 1, input_bits - 1), x2=Step(x2_frac), x3=Step(x2_frac),
                          out=Format(False, 0, out_bits))
    cfg = base.replace(**coefficient_formats([c for _, c in cubics], 14, base.coef_rounding))
    return cfg, build_rom(cfg, cubics)


@pytest.mark.parametrize("x2_frac, out_bits", [(24, 16), (40, 16), (70, 16), (40, 70)])
def test_output_codes_is_the_exact_path_everywhere(x2_frac, out_bits):
    from cubispec.model.golden import numpy_refusal, output_codes
    cfg, rom = _two_material_unit(x2_frac, out_bits)
    codes = np.arange(cfg.x.max_code + 1, dtype=np.int64)
    mats = np.arange(codes.size) % 2
    got = output_codes(cfg, rom, mats, codes)
    want = evaluate_exact(cfg, rom, mats.tolist(), codes.tolist())
    assert [int(v) for v in got] == want                     # below the cutoff too
    # x2_frac = 40: a * x3 needs 64 bits, held in halves; 70: x2 * x needs 83
    assert (numpy_refusal(cfg) is None) == (x2_frac <= 40 and out_bits <= 63)
    assert got.dtype == (object if out_bits > 63 else np.int64)
    assert any(want) and not all(want)
