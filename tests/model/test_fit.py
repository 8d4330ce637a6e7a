"""Fitting: closed forms against mpmath, the SUMMARY's reference numbers, limits."""

import math
import re
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cubispec.model.fit as fitmod
from cubispec.model.cubic import Cubic
from cubispec.model.errors import ConfigError
from cubispec.model.fit import (DEFAULT_G, DEFAULT_Q, VARIANTS, fit, fit_interp, fit_minimax,
                                fit_minzero, fit_tuned, zone_bounds)
from cubispec.model.metrics import artifacts, compare, dense_grid, zone_errors

DOC = Path(__file__).resolve().parents[2] / "docs" / "fitting.md"


@lru_cache(maxsize=None)
def cached_fit(n, variant="interp", **kw):
    if variant == "minimax":
        return fit_minimax(n, **kw)
    return fit(n, variant, **kw)


def whole(cubic):
    """Whole-range max abs error of the unit over [0, 1] on the dense grid."""
    x = dense_grid(cubic.n, cubic.l, cubic.cutoff)
    return zone_errors(x, cubic.unit(x), cubic.n, cubic.r, cubic.l).total_abs


def mp_interp(n, q=DEFAULT_Q, g=DEFAULT_G, dps=50):
    """Variant 1 by a 3x3 solve in mpmath at ``dps`` digits."""
    with mp.workdps(dps):
        n, q, g = mp.mpf(n), mp.mpf(q), mp.mpf(g)
        r, l = q ** (1 / n), g ** (1 / n)
        M = mp.matrix([[1, 1, 1], [r ** 3, r ** 2, r], [l ** 3, l ** 2, l]])
        sol = mp.lu_solve(M, mp.matrix([1, q, g]))
        return [sol[i] for i in range(3)], M


def mp_minzero(n, q=DEFAULT_Q, dps=50):
    """Variant 2 in mpmath, from the equations (not from the closed form for m).

    f = a x (x - m)^2, f(1) = 1, f(r) = Q  <=>  r (r - m)^2 = Q (1 - m)^2: a quadratic
    in m whose smaller root is the one below r.
    """
    with mp.workdps(dps):
        n, q = mp.mpf(n), mp.mpf(q)
        r = q ** (1 / n)
        A, B, C = r - q, -2 * (r * r - q), r ** 3 - q
        disc = mp.sqrt(B * B - 4 * A * C)
        m = min((-B - disc) / (2 * A), (-B + disc) / (2 * A))
        a = 1 / (1 - m) ** 2
        return m, (a, -2 * a * m, a * m * m), r


def rel(ours, ref):
    return abs(mp.mpf(ours) - ref) / abs(ref)


# ---------------------------------------------------------------- interp

@pytest.mark.parametrize("n", [1, 2, 3.7, 45, 1000, 1e4, 1e5])
def test_interp_matches_mpmath(n):
    ours = fit(n, "interp")
    ref, _ = mp_interp(n)
    for got, want in zip((ours.a, ours.b, ours.c), ref):
        if abs(want) < 1e-30:       # the exact cubics' zero coefficients
            assert abs(got) <= 1e-12
        else:
            assert rel(got, want) <= 1e-9


def test_interp_reference_n45():
    c = fit(45)
    assert (round(c.a, 1), round(c.b, 1), round(c.c, 1)) == (364.0, -690.3, 327.2)
    assert c.cutoff == c.l
    assert c.q == DEFAULT_Q and c.g == DEFAULT_G


@settings(max_examples=40, deadline=None)
@given(st.floats(min_value=1.0, max_value=1e4, allow_nan=False),
       st.floats(min_value=0.05, max_value=0.95), st.floats(min_value=0.01, max_value=0.9))
def test_interp_interpolates(n, q, frac):
    g = q * frac
    c = fit_interp(n, q, g)
    with mp.workdps(40):
        r, l = mp.mpf(q) ** (1 / mp.mpf(n)), mp.mpf(g) ** (1 / mp.mpf(n))

        def f(x):
            return ((mp.mpf(c.a) * x + c.b) * x + c.c) * x
        scale = abs(c.a) + abs(c.b) + abs(c.c)
        tol = 1e-13 * scale
        assert abs(f(1) - 1) <= tol
        assert abs(f(r) - q) <= tol
        assert abs(f(l) - g) <= tol
    assert c.r == pytest.approx(q ** (1 / n), rel=1e-15)
    assert c.l == pytest.approx(g ** (1 / n), rel=1e-15)


def test_zone_bounds_accurate_at_large_n():
    r, l, zr, zl = zone_bounds(1e5)
    with mp.workdps(40):
        assert rel(zr, 1 - mp.mpf(0.5) ** (mp.mpf(1) / 100000)) < 1e-14
        assert rel(zl, 1 - mp.mpf(DEFAULT_G) ** (mp.mpf(1) / 100000)) < 1e-14


# ---------------------------------------------------------------- exact cubics

@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("n, coeffs", [(1, (0, 0, 1)), (2, (0, 1, 0)), (3, (1, 0, 0)),
                                       (2.0, (0, 1, 0)), (np.int64(3), (1, 0, 0)),
                                       (np.float64(1.0), (0, 0, 1))])
def test_exact_cubics(variant, n, coeffs):
    c = fit(n, variant)
    assert (c.a, c.b, c.c) == coeffs
    assert c.cutoff == 0.0
    assert c.variant == variant
    assert c.r == pytest.approx(0.5 ** (1 / float(n)))
    assert c.l == pytest.approx(DEFAULT_G ** (1 / float(n)))
    x = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(c.unit(x), x ** int(n), rtol=4e-16, atol=0)


# ---------------------------------------------------------------- minzero

@pytest.mark.parametrize("n", [1.5, 3.7, 5, 45, 1000, 1e4, 1e5])
def test_minzero_in_mpmath(n):
    c = fit(n, "minzero")
    m, ref, r = mp_minzero(n)
    for got, want in zip((c.a, c.b, c.c), ref):
        assert rel(got, want) <= 1e-9
    assert c.cutoff == pytest.approx(max(float(m), 0.0), rel=1e-12, abs=0)
    with mp.workdps(50):
        a, b, cc = (mp.mpf(v) for v in (c.a, c.b, c.c))
        scale = abs(a) + abs(b) + abs(cc)

        def f(x):
            return ((a * x + b) * x + cc) * x

        # the quadratic a x^2 + b x + c has a double root (zero discriminant) ...
        assert abs(b * b - 4 * a * cc) <= 1e-12 * b * b
        # ... at m, where f and f' vanish
        assert abs(f(m)) <= 1e-13 * scale
        assert abs((3 * a * m + 2 * b) * m + cc) <= 1e-13 * scale
        assert abs(f(1) - 1) <= 1e-13 * scale
        assert abs(f(r) - mp.mpf(DEFAULT_Q)) <= 1e-13 * scale


def test_minzero_reference_n45():
    c = fit(45, "minzero")
    assert round(c.cutoff, 5) == 0.94682
    assert (round(c.a, 1), round(c.b, 1), round(c.c, 1)) == (353.6, -669.6, 317.0)
    assert artifacts(c) == []
    assert c.g is None and c.q == DEFAULT_Q


def test_minzero_below_three_has_no_cutoff():
    c = fit(2.5, "minzero")
    m, _, _ = mp_minzero(2.5)
    assert m < 0 and c.cutoff == 0.0
    assert artifacts(c) == []


# ---------------------------------------------------------------- tuned

@pytest.mark.parametrize("n", [1.5, 5, 10, 45, 1000, 1e5])
def test_tuned_clean_and_not_worse(n):
    t = cached_fit(n, "tuned")
    assert artifacts(t) == []
    x = dense_grid(n, t.l, t.cutoff)
    e = zone_errors(x, t.unit(x), n, t.r, t.l)
    assert e.monotone and e.nonnegative
    assert whole(t) <= whole(cached_fit(n, "interp")) + 1e-12
    # the optimum balances the error on [l, 1] against the jump G at the cutoff
    assert whole(t) == pytest.approx(t.g, rel=1e-4)
    assert 0 < t.g < t.q < 1
    assert t.cutoff == t.l == pytest.approx(t.g ** (1 / n), rel=1e-14)
    assert t.r == pytest.approx(t.q ** (1 / n), rel=1e-14)


def test_tuned_is_an_interp_fit_and_deterministic():
    t = fit_tuned(45)
    i = fit_interp(45, t.q, t.g)
    assert (t.a, t.b, t.c, t.cutoff) == (i.a, i.b, i.c, i.cutoff)
    assert fit(45, "tuned") == t


def test_tuned_beats_a_brute_force_grid():
    """No artifact-free interp fit on an independent (Q, G) grid does much better."""
    n = 45.0
    best = math.inf
    for q in np.linspace(0.05, 0.95, 19):
        for g in np.linspace(0.005, 0.2, 40):
            if g >= 0.9 * q:
                continue
            c = fit_interp(n, q, g)
            if artifacts(c):
                continue
            x = np.linspace(c.l, 1, 2001)
            err = max(g, float(np.max(np.abs(c.unit(x) - x ** n))))
            best = min(best, err)
    assert whole(cached_fit(n, "tuned")) <= best * 1.001


# ---------------------------------------------------------------- minimax

def test_minimax_reaches_the_floor_n45():
    c = cached_fit(45.0, "minimax")
    assert whole(c) <= 0.0447 * 1.01
    for got, want in ((c.a, 311.77), (c.b, -589.19), (c.c, 278.42), (c.cutoff, 0.93324)):
        assert got == pytest.approx(want, rel=2e-4)
    assert c.q is None and c.g is None
    r, l, _, _ = zone_bounds(45)
    assert (c.r, c.l) == (r, l)


def test_minimax_is_not_monotone_even_in_summary_numbers():
    """The SUMMARY's own minimax cubic dips after its cutoff (exact rational arithmetic)."""
    a, b, c, t = (Fraction(s) for s in ("311.77", "-589.19", "278.42", "0.93324"))

    def f(x):
        return ((a * x + b) * x + c) * x
    x_min = Fraction(9448, 10000)
    assert f(t) - f(x_min) > Fraction(3, 100)
    assert "non-monotone" in artifacts(cached_fit(45.0, "minimax"))


@pytest.mark.parametrize("n", [1.5, 2.5, 5, 45, 1000, 1e5])
def test_minimax_balances_cutoff_and_beats_others(n):
    c = cached_fit(n, "minimax")
    w = whole(c)
    for v in ("interp", "minzero", "tuned"):
        assert w <= whole(cached_fit(n, v)) + 1e-9
    if n >= 5:      # the optimum puts the error just below the cutoff at the error level
        assert c.cutoff ** n == pytest.approx(w, rel=1e-3)


@pytest.mark.parametrize("n", [1.5, 5, 10, 45, 1000, 1e5])
def test_monotone_minimax(n):
    c = cached_fit(n, "minimax", monotone=True)
    assert artifacts(c) == []
    x = dense_grid(n, c.l, c.cutoff)
    e = zone_errors(x, c.unit(x), n, c.r, c.l)
    assert e.monotone and e.nonnegative
    assert whole(cached_fit(n, "minimax")) - 1e-12 <= e.total_abs
    assert e.total_abs <= whole(cached_fit(n, "tuned")) + 1e-9


def test_monotone_minimax_is_locally_optimal_n45():
    """No monotone cubic with a cutoff near the fit's does better (margin 0)."""
    n = 45.0
    c = cached_fit(n, "minimax", monotone=True, margin=0.0)
    best = whole(c)
    assert artifacts(c) == []
    x = np.linspace(0.9, 1.0, 20001)
    ref = x ** n
    for t in c.cutoff + np.linspace(-4e-3, 4e-3, 17):
        for da in np.linspace(-0.03, 0.03, 13) * c.a:
            for db in np.linspace(-0.03, 0.03, 13) * abs(c.b):
                a, b = c.a + da, c.b + db
                trial = Cubic(n, "minimax", a, b, 1 - a - b, t, None, None, c.r, c.l)
                if artifacts(trial):
                    continue
                err = max(t ** n, float(np.max(np.abs(trial.unit(x) - ref))))
                assert err >= best * (1 - 1e-3)


def test_minimax_deterministic():
    assert fit_minimax(100) == fit_minimax(100)


# ---------------------------------------------------------------- arguments

@pytest.mark.parametrize("n", [True, False, np.bool_(True), math.nan, math.inf, -math.inf,
                               0.999, 0, -3, "45", None, 1 + 2j, 1e6 + 1, 10 ** 400, -(10 ** 400)])
def test_bad_n(n):
    for call in (lambda: fit(n), lambda: fit(n, "tuned"), lambda: fit_minimax(n),
                 lambda: fit_minzero(n), lambda: fit_interp(n), lambda: zone_bounds(n)):
        with pytest.raises(ConfigError, match=r"^n must be a finite number in \[1, 1000000\], not "):
            call()


@pytest.mark.parametrize("q, g, name", [(0.0, None, "q"), (1.0, None, "q"), (1.5, None, "q"),
                                        (math.nan, None, "q"), (True, None, "q"),
                                        ("0.5", None, "q"), (None, 0.0, "g"), (None, -0.1, "g"),
                                        (None, math.inf, "g"), (0.3, 0.3, "g"), (0.3, 0.4, "g"),
                                        (None, 0.5, "g")])
@pytest.mark.parametrize("variant", ["interp", "minzero", "minimax"])
def test_bad_levels(q, g, name, variant):
    with pytest.raises(ConfigError, match=rf"^{name} must be "):
        fit(45, variant, q=q, g=g)


@pytest.mark.parametrize("variant", ["Interp", "exact", "", None, 1])
def test_bad_variant(variant):
    with pytest.raises(ConfigError, match=r"^variant must be one of 'interp', 'minzero', "):
        fit(45, variant)


def test_tuned_refuses_levels():
    with pytest.raises(ConfigError, match=r"^q cannot be given"):
        fit(45, "tuned", q=0.5)
    with pytest.raises(ConfigError, match=r"^g cannot be given"):
        fit(45, "tuned", g=0.05)


def test_bad_minimax_options():
    with pytest.raises(ConfigError, match=r"^monotone must be"):
        fit_minimax(45, monotone="yes")
    with pytest.raises(ConfigError, match=r"^margin must be"):
        fit_minimax(45, monotone=True, margin=-0.1)


# ---------------------------------------------------------------- docs/fitting.md

# "NUMBER<!--= EXPR -->": EXPR rounds to NUMBER; "NUMBER<!--bound: EXPR -->": EXPR <= NUMBER.
# A "%" after NUMBER means EXPR is a fraction printed in per cent.
_CHECK = re.compile(r"(-?\d+(?:\.\d+)?(?:e[+-]?\d+)?)(\s*%)?<!--(=|bound:)\s*(.+?)\s*-->")


def _namespace():
    def mp_cond(n):
        _, M = mp_interp(n, dps=60)
        with mp.workdps(60):
            return float(mp.norm(M, 1) * mp.norm(mp.inverse(M), 1))

    def mp_interp_relerr(n):
        """Worst relative coefficient error of fit(n) against the mpmath solve."""
        ours = fit(n)
        ref, _ = mp_interp(n)
        return max(float(rel(v, w)) for v, w in zip((ours.a, ours.b, ours.c), ref))

    def alt_reading(n, q=DEFAULT_Q):
        """The other reading of variant 2: minimum *located* at x = 0, i.e. c = 0."""
        r = q ** (1 / n)
        a = (r * r - q) / (r * r * (1 - r))
        return a, 1 - a

    def dip(c):
        """The bare cubic's local minimum (x, f(x))."""
        d = c.b * c.b - 3 * c.a * c.c
        xm = (-c.b + math.sqrt(d)) / (3 * c.a)
        return xm, float(c(xm))

    def mm(n, **kw):
        return cached_fit(float(n), "minimax", **kw)

    def Z(c):
        """Zone errors of a unit on the dense grid, in the paper's zones (Q = 0.5, G = 1/18)."""
        r, l, _, _ = zone_bounds(c.n)
        x = dense_grid(c.n, min(l, c.l), c.cutoff)
        return zone_errors(x, c.unit(x), c.n, r, l)

    def F(n, variant="interp"):
        return cached_fit(float(n), variant)

    return {"F": F, "mm": mm, "Z": Z, "whole": whole, "compare": compare, "artifacts": artifacts,
            "zone_bounds": zone_bounds, "mp_cond": mp_cond, "mp_interp_relerr": mp_interp_relerr,
            "alt_reading": alt_reading, "dip": dip, "math": math, "np": np, "fitmod": fitmod,
            "eps": np.finfo(float).eps}


def _half_unit(text):
    mant, _, exp = text.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exp) if exp else 0)


def test_fitting_doc_numbers():
    text = DOC.read_text(encoding="utf-8")
    checks = _CHECK.findall(text)
    assert len(checks) >= 40
    ns = _namespace()
    bad = []
    for number, pct, kind, expr in checks:
        value = float(eval(expr, ns))  # noqa: S307 - our own doc
        if pct:
            value *= 100.0
        printed = float(number)
        if kind == "bound:":
            ok = value <= printed
        else:
            ok = abs(value - printed) <= _half_unit(number) * (1 + 1e-9) + 1e-15 * abs(value)
        if not ok:
            bad.append(f"{number}{pct} <-{kind} {expr} = {value!r}")
    assert not bad, "docs/fitting.md numbers that do not match the code:\n" + "\n".join(bad)
