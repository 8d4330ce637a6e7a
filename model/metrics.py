"""Zone errors of a unit against ``x**n``: the one metrics function used everywhere.

The paper's zones, for levels ``Q`` and ``G`` (``r = Q**(1/n)``,
``l = G**(1/n)``):

- **epicentre**: ``x >= r`` (where ``x**n >= Q``), measured by max absolute
  and max relative error;
- **blooming**: ``l <= x < r``, measured by max absolute error;
- the whole given range, measured by max, mean and RMS absolute error.

:func:`zone_errors` takes any sorted sample points with the unit's outputs:
a dense float grid (:func:`dense_grid`) or the exact values of every input
code of a fixed-point format.
"""

import math
import numbers
from dataclasses import asdict, dataclass

import numpy as np

from .baselines import exact, schlick
from .errors import ConfigError
from .golden import code_blocks, output_codes

__all__ = ["interval_weights", "ZoneErrors", "ZONE_METRICS", "defined", "ZoneAccumulator", "SUM_BLOCK", "zone_errors",
           "code_errors", "dense_grid", "artifacts", "compare", "power_step", "cos_power_bound"]

_COARSE_POINTS = 1 << 14     # uniform points on [0, zone start)
_ZONE_POINTS = 1 << 16       # uniform points on [zone start, 1]


@dataclass(frozen=True)
class ZoneErrors:
    """Errors of one unit's outputs against ``x**n``.

    Attributes
    ----------
    epicentre_abs, epicentre_rel : float
        Max ``|y - x**n|`` and max ``|y - x**n| / x**n`` over the points with
        ``x >= r`` (NaN if there are none).
    blooming_abs : float
        Max ``|y - x**n|`` over ``l <= x < r`` (NaN if there are none).
    total_abs, mean_abs, rms : float
        Max, mean and root-mean-square of ``|y - x**n|`` over all points,
        each point weighing the same unless ``weights`` are given (use
        :func:`interval_weights` to get means over ``x`` from a grid that is
        denser near 1, as :func:`compare` does).
    monotone : bool
        ``y`` is non-decreasing in ``x`` (``numpy.diff(y) >= 0`` exactly).
    nonnegative : bool
        Every ``y >= 0``.
    """

    epicentre_abs: float
    epicentre_rel: float
    blooming_abs: float
    total_abs: float
    mean_abs: float
    rms: float
    monotone: bool
    nonnegative: bool

    def as_dict(self):
        """All fields as a plain ``dict`` (floats and bools)."""
        return asdict(self)


#: The metrics of each zone: a maximum over the points of that zone only
#: (the others are over every point).
ZONE_METRICS = {"epicentre": ("epicentre_abs", "epicentre_rel"), "blooming": ("blooming_abs",)}


def defined(errors, undefined):
    """``errors`` (a :meth:`ZoneErrors.as_dict`) with the value of each metric
    of ``undefined`` (``{metric: reason}``,
    :func:`cubispec.model.scene.undefined_metrics`) ``None``: n/a, the reason
    beside it in ``undefined``."""
    return {k: (None if k in undefined else v) for k, v in errors.items()}


def _check_n(n):
    if (not isinstance(n, numbers.Real) or isinstance(n, (bool, np.bool_))
            or not math.isfinite(float(n)) or float(n) < 1.0):
        raise ConfigError(f"n must be a finite number >= 1, not {n!r}")
    return float(n)


def _check_bound(name, value):
    if (not isinstance(value, numbers.Real) or isinstance(value, (bool, np.bool_))
            or not math.isfinite(float(value)) or not 0.0 <= float(value) <= 1.0):
        raise ConfigError(f"{name} must be a finite number in [0, 1], not {value!r}")
    return float(value)


def interval_weights(x):
    """Weights that make a mean over sorted points ``x`` a mean over the range
    they cover: each point weighs half the distance to each neighbour."""
    x = np.asarray(x, dtype=float)
    if x.size == 1 or x[-1] == x[0]:
        return np.full(x.shape, 1.0 / x.size)
    gaps = np.diff(x)
    w = np.zeros_like(x)
    w[:-1] += gaps / 2
    w[1:] += gaps / 2
    return w / (x[-1] - x[0])


#: Points per partial sum of :class:`ZoneAccumulator`. Means are exact sums
#: (``math.fsum``) of per-block float sums, and the blocks are fixed runs of
#: this many points from the first one, so a mean does not depend on how the
#: points were split into chunks (or over how many workers).
SUM_BLOCK = 1 << 12


class ZoneAccumulator:
    """:func:`zone_errors` over points that arrive in chunks, in order.

    ``add(x, y)`` takes the next run of sorted points; :meth:`result` gives
    the :class:`ZoneErrors` of all of them, the same (bit for bit) whatever
    the chunking, provided every chunk but the last holds a multiple of
    :data:`SUM_BLOCK` points. :meth:`extend` appends an accumulator of the
    points that follow (a range measured elsewhere), so that ranges can be
    measured apart and merged in order. Memory is one float per
    :data:`SUM_BLOCK` points.

    Parameters
    ----------
    n, r, l : float
        As for :func:`zone_errors`.
    """

    def __init__(self, n, r, l):
        self.n = _check_n(n)
        self.r = _check_bound("r", r)
        self.l = _check_bound("l", l)
        if not 0.0 < self.r or not self.l <= self.r:
            raise ConfigError(f"zone bounds need 0 <= l <= r <= 1 and r > 0, not r = {r!r}, l = {l!r}")
        self.count = 0
        self.zone_counts = {"epicentre": 0, "blooming": 0}
        self._max = {"epicentre_abs": -math.inf, "epicentre_rel": -math.inf, "blooming_abs": -math.inf,
                     "total_abs": -math.inf}
        self._sums = {"err": [], "err2": [], "w": []}
        self.monotone, self.nonnegative = True, True
        self.first = self.last = None      # (x, y) of the first and the last point
        self._ragged = False               # a chunk that was not whole blocks came

    def copy(self):
        """An accumulator of the same points that changes apart from this one.
        What ``copy.deepcopy`` gives, without walking every block's sums: the
        arrays in them are never written after they are appended, so the
        lists are copied, not the arrays."""
        new = object.__new__(ZoneAccumulator)
        new.__dict__.update(self.__dict__)
        new.zone_counts, new._max = dict(self.zone_counts), dict(self._max)
        new._sums = {key: list(parts) for key, parts in self._sums.items()}
        return new

    def add(self, x, y, weights=None, ref=None):
        """Take the next points (sorted, each at or after the last one taken).
        ``ref``: ``exact(x, n)``, when the caller has it already (several
        outputs on the same codes)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim != 1 or x.size == 0:
            raise ConfigError(f"x must be a non-empty 1-D array, not shape {x.shape}")
        if y.shape != x.shape:
            raise ConfigError(f"y must have the shape of x {x.shape}, not {y.shape}")
        if not np.all(np.isfinite(x)) or x[0] < 0.0 or x[-1] > 1.0:
            raise ConfigError("x must be finite and lie in [0, 1]")
        if np.any(np.diff(x) < 0) or (self.last is not None and x[0] < self.last[0]):
            raise ConfigError("x must be sorted in increasing order")
        if not np.all(np.isfinite(y)):
            raise ConfigError("y must be finite")
        if weights is None:
            w = np.ones(x.shape)
        else:
            w = np.asarray(weights, dtype=float)
            if w.shape != x.shape or not np.all(w >= 0):
                raise ConfigError(f"weights must be non-negative with the shape of x {x.shape}")
        if self._ragged:
            # A chunk boundary inside a block would move the partial sums.
            raise ValueError(f"every chunk but the last must hold a multiple of {SUM_BLOCK} points")
        self._ragged = x.size % SUM_BLOCK != 0
        ref = exact(x, self.n) if ref is None else np.asarray(ref, dtype=float)
        if ref.shape != x.shape:
            raise ConfigError(f"ref must have the shape of x {x.shape}, not {ref.shape}")
        err = np.abs(y - ref)
        epi = x >= self.r
        bloom = (x >= self.l) & ~epi
        self._take("epicentre_abs", err[epi])
        self._take("epicentre_rel", err[epi] / ref[epi])
        self._take("blooming_abs", err[bloom])
        self._take("total_abs", err)
        starts = np.arange(0, x.size, SUM_BLOCK)
        for key, v in (("err", w * err), ("err2", w * err * err), ("w", w)):
            self._sums[key].append(np.add.reduceat(v, starts))
        self.zone_counts["epicentre"] += int(np.count_nonzero(epi))
        self.zone_counts["blooming"] += int(np.count_nonzero(bloom))
        self.monotone = self.monotone and bool(np.all(np.diff(y) >= 0)) and (
            self.last is None or y[0] >= self.last[1])
        self.nonnegative = self.nonnegative and bool(np.all(y >= 0))
        self.first = self.first or (float(x[0]), float(y[0]))
        self.last = (float(x[-1]), float(y[-1]))
        self.count += x.size
        return self

    def add_codes(self, x, y, ref):
        """:meth:`add` for the values ``x`` of a run of consecutive input
        codes (``codes / one``: sorted, finite, in [0, 1]), unit weights and
        ``ref`` given, without :meth:`add`'s checks of what the caller built
        so: the same accumulator, bit for bit, in fewer passes. A zone is
        then a run of the points (a slice, not a mask), and a unit weight
        changes no product (``1.0 * e`` is ``e``) nor a block's count."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        ref = np.asarray(ref, dtype=float)
        if x.ndim != 1 or x.size == 0 or y.shape != x.shape or ref.shape != x.shape:
            raise ValueError(f"x, y and ref must be non-empty 1-D arrays of one shape, not {x.shape}, "
                             f"{y.shape}, {ref.shape}")
        if self.last is not None and x[0] < self.last[0]:
            raise ConfigError("x must be sorted in increasing order")
        if self._ragged:
            raise ValueError(f"every chunk but the last must hold a multiple of {SUM_BLOCK} points")
        self._ragged = x.size % SUM_BLOCK != 0
        err = np.abs(y - ref)
        e0 = int(np.searchsorted(x, self.r, side="left"))          # x >= r from here on
        b0 = min(int(np.searchsorted(x, self.l, side="left")), e0)  # l <= x < r: b0 .. e0
        self._take("epicentre_abs", err[e0:])
        self._take("epicentre_rel", err[e0:] / ref[e0:])
        self._take("blooming_abs", err[b0:e0])
        self._take("total_abs", err)
        starts = np.arange(0, x.size, SUM_BLOCK)
        self._sums["err"].append(np.add.reduceat(err, starts))
        self._sums["err2"].append(np.add.reduceat(err * err, starts))
        self._sums["w"].append(np.diff(np.append(starts, x.size)).astype(float))
        self.zone_counts["epicentre"] += x.size - e0
        self.zone_counts["blooming"] += e0 - b0
        self.monotone = self.monotone and bool(np.all(np.diff(y) >= 0)) and (
            self.last is None or y[0] >= self.last[1])
        self.nonnegative = self.nonnegative and bool(y.min() >= 0)
        self.first = self.first or (float(x[0]), float(y[0]))
        self.last = (float(x[-1]), float(y[-1]))
        self.count += x.size
        return self

    def _take(self, key, values):
        if values.size:
            self._max[key] = max(self._max[key], float(np.max(values)))

    def extend(self, other):
        """Append ``other``, the accumulator of the points that follow these."""
        if (self.n, self.r, self.l) != (other.n, other.r, other.l):
            raise ValueError("only accumulators of the same n and zones merge")
        if other.count == 0:
            return self
        if self.count:
            if self._ragged:
                raise ValueError(f"every range but the last must hold a multiple of {SUM_BLOCK} points")
            if other.first[0] < self.last[0]:
                raise ValueError("the appended points must follow these")
            self.monotone = self.monotone and other.first[1] >= self.last[1]
        self.monotone = self.monotone and other.monotone
        self.nonnegative = self.nonnegative and other.nonnegative
        for key in self._max:
            self._max[key] = max(self._max[key], other._max[key])
        for key in self._sums:
            self._sums[key].extend(other._sums[key])
        for key in self.zone_counts:
            self.zone_counts[key] += other.zone_counts[key]
        self.first = self.first or other.first
        self.last, self._ragged = other.last, other._ragged
        self.count += other.count
        return self

    def result(self):
        """The :class:`ZoneErrors` of every point taken (NaN for an empty zone)."""
        if self.count == 0:
            raise ValueError("no points were added")
        total = {key: math.fsum(np.concatenate(parts)) for key, parts in self._sums.items()}
        if not total["w"] > 0:
            raise ConfigError("weights must not all be zero")
        m = {k: (v if v > -math.inf else math.nan) for k, v in self._max.items()}
        return ZoneErrors(
            epicentre_abs=m["epicentre_abs"], epicentre_rel=m["epicentre_rel"], blooming_abs=m["blooming_abs"],
            total_abs=m["total_abs"], mean_abs=total["err"] / total["w"],
            rms=math.sqrt(total["err2"] / total["w"]), monotone=self.monotone, nonnegative=self.nonnegative)


def zone_errors(x, y, n, r, l, weights=None):
    """Zone errors of outputs ``y`` at sample points ``x`` against ``x**n``.

    Parameters
    ----------
    x : array_like
        1-D, sorted (non-decreasing), finite sample points in ``[0, 1]``.
    y : array_like
        The unit's outputs at ``x``, same shape, finite.
    n : float
        Shininess exponent, a finite number ``>= 1``.
    r, l : float
        Zone bounds, ``0 <= l <= r <= 1`` and ``r > 0``: epicentre
        ``x >= r``, blooming ``l <= x < r``.
    weights : array_like or None
        Non-negative weights of the points in the means (default: equal).

    Returns
    -------
    ZoneErrors
        The reference ``x**n`` is computed in float64. The same as a
        :class:`ZoneAccumulator` fed the points in chunks.

    Raises
    ------
    ConfigError
        For arguments of the wrong shape, unsorted or out-of-range ``x``,
        non-finite values, or bad ``n``, ``r``, ``l``.
    """
    return ZoneAccumulator(n, r, l).add(x, y, weights).result()


def code_errors(cfg, rom, material, n, r, l, ideal=None, digest=None):
    """Zone errors of the unit's ``material`` on every input code ``0 .. 1.0``.

    The golden model is evaluated in blocks of codes
    (:func:`~cubispec.model.golden.code_blocks`), so memory stays bounded
    whatever the input width.

    Parameters
    ----------
    cfg, rom, material
        The unit and the material's ROM index.
    n, r, l : float
        As for :func:`zone_errors`.
    ideal : callable or None
        ``ideal(x)``: the float function the unit approximates (its fitted
        cubic); its errors on the same codes are measured too. With ``rom``
        ``None`` only these are measured.
    digest : hashlib hash or None
        Updated with the bytes of every output code, in code order.

    Returns
    -------
    (ZoneErrors or None, ZoneErrors or None)
        The unit's errors (``None`` without ``rom``), and ``ideal``'s
        (``None`` without ``ideal``).
    """
    one, full = cfg.x_sat.one, cfg.out.one
    fixed = None if rom is None else ZoneAccumulator(n, r, l)
    float_ = None if ideal is None else ZoneAccumulator(n, r, l)
    for codes in code_blocks(cfg):
        x = codes / one
        if fixed is not None:
            y = output_codes(cfg, rom, material, codes)
            fixed.add_codes(x, y / full, exact(x, fixed.n))
            if digest is not None:
                digest.update(np.ascontiguousarray(y).tobytes())
        if float_ is not None:
            float_.add(x, ideal(x))
    return tuple(None if a is None else a.result() for a in (fixed, float_))


def dense_grid(n, l, cutoff=None):
    """A sorted grid over ``[0, 1]``, dense where ``x**n`` varies fast.

    Parameters
    ----------
    n : float
        Shininess exponent (only validated: the zone comes from ``l``).
    l : float
        Lower bound of the blooming zone, ``0 <= l < 1``.
    cutoff : float, optional
        The unit's cutoff; the dense part starts below ``min(l, cutoff)``.

    Returns
    -------
    numpy.ndarray
        ``2**14`` uniform points on ``[0, s)`` and ``2**16 + 1`` uniform
        points on ``[s, 1]`` with ``s = max(0, 1 - 2 (1 - min(l, cutoff)))``
        (the zone region extended by its own width), the fine points
        computed as ``1 - k h`` so that they keep their accuracy near 1;
        plus ``l``, ``cutoff`` and the float just below the cutoff, so that
        the error just below the cutoff (``cutoff**n``) is seen. (No other
        near-duplicate points: two points an ulp apart could make rounding
        noise in a unit look like a decrease.) At
        ``n = 1e5`` the zone's spacing is about ``9e-10``, 1/7700 of
        ``1 - r``.
    """
    _check_n(n)
    l = _check_bound("l", l)
    lo = l
    if cutoff is not None:
        cutoff = _check_bound("cutoff", cutoff)
        if cutoff > 0.0:
            lo = min(lo, cutoff)
    if lo >= 1.0:
        raise ConfigError(f"l and cutoff must leave a zone below 1, not l = {l!r}, cutoff = {cutoff!r}")
    width = min(1.0, 2.0 * (1.0 - lo))                 # 1 - s
    s = 1.0 - width
    fine = 1.0 - width * (np.arange(_ZONE_POINTS, -1, -1, dtype=float) / _ZONE_POINTS)
    parts = [fine]
    if s > 0.0:
        parts.append(s * (np.arange(_COARSE_POINTS, dtype=float) / _COARSE_POINTS))
    extra = [l]
    if cutoff is not None and cutoff > 0.0:
        extra += [cutoff, np.nextafter(cutoff, 0.0)]
    parts.append(np.array(extra))
    grid = np.unique(np.concatenate(parts))
    return grid[(grid >= 0.0) & (grid <= 1.0)]


def artifacts(cubic):
    """The paper's artifacts of a cubic's bare curve on ``[cutoff, 1]``.

    Parameters
    ----------
    cubic : Cubic

    Returns
    -------
    list of str
        Empty when clean; ``'negative'`` if the bare cubic is below 0
        somewhere in ``[cutoff, 1]``; ``'non-monotone'`` if it decreases
        somewhere there (the curve "rising again" as ``x`` falls towards the
        cutoff).

    Notes
    -----
    Decided analytically from ``f`` and the quadratic ``f'`` at the interval
    ends and their interior extrema, with a tolerance of 64 ulps of the
    coefficient scale (``|a| + |b| + |c|`` for ``f``, ``3|a| + 2|b| + |c|``
    for ``f'``), so that a double root or a zero slope exactly at the cutoff
    is not flagged by rounding.
    """
    a, b, c = float(cubic.a), float(cubic.b), float(cubic.c)
    lo, hi = max(0.0, float(cubic.cutoff)), 1.0
    eps = np.finfo(float).eps

    def f(x):
        return ((a * x + b) * x + c) * x

    def fp(x):
        return (3.0 * a * x + 2.0 * b) * x + c

    # f' = 3a x^2 + 2b x + c: its extreme on [lo, hi] is at an end or the vertex
    slope_points = [lo, hi]
    if a != 0.0:
        v = -b / (3.0 * a)
        if lo < v < hi:
            slope_points.append(v)
    # f's interior extrema: the roots of f'
    value_points = [lo, hi]
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            # numerically stable pair of roots of 3a x^2 + 2b x + c
            qq = -(b + math.copysign(sq, b))
            roots = [qq / (3.0 * a)] + ([c / qq] if qq != 0.0 else [])
            value_points += [x0 for x0 in roots if lo < x0 < hi]
    elif b != 0.0:
        x0 = -c / (2.0 * b)
        if lo < x0 < hi:
            value_points.append(x0)
    found = []
    if min(f(x0) for x0 in value_points) < -64.0 * eps * (abs(a) + abs(b) + abs(c)):
        found.append("negative")
    if min(fp(x0) for x0 in slope_points) < -64.0 * eps * (3.0 * abs(a) + 2.0 * abs(b) + abs(c)):
        found.append("non-monotone")
    return found


_REPORT_KEYS = ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs", "mean_abs", "rms",
                "monotone", "nonnegative")


def compare(cubic):
    """A cubic's unit and Schlick's form, measured on the same zones.

    Parameters
    ----------
    cubic : Cubic

    Returns
    -------
    dict
        ``n, variant, q, g, a, b, c, r, l, cutoff`` (the cubic's fields),
        ``errors`` and ``schlick`` (each :meth:`ZoneErrors.as_dict`: at least
        ``epicentre_abs, epicentre_rel, blooming_abs, total_abs, mean_abs``,
        also ``rms, monotone, nonnegative``) and ``artifacts``
        (:func:`artifacts`). Both are measured on
        ``dense_grid(n, l, cutoff)`` with the cubic's ``r`` and ``l``;
        Schlick has no cutoff and is clamped to ``[0, 1]``.
    """
    x = dense_grid(cubic.n, cubic.l, cubic.cutoff)
    w = interval_weights(x)  # means over [0, 1], not over the grid's points
    mine = zone_errors(x, cubic.unit(x), cubic.n, cubic.r, cubic.l, weights=w)
    theirs = zone_errors(x, np.clip(schlick(x, cubic.n), 0.0, 1.0), cubic.n, cubic.r, cubic.l, weights=w)
    out = {
        "n": float(cubic.n),
        "variant": cubic.variant,
        "q": None if cubic.q is None else float(cubic.q),
        "g": None if cubic.g is None else float(cubic.g),
        "a": float(cubic.a),
        "b": float(cubic.b),
        "c": float(cubic.c),
        "r": float(cubic.r),
        "l": float(cubic.l),
        "cutoff": float(cubic.cutoff),
        "errors": {k: mine.as_dict()[k] for k in _REPORT_KEYS},
        "schlick": {k: theirs.as_dict()[k] for k in _REPORT_KEYS},
        "artifacts": artifacts(cubic),
    }
    return out


def power_step(n, frac_bits, step=1.0):
    """``1 - (1 - step 2^-frac_bits)^n``: the largest change of ``x^n`` over
    ``step`` input codes of ``frac_bits`` fractional bits (at ``x = 1``:
    ``x^n - (x - h)^n`` increases with ``x`` for ``n >= 1``), in float64 to
    full accuracy (``expm1``, ``log1p``)."""
    h = step * 2.0 ** -int(frac_bits)
    return float(-math.expm1(float(_check_n(n)) * math.log1p(-h)))


def cos_power_bound(code_error, n, frac_bits):
    """The error budget of a unit against ``cos(gamma)^n`` (``docs/fixed-point.md``,
    "The error budget against cos^n"): ``code_error``, its largest error
    against ``x^n`` over its input codes (the fit and every quantization of
    the datapath, as the golden model measures it), plus the input rounding
    allowance ``power_step(n, frac_bits, 0.5)`` for ``x = cos(gamma)``
    rounded to the nearest code."""
    return float(code_error) + power_step(n, frac_bits, 0.5)
