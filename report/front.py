"""Pareto fronts of measured points: which methods or units no other one beats.

A point is ``(id, (lo, median, hi) or None, error)``: a cost as the least,
median and greatest of its measurements (a run time), or as one exact value
with ``lo == median == hi`` (a count of DSP blocks, a hardware clock's
period), and an error. One rule of dominance (:func:`dominates`) serves the
report's run-time fronts and its hardware-cost fronts. Its two factors are
part of what "on the front" and "tie" mean, so they live with those words
(:mod:`cubispec.model.verdicts`).
"""

import math

from cubispec.model.verdicts import EXACT_RESOLUTION, TIME_RESOLUTION

__all__ = ["TIME_RESOLUTION", "EXACT_RESOLUTION", "dominates", "pareto_front"]


def _exact(c):
    return c[0] == c[2]


def _cheaper(a, b):
    """Whether cost ``a`` is below cost ``b`` beyond what measuring can tell."""
    if _exact(a) and _exact(b):
        return a[1] < b[1]
    factor = TIME_RESOLUTION if not (_exact(a) or _exact(b)) else EXACT_RESOLUTION
    return a[2] < b[0] and b[1] >= factor * a[1]


def dominates(a, b):
    """Whether point ``a`` dominates point ``b``, both ``(cost, error)``.

    Between two exact costs, as usual: at most the cost and the error, and
    below in one. Where a cost is measured, ``a`` must be at least as
    accurate and cheaper beyond both spreads (its greatest measurement below
    ``b``'s least) and by at least :data:`TIME_RESOLUTION` in the medians
    (:data:`EXACT_RESOLUTION` when the other cost is exact).
    """
    (ca, ea), (cb, eb) = a, b
    if _exact(ca) and _exact(cb):
        return ca[1] <= cb[1] and ea <= eb and (ca[1] < cb[1] or ea < eb)
    return ea <= eb and _cheaper(ca, cb)


def pareto_front(points):
    """The front and its ties.

    ``points`` is ``[(id, (lo, median, hi) or None, error), ...]``. A point
    is on the front unless another :func:`dominates` it. Two points **tie**
    when one is at least as accurate and has the lower median, but does
    not dominate the other: the measurements cannot tell them apart, so both
    stay on the front (unless a third dominates them). Points with a
    missing cost or error are left out.

    Returns
    -------
    (list, dict)
        The ids on the front, in the given order, and for each id the ids
        that tie with it (only those that have any).
    """
    pts = [(i, (tuple(float(v) for v in c), float(e))) for i, c, e in points
           if c is not None and e is not None and all(math.isfinite(v) for v in (*c, e))]
    front = [i for i, p in pts if not any(dominates(q, p) for j, q in pts if j != i)]
    ties = {}
    for i, p in pts:
        for j, q in pts:
            if j != i and q[1] <= p[1] and q[0][1] < p[0][1] and not dominates(q, p):
                ties.setdefault(i, []).append(j)
                ties.setdefault(j, []).append(i)
    return front, {i: sorted(set(v)) for i, v in ties.items()}
