"""Pareto fronts and their ties (report/front.py, the rule of model/verdicts.py), on hand-made points.

Each expectation is worked out by hand from the rule as the issue states it:
A dominates B when A is at least as accurate and not measurably slower, with
one of the two strict; a time tie decides nothing.
"""

from cubispec.model import verdicts
from cubispec.report import front


def test_pareto_front_function():
    # (id, (fastest, median, slowest), error): exact costs, the usual dominance
    pts = [("a", (1.0,) * 3, 1.0), ("b", (2.0,) * 3, 0.5), ("c", (2.0,) * 3, 0.7), ("d", (3.0,) * 3, 0.5),
           ("e", (0.5,) * 3, 2.0), ("f", None, 0.1), ("g", (4.0,) * 3, 0.1)]
    got, ties = front.pareto_front(pts)
    assert got == ["a", "b", "e", "g"]
    assert ties == {"b": ["c"], "c": ["b"]}           # the same count ties; b is more accurate, so c is off
    # every cost measured: c's times overlap b's, so the two tie, and b is more accurate: the tie
    # decides nothing and b dominates c; b is faster than d beyond the spreads and 1.25x
    pts2 = [("a", (0.9, 1.0, 1.1), 1.0), ("b", (1.5, 1.8, 2.1), 0.5), ("c", (1.9, 2.2, 2.6), 0.7),
            ("d", (2.9, 3.0, 3.1), 0.5), ("e", (0.45, 0.5, 0.55), 2.0), ("f", None, 0.1),
            ("g", (3.8, 4.0, 4.2), 0.1)]
    assert front.front_verdicts(pts2) == (["a", "b", "e", "g"], {"b": ["c"], "c": ["b"]}, {"c": ["b"], "d": ["b"]})
    # with exact costs mixed in, 4x is the line: g (4, exact) ties with b (1.8 measured), and is more accurate
    pts2[-1] = ("g", (4.0,) * 3, 0.1)
    got, ties, beaten = front.front_verdicts(pts2)
    assert "b" not in got and "g" in beaten["b"] and "b" in ties["g"]
    # an equal error and an overlapping time: neither is strict, both stay on the front
    assert front.pareto_front([("x", (1.0, 1.5, 2.0), 0.3), ("y", (1.5, 2, 3.0), 0.3)]) == (["x", "y"], {"x": ["y"], "y": ["x"]})
    # an equal error, faster beyond the spreads and 1.25x: dominates
    assert front.pareto_front([("x", (1.0, 1.2, 1.4), 0.3), ("y", (1.5, 2, 3.0), 0.3)]) == (["x"], {})
    # beyond both spreads but the medians closer than 1.25x: tied; the more accurate x dominates y
    close = [("x", (1.0, 1.1, 1.2), 0.3), ("y", (1.25, 1.3, 1.4), 0.4)]
    assert 1.3 / 1.1 < front.TIME_RESOLUTION
    assert front.front_verdicts(close) == (["x"], {"x": ["y"], "y": ["x"]}, {"y": ["x"]})
    # the less accurate one measurably faster: a real trade-off, both on the front, no tie
    assert front.pareto_front([("x", (2.0, 2.1, 2.2), 0.3), ("y", (1.0, 1.1, 1.2), 0.4)]) == (["x", "y"], {})
    # the issue's case: minzero 0.1035 at 3.15 ns against minimax 0.0446 at 3.20 ns, spreads overlapping
    issue = [("minimax", (3.19, 3.20, 3.44), 0.0446), ("tuned", (3.15, 3.16, 3.39), 0.0702),
             ("interp", (3.17, 3.18, 3.22), 0.0915), ("minzero", (3.13, 3.15, 3.29), 0.1035),
             ("schlick", (1.08, 1.10, 1.35), 0.198)]
    got, _, beaten = front.front_verdicts(issue)
    assert got == ["minimax", "schlick"]
    assert beaten == {"tuned": ["minimax"], "interp": ["minimax", "tuned"], "minzero": ["minimax", "tuned", "interp"]}


def test_an_exact_time_against_a_measured_one():
    # 4x apart, for the measured one drifts
    assert front.EXACT_RESOLUTION == 4.0
    # hw 7.7 exact vs sw 5.0 measured: 1.54x, a tie; sw more accurate: sw dominates hw
    assert front.pareto_front([("hw", (7.7,) * 3, 0.05), ("sw", (4.0, 5.0, 6.0), 0.04)])[0] == ["sw"]
    # sw 4.3x faster beyond its spread, and more accurate
    assert front.pareto_front([("hw", (7.7,) * 3, 0.05), ("sw", (1.5, 1.8, 1.9), 0.04)])[0] == ["sw"]
    # hw 4.2x faster, equally accurate: dominates
    assert front.pareto_front([("sw", (31.0, 32.0, 33.0), 0.05), ("hw", (7.7,) * 3, 0.05)])[0] == ["hw"]
    # 3.9x: a tie, equal errors: both stay
    assert front.pareto_front([("sw", (29.0, 30.0, 31.0), 0.05), ("hw", (7.7,) * 3, 0.05)])[0] == ["sw", "hw"]
    # hw 4.2x faster but less accurate: both on the front
    assert front.pareto_front([("sw", (31.0, 32.0, 33.0), 0.04), ("hw", (7.7,) * 3, 0.05)])[0] == ["sw", "hw"]


def test_the_rule_is_the_one_the_legend_states():
    assert front.dominates is verdicts.dominates
    assert verdicts.FRONT_RULE in verdicts.VERDICTS[verdicts.ON_FRONT]
    for words in ("at least as accurate", "not measurably slower", "A time tie decides nothing",
                  f"{verdicts.TIME_RESOLUTION:g}x", f"{verdicts.EXACT_RESOLUTION:g}x"):
        assert words in verdicts.FRONT_RULE
    # costs a hair apart, measured: neither measurably cheaper, in both orders
    a, b = (1.0, 1.1, 1.2), (1.1, 1.2, 1.3)
    assert not verdicts.measurably_cheaper(a, b) and not verdicts.measurably_cheaper(b, a)
    # strictness: an equal error and a tie is no domination, either way
    assert not verdicts.dominates((a, 0.1), (b, 0.1)) and not verdicts.dominates((b, 0.1), (a, 0.1))
    # a point never dominates itself
    assert not verdicts.dominates((a, 0.1), (a, 0.1))
