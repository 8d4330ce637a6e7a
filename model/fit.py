"""Fitting the cubic ``f(x) = a x^3 + b x^2 + c x`` to ``x**n``.

Four variants (see ``docs/fitting.md``):

``interp``
    The paper's variant 1: ``f(1) = 1``, ``f(r) = Q``, ``f(l) = G`` with
    ``r = Q**(1/n)``, ``l = G**(1/n)``; the unit outputs 0 below ``l``.
``minzero``
    The paper's variant 2: ``f(1) = 1``, ``f(r) = Q`` and the cubic's local
    minimum equal to 0, i.e. ``f(x) = a x (x - m)**2``; 0 below ``m``.
``tuned``
    ``interp`` with ``Q`` and ``G`` searched so that the curve has none of the
    paper's artifacts on ``[l, 1]`` and the smallest whole-range error.
``minimax``
    The best cubic with ``f(1) = 1``, no constant term and a free cutoff,
    minimising the whole unit's max abs error over ``[0, 1]``.

Integer ``n`` in ``{1, 2, 3}`` give the exact cubic (``x``, ``x**2``, ``x**3``)
with cutoff 0, whatever the variant. Everything here is deterministic numpy.
"""

import math
import numbers

import numpy as np

from .cubic import Cubic
from .errors import ConfigError

__all__ = [
    "DEFAULT_Q",
    "DEFAULT_G",
    "MAX_N",
    "VARIANTS",
    "EXACT_CUBICS",
    "exact_coefficients",
    "fit",
    "fit_interp",
    "fit_minzero",
    "fit_tuned",
    "fit_minimax",
    "zone_bounds",
]

DEFAULT_Q = 0.5
"""The paper's level at the epicentre's edge, ``x**n = Q`` at ``x = r``."""

DEFAULT_G = 1.0 / 18.0
"""The paper's level near zero, ``x**n = G`` at ``x = l``."""

MAX_N = 10 ** 6
"""The largest ``n`` the fits take. Up to 1e6 every variant's error is its
large-``n`` limit to three digits; at 1e7 float64 already shows (``interp``
0.112 against 0.109 whole-range), by 1e8 the fits fall apart (0.3 .. 0.7) and
past 1e15 they fail outright (``l`` rounds to 1.0)."""

VARIANTS = ("interp", "minzero", "tuned", "minimax")
"""The fitting variants :func:`fit` accepts."""

EXACT_CUBICS = {1: (0.0, 0.0, 1.0), 2: (0.0, 1.0, 0.0), 3: (1.0, 0.0, 0.0)}
"""The integer ``n`` whose ``x**n`` is a cubic, with its coefficients ``(a, b, c)``:
every variant fits them exactly (cutoff 0)."""


# ---------------------------------------------------------------- arguments

def _is_real(value):
    return (isinstance(value, numbers.Real)
            and not isinstance(value, (bool, np.bool_)))


def _check_n(n):
    # Compared as it is, not through float(): an int too large for a float is
    # refused, not an OverflowError; NaN fails both comparisons.
    if not _is_real(n) or not 1 <= n <= MAX_N:
        raise ConfigError(f"n must be a finite number in [1, {MAX_N}], not {n!r}")
    return float(n)


def _check_level(name, value):
    if not _is_real(value) or not 0.0 < value < 1.0:     # as it is: see _check_n
        raise ConfigError(f"{name} must be a finite number in (0, 1), not {value!r}")
    return float(value)


def _check_levels(q, g):
    q = DEFAULT_Q if q is None else _check_level("q", q)
    g = DEFAULT_G if g is None else _check_level("g", g)
    if not math.log(g) < math.log(q):
        raise ConfigError(f"g must be smaller than q (0 < G < Q < 1), not {g!r} with q = {q!r}")
    return q, g


def exact_coefficients(n):
    """The coefficients ``(a, b, c)`` of ``x**n`` when that is a cubic
    (:data:`EXACT_CUBICS`), else ``None``."""
    if n == int(n) and int(n) in EXACT_CUBICS:
        return EXACT_CUBICS[int(n)]
    return None


def zone_bounds(n, q=None, g=None):
    """The zone bounds ``r = Q**(1/n)`` and ``l = G**(1/n)`` and their distances to 1.

    Parameters
    ----------
    n : float
        Shininess exponent, a finite number ``>= 1``.
    q, g : float, optional
        The levels ``Q`` and ``G`` (defaults 0.5 and 1/18), ``0 < G < Q < 1``.

    Returns
    -------
    r, l, one_minus_r, one_minus_l : float
        The distances to 1 come from ``expm1`` and keep their relative
        accuracy at any ``n``.
    """
    n = _check_n(n)
    q, g = _check_levels(q, g)
    return _bounds(n, q, g)


def _bounds(n, q, g):
    lq, lg = math.log(q) / n, math.log(g) / n
    return math.exp(lq), math.exp(lg), -math.expm1(lq), -math.expm1(lg)


# ---------------------------------------------------------------- variant 1

def _newton(n, q, g):
    """Divided differences of ``p(x) = f(x)/x`` through (1, 1), (r, Q/r), (l, G/l).

    Returns ``(d1, d2, r, l, 1 - r, 1 - l)`` with
    ``p(x) = 1 + d1 (x - 1) + d2 (x - 1)(x - r)``. Every difference of nodes
    comes from ``expm1``; the values ``Q/r`` and ``G/l`` are O(1) and their
    differences do not cancel, so ``d1`` and ``d2`` are accurate to a few
    ulps at any ``n``.
    """
    lq, lg = math.log(q) / n, math.log(g) / n
    r, l = math.exp(lq), math.exp(lg)
    zr, zl = -math.expm1(lq), -math.expm1(lg)       # 1 - r, 1 - l
    r_minus_l = l * math.expm1(lq - lg)              # r - l
    pr, pl = q * math.exp(-lq), g * math.exp(-lg)    # Q/r, G/l
    d1 = (1.0 - pr) / zr                             # p[1, r]
    d_rl = (pr - pl) / r_minus_l                     # p[r, l]
    d2 = (d1 - d_rl) / zl                            # p[1, r, l]
    return d1, d2, r, l, zr, zl


def _interp_coefficients(n, q, g):
    d1, d2, r, l, zr, zl = _newton(n, q, g)
    # p(x) = d2 x^2 + (d1 - d2 (1 + r)) x + (1 - d1 + d2 r); 1 + r = 2 - zr
    a = d2
    b = d1 - d2 * (2.0 - zr)
    c = (d2 * r - d1) + 1.0
    return a, b, c, r, l


def fit_interp(n, q=None, g=None):
    """Variant 1: the cubic through (1, 1), (r, Q) and (l, G); cutoff ``l``.

    Parameters
    ----------
    n : float
        Shininess exponent, a finite number ``>= 1``.
    q, g : float, optional
        The levels ``Q`` (default 0.5) and ``G`` (default 1/18), ``0 < G < Q < 1``.

    Returns
    -------
    Cubic
        ``variant = "interp"``, ``cutoff = l``. For ``n`` in {1, 2, 3} the
        exact cubic with cutoff 0.

    Notes
    -----
    ``f(x) = x p(x)`` with ``p`` the quadratic through ``(1, 1)``,
    ``(r, Q/r)``, ``(l, G/l)`` in Newton form; no 3x3 solve. The coefficients
    keep ~1e-15 relative accuracy up to ``n = 1e5`` and beyond.
    """
    n = _check_n(n)
    q, g = _check_levels(q, g)
    return _interp(n, q, g)


def _interp(n, q, g):
    r, l, _, _ = _bounds(n, q, g)
    exact = exact_coefficients(n)
    if exact is not None:
        return Cubic(n, "interp", *exact, 0.0, q, g, r, l)
    a, b, c, r, l = _interp_coefficients(n, q, g)
    return Cubic(n, "interp", a, b, c, l, q, g, r, l)


# ---------------------------------------------------------------- variant 2

def _minzero_m(n, q):
    """The double root ``m`` and ``1 - m`` (without cancellation)."""
    lq = math.log(q) / n
    r, zr = math.exp(lq), -math.expm1(lq)
    sr, sq = math.sqrt(r), math.sqrt(q)
    # m = (sqrt(Q) - r^1.5) / (sqrt(Q) - sqrt(r)), so
    # 1 - m = sqrt(r) (1 - r) / (sqrt(r) - sqrt(Q)); sqrt(r) - sqrt(Q) does not cancel.
    one_minus_m = sr * zr / (sr - sq)
    return 1.0 - one_minus_m, one_minus_m


def fit_minzero(n, q=None, g=None):
    """Variant 2: ``f(1) = 1``, ``f(r) = Q`` and the local minimum equal to 0.

    Parameters
    ----------
    n : float
        Shininess exponent, a finite number ``>= 1``.
    q : float, optional
        The level ``Q`` (default 0.5).
    g : float, optional
        Only defines the blooming zone bound ``l`` (default 1/18); the fit
        itself does not use it, so the result records ``g = None``.

    Returns
    -------
    Cubic
        ``f(x) = a x (x - m)**2`` with ``a = 1/(1-m)**2``, ``b = -2 a m``,
        ``c = a m**2``; ``cutoff = max(m, 0)``. For ``n < 3`` the double root
        ``m`` is negative (the cubic is monotone on all of [0, 1]) and the
        cutoff is 0; ``n`` in {1, 2, 3} give the exact cubic.
    """
    n = _check_n(n)
    q, g = _check_levels(q, g)
    return _minzero(n, q, g)


def _minzero(n, q, g):
    r, l, _, _ = _bounds(n, q, g)
    exact = exact_coefficients(n)
    if exact is not None:
        return Cubic(n, "minzero", *exact, 0.0, q, None, r, l)
    m, one_minus_m = _minzero_m(n, q)
    a = 1.0 / (one_minus_m * one_minus_m)
    b = -2.0 * a * m
    c = a * m * m
    return Cubic(n, "minzero", a, b, c, max(m, 0.0), q, None, r, l)


# ---------------------------------------------------------------- tuned

_TUNE_POINTS = 257        # samples of [l, 1] per candidate during the search
_TUNE_COARSE = 40         # the coarse grid is _TUNE_COARSE x _TUNE_COARSE
_TUNE_FINE = 9            # each refinement round is a _TUNE_FINE x _TUNE_FINE grid
_TUNE_SHRINK = 2.5        # ... whose step shrinks by this factor every round
_TUNE_LEVELS = 14         # refinement rounds after the coarse grid
_MONO_MARGIN = 0.02       # require monotonicity on [l - 0.02 (1 - l), 1]


def _interp_shifted(n, q, g):
    """Variant 1 in the scaled shifted variable ``w = (1 - x) / (1 - l)``, vectorised.

    Returns ``(A, B, zl, l)`` with ``f = (1 - zl w)(1 + A w + B w**2)``; ``A``
    and ``B`` are O(1) at any ``n``.
    """
    q = np.asarray(q, dtype=float)
    g = np.asarray(g, dtype=float)
    lq, lg = np.log(q) / n, np.log(g) / n
    l = np.exp(lg)
    zr, zl = -np.expm1(lq), -np.expm1(lg)
    pr, pl = q * np.exp(-lq), g * np.exp(-lg)
    d1 = (1.0 - pr) / zr
    d2 = (d1 - (pr - pl) / (l * np.expm1(lq - lg))) / zl
    # p = 1 + d1 (x - 1) + d2 (x - 1)(x - r) = 1 - (d1 + d2 zr) z + d2 z^2, z = zl w
    return -(d1 + d2 * zr) * zl, d2 * zl * zl, zl, l


def _tune_score(n, q, g):
    """Whole-range max abs error of interp(Q, G), ``inf`` where it has an artifact."""
    A, B, zl, _ = _interp_shifted(n, q, g)
    A, B, zl = A[..., None], B[..., None], zl[..., None]
    # monotone in x  <=>  df/dw <= 0 for w in [0, W]
    c0, c1, c2 = A - zl, 2.0 * (B - zl * A), -3.0 * zl * B
    W = 1.0 + _MONO_MARGIN
    ends = np.maximum(c0, c0 + W * (c1 + W * c2))
    with np.errstate(divide="ignore", invalid="ignore"):
        wv = np.where(c2 < 0, -c1 / (2.0 * c2), 0.0)
    inside = (c2 < 0) & (wv > 0) & (wv < W)
    vertex = np.where(inside, c0 + wv * (c1 + wv * c2), -np.inf)
    dmax = np.maximum(ends, vertex)[..., 0]
    w = np.linspace(0.0, 1.0, _TUNE_POINTS)
    z = zl * w
    f = (1.0 - z) * (1.0 + w * (A + w * B))
    ref = np.exp(n * np.log1p(-z))
    err = np.max(np.abs(np.clip(f, 0.0, 1.0) - ref), axis=-1)
    err = np.maximum(err, np.asarray(g, dtype=float))   # x just below the cutoff l
    return np.where(dmax <= 0.0, err, np.inf)


def _tune(n):
    """Coarse-to-fine grid search in (log G, logit-ish Q) for :func:`fit_tuned`."""
    # coordinates: u = log(G), v = log(Q / (1 - Q)); G < Q enforced by the score
    u_lo, u_hi = math.log(1e-4), math.log(0.5)
    v_lo, v_hi = math.log(0.02 / 0.98), math.log(0.98 / 0.02)

    def levels(u, v):
        g = np.exp(u)
        q = 1.0 / (1.0 + np.exp(-v))
        return q, g

    def score(u, v):
        q, g = levels(u, v)
        s = np.full(np.shape(q), np.inf)
        ok = g < q * (1.0 - 1e-9)       # nodes r and l must stay apart
        if np.any(ok):
            s[ok] = _tune_score(n, q[ok], g[ok])
        return s

    uu, vv = np.meshgrid(np.linspace(u_lo, u_hi, _TUNE_COARSE), np.linspace(v_lo, v_hi, _TUNE_COARSE),
                         indexing="ij")
    uu, vv = uu.ravel(), vv.ravel()
    # the paper's own levels compete too
    uu = np.append(uu, math.log(DEFAULT_G))
    vv = np.append(vv, math.log(DEFAULT_Q / (1.0 - DEFAULT_Q)))
    s = score(uu, vv)
    if not np.isfinite(s).any():
        return None
    k = int(np.argmin(s))
    best_u, best_v, best_s = uu[k], vv[k], s[k]
    du, dv = (u_hi - u_lo) / (_TUNE_COARSE - 1), (v_hi - v_lo) / (_TUNE_COARSE - 1)
    steps = np.linspace(-1.0, 1.0, _TUNE_FINE)
    for _ in range(_TUNE_LEVELS):
        cu, cv = np.meshgrid(best_u + du * steps, best_v + dv * steps, indexing="ij")
        cu, cv = cu.ravel(), cv.ravel()
        s = score(cu, cv)
        k = int(np.argmin(s))
        if s[k] < best_s:
            best_u, best_v, best_s = cu[k], cv[k], s[k]
        du, dv = du / _TUNE_SHRINK, dv / _TUNE_SHRINK
    q, g = levels(np.array([best_u]), np.array([best_v]))
    return float(q[0]), float(g[0])


def fit_tuned(n):
    """``interp`` with ``Q`` and ``G`` chosen to remove artifacts and minimise error.

    Parameters
    ----------
    n : float
        Shininess exponent, a finite number ``>= 1``.

    Returns
    -------
    Cubic
        ``variant = "tuned"``, the chosen ``q`` and ``g`` recorded, cutoff
        ``l = g**(1/n)``. Among the searched interp fits whose bare cubic is
        non-decreasing on ``[l - 0.02 (1 - l), 1]`` (hence positive on
        ``[l, 1]``, where it is at least ``G``), the one with the smallest
        whole-range max abs error over ``[0, 1]`` (the unit being 0 below
        ``l``, where the error approaches ``G``). The search is a coarse grid
        over ``(log G, logit Q)`` refined 14 times around the best point; the
        paper's ``Q = 0.5, G = 1/18`` is one of the candidates. ``n`` in
        {1, 2, 3} give the exact cubic with the default levels.

    Notes
    -----
    The small margin below ``l`` keeps the cubic's slope at ``l`` away from
    zero, so that float64 rounding in the direct form cannot make the sampled
    unit step down there.
    """
    n = _check_n(n)
    return _tuned(n)


def _tuned(n):
    if exact_coefficients(n) is not None:
        c = _interp(n, DEFAULT_Q, DEFAULT_G)
        return Cubic(n, "tuned", c.a, c.b, c.c, c.cutoff, c.q, c.g, c.r, c.l)
    found = _tune(n)
    if found is None:   # pragma: no cover - the grid always holds a monotone fit
        raise ConfigError(f"no artifact-free interp fit found for n = {n!r}")
    q, g = found
    a, b, c, r, l = _interp_coefficients(n, q, g)
    return Cubic(n, "tuned", a, b, c, l, q, g, r, l)


# ---------------------------------------------------------------- minimax

_MM_POINTS = 4096         # samples of the cutoff interval [t, 1) in the Remez exchange
_MM_BISECT = 60


def _target(n, z):
    """``x**n - x`` at ``x = 1 - z``, accurate near ``x = 1`` (``z = 1`` gives 0)."""
    with np.errstate(divide="ignore"):
        return np.expm1(n * np.log1p(-z)) + z


def _remez(n, Z, u, refs=None):
    """Minimax of ``x**n - f`` on ``x = 1 - Z u``, ``u`` in the grid ``u`` (0 excluded).

    ``f - x = -x u (P + R u)`` (the cubic with ``f(1) = 1`` and no constant
    term, in scaled shifted form). Discrete Remez exchange with three
    reference points, single-point exchange. Returns ``(E, P, R, refs)``,
    ``E = max |error|`` on the grid.
    """
    z = Z * u
    x = 1.0 - z
    T = _target(n, z)
    p1, p2 = x * u, x * u * u
    K = len(u)
    if refs is None:
        refs = [K // 5, (3 * K) // 5, K - 1]
    refs = sorted(refs)
    sgn = np.array([1.0, -1.0, 1.0])
    best = None
    for _ in range(100):
        M = np.column_stack([p1[refs], p2[refs], -sgn])
        try:
            P, R, E = np.linalg.solve(M, -T[refs])
        except np.linalg.LinAlgError:   # pragma: no cover - refs are distinct
            break
        e = T + p1 * P + p2 * R
        k = int(np.argmax(np.abs(e)))
        emax = abs(e[k])
        best = (emax, P, R, list(refs))
        if emax <= abs(E) * (1.0 + 1e-12) + 1e-300 or k in refs:
            break
        # single-point exchange keeping the signs alternating
        se = np.sign(e[refs])
        sk = np.sign(e[k])
        if k < refs[0]:
            refs = [k] + refs[:2] if sk != se[0] else [k] + refs[1:]
        elif k > refs[-1]:
            refs = refs[1:] + [k] if sk != se[-1] else refs[:-1] + [k]
        else:
            j = 0 if k < refs[1] else 1
            # k lies between refs[j] and refs[j+1]: replace the one with the same sign
            if se[j] == sk:
                refs[j] = k
            else:
                refs[j + 1] = k
        refs = sorted(refs)
    return best


def _chebyshev_1d(c0, c1, start):
    """``min over P of max |c0 + P c1|`` (convex in ``P``): bisection on the subgradient."""

    def slope(P):
        e = c0 + P * c1
        k = int(np.argmax(np.abs(e)))
        return math.copysign(1.0, e[k]) * c1[k]

    step = 1.0
    lo = hi = start
    if slope(start) > 0:
        for _ in range(1100):
            if slope(lo) <= 0:
                break
            hi, lo, step = lo, lo - step, step * 2.0
    else:
        for _ in range(1100):
            if slope(hi) > 0:
                break
            lo, hi, step = hi, hi + step, step * 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if slope(mid) > 0:
            hi = mid
        else:
            lo = mid
    cands = [lo, hi]
    errs = [float(np.max(np.abs(c0 + P * c1))) for P in cands]
    k = int(np.argmin(errs))
    return errs[k], cands[k]


def _monotone_at_cutoff(n, Z, u, P, R, margin):
    """The best cubic on ``[t, 1)`` that does not decrease on ``[t - margin (1 - t), 1]``.

    With ``x = 1 - Z w`` the slope condition at ``w = W = 1 + margin`` is the linear constraint
    ``(2 Z W - 1) P + (3 Z W**2 - 2 W) R <= Z`` on the scaled shifted
    coefficients. If the unconstrained ``(P, R)`` violate it, the constrained
    optimum (a convex problem) lies on the line where it holds with equality,
    a one-parameter family solved by :func:`_chebyshev_1d`. Returns ``None``
    when the unconstrained solution already satisfies it.
    """
    W = 1.0 + margin
    al, be = 2.0 * Z * W - 1.0, 3.0 * Z * W * W - 2.0 * W
    if al * P + be * R <= Z:
        return None
    z = Z * u
    x = 1.0 - z
    T = _target(n, z)
    p1, p2 = x * u, x * u * u
    if abs(be) >= abs(al):      # R = (Z - al P) / be
        E, P = _chebyshev_1d(T + p2 * (Z / be), p1 - p2 * (al / be), P)
        R = (Z - al * P) / be
    else:                       # P = (Z - be R) / al
        E, R = _chebyshev_1d(T + p1 * (Z / al), p2 - p1 * (be / al), R)
        P = (Z - be * R) / al
    return E, P, R


def _minimax(n, monotone=False, margin=0.0):
    """Balance the cubic's minimax error on ``[t, 1)`` against ``t**n``."""
    u = np.arange(1, _MM_POINTS + 1, dtype=float) / _MM_POINTS
    refs = None

    def cubic_error(log_tau):
        nonlocal refs
        Z = -math.expm1(log_tau / n)             # 1 - t, t = tau^(1/n)
        E, P, R, refs = _remez(n, Z, u, refs)
        if monotone:
            con = _monotone_at_cutoff(n, Z, u, P, R, margin)
            if con is not None:
                E, P, R = con
        return E, P, R, Z

    lo, hi = math.log(1e-30), math.log(0.999)
    E, P, R, Z = cubic_error(lo)
    if E <= math.exp(lo):     # pragma: no cover - only exact cubics get here
        return P, R, 1.0, 0.0
    best = None
    for _ in range(_MM_BISECT):
        mid = 0.5 * (lo + hi)
        E, P, R, Z = cubic_error(mid)
        total = max(E, math.exp(mid))
        if best is None or total < best[0]:
            best = (total, P, R, Z)
        if E > math.exp(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    _, P, R, Z = best
    return P, R, Z, 1.0 - Z


def fit_minimax(n, q=None, g=None, monotone=False, margin=_MONO_MARGIN):
    """The best cubic with ``f(1) = 1``, ``f(0) = 0`` and a free cutoff.

    Parameters
    ----------
    n : float
        Shininess exponent, a finite number ``>= 1``.
    q, g : float, optional
        Only define the zone bounds ``r`` and ``l`` (defaults 0.5, 1/18); the
        result records ``q = g = None``.
    monotone : bool, optional
        ``False`` (default): the unconstrained optimum, the accuracy floor of
        any such unit. For ``n`` above about 4 its bare cubic is NOT monotone
        on ``[t, 1]``: the unit jumps to about twice the error at ``t`` and
        dips before it rises (at ``n = 45`` from 0.089 down to 0.050).
        ``True``: the best cubic that does not decrease on
        ``[t - margin (1 - t), 1]``, so the unit is monotone.
    margin : float, optional
        The monotone fit's safety margin below the cutoff, in units of
        ``1 - t`` (default 0.02, as in :func:`fit_tuned`; 0 gives the exact
        monotone optimum, whose slope at ``t`` is 0).

    Returns
    -------
    Cubic
        ``variant = "minimax"``. The cubic and cutoff ``t`` minimise
        ``max over [0, 1] of |unit(x) - x**n|`` where the unit is 0 below
        ``t``: for each ``t`` a discrete Remez exchange (4096 points of
        ``[t, 1)``) finds the best cubic (with the monotone constraint, a
        1-D convex problem on the constraint's boundary when it is active),
        and a bisection on ``log(t**n)`` finds the ``t`` where that error
        equals ``t**n``, the error just below the cutoff. Where the cubic
        is negative at that ``t`` (small ``n``), the cutoff moves up to the
        cubic's first zero above it: no output of the clamped unit changes.
        ``n`` in {1, 2, 3} give the exact cubic.
    """
    n = _check_n(n)
    q, g = _check_levels(q, g)
    if not isinstance(monotone, (bool, np.bool_)):
        raise ConfigError(f"monotone must be True or False, not {monotone!r}")
    if not _is_real(margin) or not 0.0 <= float(margin) <= 0.5:
        raise ConfigError(f"margin must be a number in [0, 0.5], not {margin!r}")
    return _minimax_cubic(n, q, g, bool(monotone), float(margin))


def _minimax_cubic(n, q, g, monotone=False, margin=_MONO_MARGIN):
    r, l, _, _ = _bounds(n, q, g)
    exact = exact_coefficients(n)
    if exact is not None:
        return Cubic(n, "minimax", *exact, 0.0, None, None, r, l)
    P, R, Z, t = (float(v) for v in _minimax(n, monotone, margin))
    if 1.0 - P - R < 0.0:
        # f(t) < 0: the clamped unit is 0 up to the cubic's first zero above t, so
        # moving the cutoff there changes no output and drops the negative part.
        # f = x (1 - P w - R w^2) with x = 1 - Z w: the largest root w0 in (0, 1).
        disc = P * P + 4.0 * R
        if disc >= 0.0:
            h = -0.5 * (P + math.copysign(math.sqrt(disc), P))   # stable pair h/R, -1/h
            roots = [w for w in ((h / R if R != 0.0 else math.inf), (-1.0 / h if h != 0.0 else math.inf))
                     if 0.0 < w < 1.0]
            if roots:
                t = 1.0 - Z * max(roots)
    # f - x = -x z ((2a + b) - a z),  P = (2a + b) Z,  R = -a Z^2
    a = -R / (Z * Z)
    b = P / Z + 2.0 * R / (Z * Z)
    c = 1.0 - P / Z - R / (Z * Z)
    return Cubic(n, "minimax", a, b, c, t, None, None, r, l)


# ---------------------------------------------------------------- entry point

def fit(n, variant="interp", q=None, g=None):
    """Fit one material's cubic.

    Parameters
    ----------
    n : float
        Shininess exponent, a finite real number ``>= 1`` (not a bool).
    variant : {"interp", "minzero", "tuned", "minimax"}
        The fitting method (module docstring, ``docs/fitting.md``).
    q, g : float, optional
        The levels ``Q`` and ``G`` (defaults 0.5 and 1/18, ``0 < G < Q < 1``).
        ``interp`` fits through them; ``minzero`` uses ``Q``; ``minimax`` uses
        them only for the zone bounds ``r``, ``l``; ``tuned`` chooses its own
        and refuses them.

    Returns
    -------
    Cubic

    Raises
    ------
    ConfigError
        For a bad ``n``, ``q``, ``g`` or ``variant``.
    """
    n = _check_n(n)
    if not isinstance(variant, str) or variant not in VARIANTS:
        choices = ", ".join(repr(v) for v in VARIANTS)
        raise ConfigError(f"variant must be one of {choices}, not {variant!r}")
    if variant == "tuned":
        for name, value in (("q", q), ("g", g)):
            if value is not None:
                raise ConfigError(f"{name} cannot be given for variant 'tuned' "
                                  f"(it chooses q and g itself), not {value!r}")
        return _tuned(n)
    q, g = _check_levels(q, g)
    if variant == "interp":
        return _interp(n, q, g)
    if variant == "minzero":
        return _minzero(n, q, g)
    return _minimax_cubic(n, q, g)
