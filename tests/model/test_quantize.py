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
