"""Pareto fronts and their ties (report/front.py), on hand-made points."""

from cubispec.report import front


def test_pareto_front_function():
    # (id, (fastest, median, slowest), error)
    pts = [("a", (1.0,) * 3, 1.0), ("b", (2.0,) * 3, 0.5), ("c", (2.0,) * 3, 0.7), ("d", (3.0,) * 3, 0.5),
           ("e", (0.5,) * 3, 2.0), ("f", None, 0.1), ("g", (4.0,) * 3, 0.1)]
    got, ties = front.pareto_front(pts)
    assert got == ["a", "b", "e", "g"] and ties == {}
    # c's times overlap b's: b is more accurate but not faster beyond both spreads, so they tie
    pts[2] = ("c", (1.9, 2.2, 2.6), 0.7)
    pts[1] = ("b", (1.5, 1.8, 2.1), 0.5)
    pts[3] = ("d", (2.9, 3.0, 3.1), 0.5)     # measured too: b beats it beyond the spreads and 1.25x
    got, ties = front.pareto_front(pts)
    assert got == ["a", "b", "c", "e", "g"] and ties == {"b": ["c"], "c": ["b"]}
    # an equal error and an overlapping time tie too; a faster one beyond the spread dominates
    assert front.pareto_front([("x", (1.0, 1.5, 2.0), 0.3), ("y", (1.5, 2, 3.0), 0.3)]) == (["x", "y"], {"x": ["y"], "y": ["x"]})
    assert front.pareto_front([("x", (1.0, 1.2, 1.4), 0.3), ("y", (1.5, 2, 3.0), 0.3)]) == (["x"], {})
    # beyond both spreads, but the medians closer than the resolution (1.25x): a tie
    close = [("x", (1.0, 1.1, 1.2), 0.3), ("y", (1.25, 1.3, 1.4), 0.4)]
    assert 1.3 / 1.1 < front.TIME_RESOLUTION and front.pareto_front(close) == (["x", "y"], {"x": ["y"], "y": ["x"]})
    # an exact time (the hardware row's) against a measured one: 4x apart, for the measured one drifts
    assert front.EXACT_RESOLUTION == 4.0
    assert front.pareto_front([("hw", (7.7,) * 3, 0.05), ("sw", (4.0, 5.0, 6.0), 0.04)])[0] == ["hw", "sw"]
    assert front.pareto_front([("hw", (7.7,) * 3, 0.05), ("sw", (1.5, 1.8, 1.9), 0.04)])[0] == ["sw"]
    assert front.pareto_front([("sw", (31.0, 32.0, 33.0), 0.05), ("hw", (7.7,) * 3, 0.05)])[0] == ["hw"]
    assert front.pareto_front([("sw", (29.0, 30.0, 31.0), 0.05), ("hw", (7.7,) * 3, 0.05)])[0] == ["sw", "hw"]
