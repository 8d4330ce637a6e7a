"""Quantization rules (model/quantize.py) against brute force and exact rationals."""

from fractions import Fraction

import pytest

from cubispec.model.errors import ConfigError
from cubispec.model.fit import fit
from cubispec.model.fixedpoint import Format
from cubispec.model.quantize import cutoff_code, shift_for_cutoff, shifted_basis, shifted_coefficients


@pytest.mark.parametrize("frac", [4, 9, 15])
def test_shift_for_cutoff_is_the_largest_k(frac):
    one = 1 << frac
    for cutoff in range(0, one + 1, max(1, one // 97)):
        k = shift_for_cutoff(cutoff, frac)
        ok = [j for j in range(frac + 1) if (one - cutoff) * 2 ** j <= one]
        assert k == max(ok), (cutoff, k)
    with pytest.raises(ConfigError, match="cutoff code must be in 0 .. 16"):
        shift_for_cutoff(17, 4)


def test_cutoff_code_is_the_first_code_at_or_above_the_cutoff():
    x = Format(False, 1, 15)
    for n in (5, 45, 1000):
        cu = fit(n)
        code = cutoff_code(cu, x)
        assert Fraction(code, 1 << 15) >= Fraction(cu.cutoff) > Fraction(code - 1, 1 << 15)


@pytest.mark.parametrize("k", [0, 3, 7])
def test_shifted_coefficients_expand_back_exactly(k):
    a, b, c = Fraction(364, 1), Fraction(-690, 1), Fraction(327, 1)
    q1, q2, q3 = shifted_coefficients(a, b, c, k)
    for x in (Fraction(0), Fraction(1, 3), Fraction(9, 10), Fraction(1)):
        z = (1 - x) * 2 ** k
        assert (a + b + c) + q1 * z + q2 * z ** 2 + q3 * z ** 3 == a * x ** 3 + b * x ** 2 + c * x


def test_shifted_basis_uses_the_cutoff_codes_k():
    x = Format(False, 1, 15)
    cu = fit(1000)
    sb = shifted_basis(cu, x)
    assert sb["cutoff"] == cutoff_code(cu, x) and sb["shift"] == shift_for_cutoff(sb["cutoff"], 15)
    assert (sb["q1"], sb["q2"], sb["q3"]) == shifted_coefficients(cu.a, cu.b, cu.c, sb["shift"])


def _linear_adjust(cfg, cubic):
    """The fewest ulps added to c that make x = 1.0 give full scale, by trying
    every one (the definition quantize's bisection must meet), or None."""
    from cubispec.model.golden import evaluate_exact
    from cubispec.model.rom import MaterialCodes, Rom
    from cubispec.model.structures.base import MAX_ADJUST, coefficient_codes
    codes = coefficient_codes({n: getattr(cubic, n) for n in "abc"}, cfg, "m")
    cutoff = cutoff_code(cubic, cfg.x)
    steps = (cfg.pa.frac_bits, cfg.pb.frac_bits, cfg.pc.frac_bits, cfg.out.frac_bits)
    for adjust in range(MAX_ADJUST << (cfg.c.frac_bits - min(cfg.c.frac_bits, *steps))):
        if not cfg.c.fits(codes["c"] + adjust):
            return None
        m = MaterialCodes("m", cubic.n, codes["a"], codes["b"], codes["c"] + adjust, cutoff, adjust)
        if evaluate_exact(cfg, Rom(cfg, [m]), 0, cfg.x_sat.one) == cfg.full_scale:
            return adjust
    return None


@pytest.mark.parametrize("n,product_frac,coef_frac,rounding,out_bits,nonzero", [
    (5, 4, 14, "floor", 8, True), (45, 8, 10, "floor", 12, True), (200, 8, 14, "floor", 12, True),
    (200, 4, 6, "floor", 8, True), (45, 20, 12, "half_up", 16, False), (200, 0, 12, "half_up", 6, False),
    (5, 2, 12, "floor", 8, None)])
def test_full_scale_adjust_is_the_fewest_ulps(n, product_frac, coef_frac, rounding, out_bits, nonzero):
    """The adjust of c that makes x = 1.0 give full scale is the smallest
    one, as a scan of every candidate finds, also where a product keeps so
    few bits that there are thousands of candidates (the width search probes
    such widths; a scan there took hours at coef_frac = 40)."""
    from cubispec.model.datapath import DatapathConfig, Step
    from cubispec.model.fixedpoint import Rounding
    from cubispec.model.quantize import coefficient_formats, quantize
    cubic = fit(n)
    r = Rounding.parse(rounding)
    cfg = DatapathConfig(x=Format(False, 1, 11), pa=Step(product_frac, r), pb=Step(product_frac, r),
                         pc=Step(product_frac, r), out=Format(False, 0, out_bits), out_rounding=r)
    cfg = cfg.replace(**coefficient_formats([cubic], coef_frac, cfg.coef_rounding))
    expected = _linear_adjust(cfg, cubic)
    if nonzero is not None:
        assert (expected not in (0, None)) == nonzero, expected
    if expected is None:
        with pytest.raises(ConfigError, match="does not give full scale"):
            quantize(cubic, cfg, "m")
    else:
        assert quantize(cubic, cfg, "m").adjust == expected


def test_full_scale_adjust_with_a_product_of_no_fraction_bits():
    """coef_frac = 40 and products kept to 0 fraction bits: 2^40 candidate
    adjusts; the bisection settles it (full scale reached or refused)."""
    from cubispec.model.datapath import DatapathConfig, Step
    from cubispec.model.golden import evaluate_exact
    from cubispec.model.quantize import coefficient_formats, quantize
    from cubispec.model.rom import Rom
    cubic = fit(45)
    cfg = DatapathConfig(x=Format(False, 1, 11), pa=Step(0), pb=Step(0), pc=Step(0), out=Format(False, 0, 10))
    cfg = cfg.replace(**coefficient_formats([cubic], 40, cfg.coef_rounding))
    try:
        m = quantize(cubic, cfg, "m")
    except ConfigError as e:
        assert "does not give full scale" in str(e)
    else:
        assert evaluate_exact(cfg, Rom(cfg, [m]), 0, cfg.x_sat.one) == cfg.full_scale
        if m.adjust:
            smaller = m.__class__(m.name, m.n, m.a, m.b, m.c - 1, m.cutoff, m.adjust - 1)
            assert evaluate_exact(cfg, Rom(cfg, [smaller]), 0, cfg.x_sat.one) != cfg.full_scale
