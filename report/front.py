"""Pareto fronts of measured points: which methods or units no other one beats.

A point is ``(id, (lo, median, hi) or None, error)``: a cost as the least,
median and greatest of its measurements (a run time), or as one exact value
with ``lo == median == hi`` (a count of DSP blocks, a hardware clock's
period), and an error. One rule of dominance serves the report's run-time
fronts and its hardware-cost fronts; it is part of what "on the front" and
"tie" mean, so it lives with those words (:data:`cubispec.model.verdicts.FRONT_RULE`,
:func:`~cubispec.model.verdicts.dominates`).
"""

import math

from cubispec.model.verdicts import EXACT_RESOLUTION, TIME_RESOLUTION, dominates, measurably_cheaper

__all__ = ["TIME_RESOLUTION", "EXACT_RESOLUTION", "dominates", "measurably_cheaper", "pareto_front",
           "front_verdicts"]


def _points(points):
    return [(i, (tuple(float(v) for v in c), float(e))) for i, c, e in points
            if c is not None and e is not None and all(math.isfinite(v) for v in (*c, e))]


def front_verdicts(points):
    """Each point's place on the front.

    ``points`` is ``[(id, (lo, median, hi) or None, error), ...]``; points
    with a missing cost or error are left out.

    Returns
    -------
    (list, dict, dict)
        The ids on the front (no other point :func:`dominates` them), in
        the given order; per id the ids whose cost ties with its own
        (neither :func:`measurably_cheaper` than the other; only ids that
        have any); per id off the front the ids that dominate it.
    """
    pts = _points(points)
    front, ties, beaten = [], {}, {}
    for i, p in pts:
        by = [j for j, q in pts if j != i and dominates(q, p)]
        if by:
            beaten[i] = by
        else:
            front.append(i)
        tied = [j for j, q in pts if j != i and not measurably_cheaper(q[0], p[0])
                and not measurably_cheaper(p[0], q[0])]
        if tied:
            ties[i] = tied
    return front, ties, beaten


def pareto_front(points):
    """The front and its ties: :func:`front_verdicts` without the dominating ids."""
    front, ties, _ = front_verdicts(points)
    return front, ties
