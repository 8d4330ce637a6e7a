"""Property tests of ``model/fixedpoint.py`` against exact rationals.

Every rounding result is checked by the *defining inequality* of its mode,
reasoned on :class:`fractions.Fraction` (``k <= q < k + 1`` for floor, and so
on), never by calling the code under test or a rounding helper that shares its
logic. Formats are checked against brute-force enumeration of bit patterns.
"""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from cubispec.model.errors import ConfigError
from cubispec.model.fixedpoint import (WIDE_PRODUCT_BITS, Format, Overflow, Rounding, div_round, mul_round,
                                       rescale, round_fraction, shift_round)

MODES = list(Rounding)
HALF = Fraction(1, 2)


# -- the definitions, as predicates on (exact value, claimed integer) ----------

def is_rounded(q, k, mode):
    """True when the integer ``k`` is ``q`` rounded by ``mode`` (docs/fixed-point.md).

    floor:     k <= q < k + 1
    half_up:   k - 1/2 <= q < k + 1/2     (i.e. floor(q + 1/2); ties go up)
    half_even: |q - k| <= 1/2, and on an exact tie k is even
    Each characterises exactly one integer.
    """
    q = Fraction(q)
    if not isinstance(k, int) or isinstance(k, bool):
        return False
    if mode is Rounding.FLOOR:
        return k <= q < k + 1
    if mode is Rounding.HALF_UP:
        return k - HALF <= q < k + HALF
    if mode is Rounding.HALF_EVEN:
        d = abs(q - k)
        return d < HALF or (d == HALF and k % 2 == 0)
    raise AssertionError(mode)


def as_py_int(v):
    """A Python int from an int or a numpy integer scalar (rejecting anything else)."""
    assert isinstance(v, (int, np.integer)) and not isinstance(v, bool), type(v)
    return int(v)


modes = st.sampled_from(MODES)
# Rationals with power-of-two denominators (what the datapath meets) and others.
dyadic = st.builds(lambda n, s: Fraction(n, 1 << s), st.integers(-2**70, 2**70), st.integers(0, 70))
ties = st.builds(lambda m: Fraction(2 * m + 1, 2), st.integers(-2**40, 2**40))
rationals = st.one_of(dyadic, ties, st.fractions(), st.integers(-2**80, 2**80).map(Fraction))


# -- Rounding -------------------------------------------------------------------

def test_rounding_parse():
    for m in Rounding:
        assert Rounding.parse(m) is m
        assert Rounding.parse(m.value) is m
    assert [m.value for m in Rounding] == ["floor", "half_up", "half_even"]
    for bad in ("nearest", "FLOOR", "", None, 3):
        with pytest.raises(ConfigError, match="rounding"):
            Rounding.parse(bad)


def test_is_rounded_self_check():
    # The predicate itself must be able to reject: a wrong neighbour fails it.
    assert is_rounded(Fraction(5, 2), 2, Rounding.HALF_EVEN) and not is_rounded(Fraction(5, 2), 3, Rounding.HALF_EVEN)
    assert is_rounded(Fraction(5, 2), 3, Rounding.HALF_UP) and not is_rounded(Fraction(5, 2), 2, Rounding.HALF_UP)
    assert is_rounded(Fraction(-5, 2), -2, Rounding.HALF_UP) and not is_rounded(Fraction(-5, 2), -3, Rounding.HALF_UP)
    assert is_rounded(Fraction(-1, 3), -1, Rounding.FLOOR) and not is_rounded(Fraction(-1, 3), 0, Rounding.FLOOR)


# -- round_fraction: the definition -----------------------------------------------

@given(rationals, modes)
@example(Fraction(-5, 2), Rounding.HALF_UP)
@example(Fraction(-3, 2), Rounding.HALF_EVEN)
@example(Fraction(-1, 2), Rounding.FLOOR)
def test_round_fraction_definition(q, mode):
    k = round_fraction(q, mode)
    assert is_rounded(q, k, mode), (q, k, mode)


@given(st.integers(-2**40, 2**40))
def test_round_fraction_ties(m):
    # m + 1/2 exactly: half_up -> m + 1 (also for negative m), half_even -> the even one, floor -> m
    q = m + HALF
    assert round_fraction(q, Rounding.HALF_UP) == m + 1
    assert round_fraction(q, Rounding.FLOOR) == m
    assert round_fraction(q, Rounding.HALF_EVEN) == (m if m % 2 == 0 else m + 1)


def test_round_fraction_accepts_strings_and_rejects_bad_modes():
    assert round_fraction(Fraction(7, 2), "half_even") == 4
    with pytest.raises(ConfigError, match="rounding"):
        round_fraction(Fraction(1, 2), "truncate")


# -- div_round and rescale: the exact-integer path ----------------------------

@given(st.integers(-2**100, 2**100), st.integers(1, 2**70), modes)
@example(-5, 2, Rounding.HALF_UP)
@example(-5, 2, Rounding.HALF_EVEN)
@example(-7, 2, Rounding.HALF_EVEN)
@example(-1, 3, Rounding.FLOOR)
def test_div_round(num, den, mode):
    k = div_round(num, den, mode)
    assert is_rounded(Fraction(num, den), as_py_int(k), mode)


@given(st.integers(-2**20, 2**20), st.integers(1, 64), modes)
def test_div_round_ties(m, half_den, mode):
    den = 2 * half_den
    num = m * den + half_den  # exactly m + 1/2
    assert is_rounded(Fraction(num, den), as_py_int(div_round(num, den, mode)), mode)


@given(st.integers(-2**90, 2**90), st.integers(0, 80), st.integers(0, 80), modes)
@example(-3, 1, 0, Rounding.HALF_UP)      # -1.5 -> -1
@example(-3, 1, 0, Rounding.HALF_EVEN)    # -1.5 -> -2
@example(-1, 1, 0, Rounding.HALF_EVEN)    # -0.5 -> 0
@example(5, 3, 3, Rounding.FLOOR)         # same frac bits
def test_rescale(code, from_frac, to_frac, mode):
    k = as_py_int(rescale(code, from_frac, to_frac, mode))
    target = Fraction(code, 1 << from_frac) * (1 << to_frac)
    if to_frac >= from_frac:
        assert k == target  # more fractional bits: exact
    assert is_rounded(target, k, mode)


# -- shift_round on Python ints ---------------------------------------------------

@given(st.integers(-2**100, 2**100), st.integers(-40, 100), modes)
@example(-3, 1, Rounding.HALF_UP)
@example(-3, 1, Rounding.HALF_EVEN)
@example(-1, 1, Rounding.HALF_EVEN)
@example(-1, 1, Rounding.HALF_UP)
@example(-(1 << 62), 62, Rounding.HALF_EVEN)
@example(7, 0, Rounding.FLOOR)
@example(-7, -3, Rounding.HALF_UP)
def test_shift_round_int(v, s, mode):
    k = shift_round(v, s, mode)
    assert isinstance(k, int)
    q = Fraction(v) / Fraction(2) ** s
    if s <= 0:
        assert k == q == v * 2 ** -s  # exact left shift
    assert is_rounded(q, k, mode)


@given(st.integers(-2**30, 2**30), st.integers(1, 40), modes)
def test_shift_round_int_ties(m, s, mode):
    v = (2 * m + 1) << (s - 1)  # v / 2^s = m + 1/2
    assert is_rounded(Fraction(v, 1 << s), shift_round(v, s, mode), mode)


# -- shift_round on numpy int64 arrays ----------------------------------------

def _check_array(values, s, mode):
    arr = np.array(values, dtype=np.int64)
    out = shift_round(arr, s, mode)
    assert isinstance(out, np.ndarray) and out.dtype == np.int64 and out.shape == arr.shape
    for v, k in zip(values, out.tolist()):
        q = Fraction(v) / Fraction(2) ** s
        assert is_rounded(q, k, mode), (v, s, mode, k)


# The documented contract: v and v + 2^(s-1) fit int64.
int64_values = st.lists(st.integers(-2**62, 2**62 - 1), min_size=1, max_size=40)


@given(int64_values, st.integers(0, 62), modes)
@example([-3, -1, 1, 3, -2, 2, 0], 1, Rounding.HALF_EVEN)
@example([-3, -1, 1, 3, -2, 2, 0], 1, Rounding.HALF_UP)
@example([-(2**62), 2**62 - 1, -1, 0], 62, Rounding.HALF_EVEN)
@example([-(2**62), 2**62 - 1, -1, 0], 62, Rounding.HALF_UP)
@example([-(2**62), 2**62 - 1, -1, 0], 62, Rounding.FLOOR)
@example([-5, 5, 123456789], 0, Rounding.HALF_EVEN)
def test_shift_round_numpy(values, s, mode):
    _check_array(values, s, mode)


@given(st.lists(st.integers(-2**20, 2**20), min_size=1, max_size=40), st.integers(1, 40), modes)
def test_shift_round_numpy_ties(ms, s, mode):
    # every element an exact tie m + 1/2 (the case half_even and half_up differ on)
    _check_array([(2 * m + 1) << (s - 1) for m in ms], s, mode)


@given(st.lists(st.integers(-2**40, 2**40), min_size=1, max_size=40), st.integers(-20, 0), modes)
def test_shift_round_numpy_left(values, s, mode):
    # s <= 0 is an exact left shift
    out = shift_round(np.array(values, dtype=np.int64), s, mode)
    assert out.dtype == np.int64
    assert out.tolist() == [v * 2 ** -s for v in values]


@given(int64_values, st.integers(0, 62), modes)
def test_shift_round_numpy_matches_int(values, s, mode):
    arr = shift_round(np.array(values, dtype=np.int64), s, mode).tolist()
    assert arr == [shift_round(v, s, mode) for v in values]


# -- mul_round: products wider than int64, in two halves --------------------------

@st.composite
def wide_products(draw):
    """``(u, v, widths, s)``: int64 operand arrays below ``2**widths`` whose
    product has 64 .. WIDE_PRODUCT_BITS bits, and a shift that keeps the
    result below 2^61 and drops fewer bits than the product has; a third of the pairs are exact ties ``(2m + 1)
    2^(s-1)`` (then ``v`` is a power of two times an odd number)."""
    bits = draw(st.integers(64, WIDE_PRODUCT_BITS))
    wu = draw(st.integers(max(2, bits - 60), bits // 2))
    wv = bits - wu
    s = draw(st.integers(bits - 61, bits - 1))
    n = draw(st.integers(1, 30))
    u = draw(st.lists(st.integers(-(1 << wu) + 1, (1 << wu) - 1), min_size=n, max_size=n))
    v = draw(st.lists(st.integers(-(1 << wv) + 1, (1 << wv) - 1), min_size=n, max_size=n))
    for i in range(0, n, 3):
        # u v = (2m + 1) 2^(s-1): u odd, v = odd 2^(s-1), where that fits
        if 1 <= s - 1 < wv:
            u[i] = draw(st.integers(-(1 << wu - 1), (1 << wu - 1) - 1)) * 2 + 1
            v[i] = draw(st.sampled_from([1, -1, 3, -3])) << (s - 1)
    return u, v, (wu, wv), s


@settings(max_examples=300, deadline=None)
@given(wide_products(), modes)
@example(([(1 << 20) - 1, -(1 << 20) + 1, 1, -1], [(1 << 60) - 1] * 4, (20, 60), 60), Rounding.HALF_EVEN)
def test_mul_round_wide(case, mode):
    u, v, widths, s = case
    ua, va = np.array(u, dtype=np.int64), np.array(v, dtype=np.int64)
    for got in (mul_round(ua, va, widths, s, mode), mul_round(va, ua, widths[::-1], s, mode)):
        assert got.dtype == np.int64
        for a, b, k in zip(u, v, got.tolist()):
            assert is_rounded(Fraction(a * b, 1 << s), k, mode), (a, b, s, k)


@given(st.lists(st.integers(-2**30, 2**30), min_size=1, max_size=20), st.integers(0, 40), modes)
def test_mul_round_narrow_and_exact(values, s, mode):
    # up to 63 bits one int64 product; object arrays and ints stay exact
    arr = np.array(values, dtype=np.int64)
    want = [shift_round(a * a, s, mode) for a in values]
    assert mul_round(arr, arr, (31, 31), s, mode).tolist() == want
    obj = np.array(values, dtype=object) << 40
    assert mul_round(obj, obj, (71, 71), s + 80, mode).tolist() == want
    assert mul_round(values[0] << 40, values[0] << 40, (71, 71), s + 80, mode) == want[0]


def test_mul_round_refuses_what_int64_cannot_hold():
    one = np.ones(3, dtype=np.int64)
    with pytest.raises(ValueError, match="outside int64"):
        mul_round(one, one, (20, WIDE_PRODUCT_BITS - 19), 40, Rounding.FLOOR)   # 83 bits
    with pytest.raises(ValueError, match="outside int64"):
        mul_round(one, one, (20, 60), 17, Rounding.FLOOR)                        # a 63-bit result


# -- Format -------------------------------------------------------------------

@st.composite
def any_format(draw, max_bits=40):
    signed = draw(st.booleans())
    int_bits = draw(st.integers(0, max_bits))
    frac_bits = draw(st.integers(0, max_bits))
    assume(int_bits + frac_bits >= (2 if signed else 1))
    return Format(signed, int_bits, frac_bits)


def test_repr_examples():
    assert repr(Format(False, 1, 15)) == "UQ1.15"
    assert repr(Format(True, 10, 18)) == "SQ10.18"
    assert str(Format(False, 0, 16)) == "UQ0.16"
    assert Format.parse("SQ10.18") == Format(True, 10, 18)
    assert Format.parse("UQ1.15") == Format(False, 1, 15)


@given(any_format())
def test_repr_and_parse_round_trip(fmt):
    text = repr(fmt)
    assert text == ("SQ" if fmt.signed else "UQ") + f"{fmt.int_bits}.{fmt.frac_bits}"
    back = Format.parse(text)
    assert back == fmt and hash(back) == hash(fmt)
    assert Format.parse(back) == fmt  # a Format's str parses too


@settings(deadline=None)
@given(any_format(max_bits=5))
def test_codes_by_enumeration(fmt):
    # Enumerate every bit pattern of the width and read it as the format says.
    w = fmt.int_bits + fmt.frac_bits
    assert fmt.width == w
    if fmt.signed:
        codes = [p - (1 << w) if p >> (w - 1) else p for p in range(1 << w)]
    else:
        codes = list(range(1 << w))
    codes = set(codes)
    assert fmt.min_code == min(codes)
    assert fmt.max_code == max(codes)
    for k in range(min(codes) - 3, max(codes) + 4):
        assert fmt.fits(k) == (k in codes)
    assert fmt.one * Fraction(1, 2 ** fmt.frac_bits) == 1
    # value range in the doc: SQi.f covers [-2^(i-1), 2^(i-1)); UQi.f [0, 2^i)
    lo = -Fraction(2) ** (fmt.int_bits - 1) if fmt.signed else Fraction(0)
    hi = Fraction(2) ** (fmt.int_bits - (1 if fmt.signed else 0))
    assert fmt.value(fmt.min_code) == lo
    assert fmt.value(fmt.max_code) == hi - Fraction(1, 2 ** fmt.frac_bits)


def test_doc_examples():
    fmt = Format.parse("UQ1.15")
    assert fmt.width == 16 and fmt.one == 32768 and fmt.fits(32768)
    fmt = Format.parse("SQ10.12")
    assert fmt.width == 22
    assert fmt.value(fmt.min_code) == -512 and fmt.value(fmt.max_code) < 512
    assert fmt.value(fmt.max_code) + Fraction(1, 4096) == 512


@given(any_format(), st.integers(-2**90, 2**90))
def test_value(fmt, code):
    v = fmt.value(code)
    assert isinstance(v, Fraction)
    assert v * 2 ** fmt.frac_bits == code


def reference_round(q, mode):
    """The unique integer satisfying ``is_rounded``: it is floor(q) or floor(q) + 1,
    with floor taken by Python's integer division of numerator by denominator."""
    fl = q.numerator // q.denominator
    found = [k for k in (fl, fl + 1) if is_rounded(q, k, mode)]
    assert len(found) == 1, (q, mode, found)
    return found[0]


@given(any_format(max_bits=24), st.one_of(rationals, st.floats(-2**30, 2**30, allow_nan=False)), modes)
@example(Format(True, 4, 4), Fraction(-8), Rounding.FLOOR)                 # min code exactly
@example(Format(True, 4, 4), Fraction(8) - Fraction(1, 32), Rounding.HALF_UP)   # rounds up out of range
@example(Format(True, 4, 4), Fraction(8) - Fraction(1, 32), Rounding.FLOOR)     # stays in range
@example(Format(False, 1, 3), Fraction(-1, 16), Rounding.HALF_UP)         # -0.5 ulp -> 0
@example(Format(False, 1, 3), Fraction(-1, 16), Rounding.FLOOR)           # -> -1: below UQ
def test_quantize(fmt, value, mode):
    q = Fraction(value) * 2 ** fmt.frac_bits
    k = reference_round(q, mode)
    lo, hi = fmt.min_code, fmt.max_code
    assert fmt.quantize(value, mode, Overflow.SATURATE) == min(max(k, lo), hi)
    if lo <= k <= hi:
        got = fmt.quantize(value, mode, Overflow.ERROR, what="thing")
        assert isinstance(got, int) and got == k
    else:
        with pytest.raises(ConfigError) as e:
            fmt.quantize(value, mode, Overflow.ERROR, what="thing")
        assert "thing" in str(e.value) and repr(fmt) in str(e.value)
    # the mode given as its string
    assert fmt.quantize(value, mode.value, Overflow.SATURATE) == min(max(k, lo), hi)


@given(any_format(max_bits=12), st.integers(-2**14, 2**14), modes)
def test_quantize_exact_codes(fmt, code, mode):
    # a value that is exactly a code quantizes to that code in every mode,
    # and saturates to the nearer end when it is out of range
    v = Fraction(code, 2 ** fmt.frac_bits)
    expect_sat = min(max(code, fmt.min_code), fmt.max_code)
    assert fmt.quantize(v, mode, Overflow.SATURATE) == expect_sat
    if fmt.fits(code):
        assert fmt.quantize(v, mode, Overflow.ERROR) == code
    else:
        with pytest.raises(ConfigError):
            fmt.quantize(v, mode, Overflow.ERROR)


def test_quantize_default_is_half_even_and_error():
    fmt = Format(True, 4, 1)
    assert fmt.quantize(Fraction(1, 4)) == 0       # 0.5 ulp -> even 0
    assert fmt.quantize(Fraction(3, 4)) == 2       # 1.5 ulp -> even 2
    assert fmt.quantize(Fraction(-3, 4)) == -2
    with pytest.raises(ConfigError):
        fmt.quantize(8)                            # SQ4.1 holds [-8, 8)
    assert fmt.quantize(-8) == fmt.min_code == -16


@pytest.mark.parametrize("args, word", [
    ((True, -1, 4), "int_bits"),
    ((True, 1.5, 4), "int_bits"),
    ((True, True, 4), "int_bits"),
    ((True, "3", 4), "int_bits"),
    ((True, 4, -1), "frac_bits"),
    ((True, 4, 2.0), "frac_bits"),
    ((False, 4, None), "frac_bits"),
    ((False, 0, 0), "value bits"),
    ((True, 1, 0), "value bits"),
    ((True, 0, 1), "value bits"),
])
def test_format_bad_arguments(args, word):
    with pytest.raises(ConfigError, match=word):
        Format(*args)


@pytest.mark.parametrize("text", ["Q1.15", "UQ1", "uq1.15", "SQ-1.4", "UQ1.15 ", "UQ1.1.5", "", "SQ.5", None, 16])
def test_parse_bad(text):
    with pytest.raises(ConfigError, match="format"):
        Format.parse(text)


def test_quantize_bad_rounding():
    with pytest.raises(ConfigError, match="rounding"):
        Format(True, 4, 4).quantize(0.5, "nearest")


def test_quantize_error_names_what():
    with pytest.raises(ConfigError, match=r"coefficient b .*SQ4\.4"):
        Format(True, 4, 4).quantize(100, what="coefficient b")


def test_format_frozen_hashable():
    f = Format(True, 10, 18)
    with pytest.raises(AttributeError):
        f.int_bits = 3
    assert {f: 1}[Format.parse("SQ10.18")] == 1


# -- argument checks -------------------------------------------------------

def test_quantize_overflow_string_or_bad():
    fmt = Format(True, 4, 4)
    with pytest.raises(ConfigError, match="overflow"):
        fmt.quantize(0.5, overflow="bogus")
    assert fmt.quantize(100, overflow="saturate") == fmt.max_code


def test_format_bad_signed():
    with pytest.raises(ConfigError, match="signed"):
        Format("yes", 1, 3)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")])
def test_quantize_non_finite(value):
    with pytest.raises(ConfigError, match="coefficient a"):
        Format(True, 4, 4).quantize(value, what="coefficient a")
