"""Zone metrics: a hand-made case with exact answers, the SUMMARY's table, artifacts."""

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from cubispec.model.baselines import exact, schlick
from cubispec.model.cubic import Cubic
from cubispec.model.errors import ConfigError
from cubispec.model.fit import fit, zone_bounds
from cubispec.model.metrics import SUM_BLOCK, ZoneAccumulator, ZoneErrors, artifacts, compare, dense_grid, zone_errors

# ---------------------------------------------------------------- zone_errors by hand

X = [0.0, 0.25, 0.5, 0.75, 1.0]


def test_zone_errors_hand_made():
    # n = 2: x^2 = 0, 1/16, 1/4, 9/16, 1;  errors 0, 1/16, 1/8, 1/16, 0 (all exact in binary)
    e = zone_errors(X, [0.0, 0.0, 0.375, 0.5, 1.0], 2, 0.75, 0.5)
    assert e.epicentre_abs == 1 / 16                     # x in {0.75, 1}
    assert e.epicentre_rel == pytest.approx(1 / 9, rel=1e-15)   # (1/16) / (9/16)
    assert e.blooming_abs == 1 / 8                       # x = 0.5 only
    assert e.total_abs == 1 / 8
    assert e.mean_abs == pytest.approx(1 / 20, rel=1e-15)        # (1/4) / 5
    assert e.rms == pytest.approx(math.sqrt(float(Fraction(6, 256) / 5)), rel=1e-15)
    assert e.monotone and e.nonnegative
    d = e.as_dict()
    for key in ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs", "mean_abs", "rms"):
        assert d[key] == getattr(e, key)


def test_zone_errors_flags():
    e = zone_errors(X, [0.0, -0.0625, 0.5, 0.25, 1.0], 2, 0.75, 0.5)
    assert not e.monotone and not e.nonnegative
    assert e.epicentre_abs == 0.5625 - 0.25
    assert e.blooming_abs == 0.25


def test_zone_errors_empty_zone_is_nan():
    e = zone_errors([0.0, 0.5], [0.0, 0.25], 2, 0.75, 0.6)
    assert math.isnan(e.epicentre_abs) and math.isnan(e.epicentre_rel)
    assert math.isnan(e.blooming_abs)
    assert e.total_abs == 0.0


def test_zone_errors_is_frozen():
    e = zone_errors(X, np.array(X) ** 2, 2, 0.75, 0.5)
    assert isinstance(e, ZoneErrors)
    with pytest.raises(Exception):
        e.total_abs = 1.0


@pytest.mark.parametrize("args, match", [
    (([0.5, 0.25], [0, 0], 2, 0.7, 0.5), "sorted"),
    (([0.0, 1.5], [0, 0], 2, 0.7, 0.5), r"\[0, 1\]"),
    (([0.0, math.nan], [0, 0], 2, 0.7, 0.5), r"\[0, 1\]"),
    (([0.0, 1.0], [0, 0, 0], 2, 0.7, 0.5), "shape"),
    (([0.0, 1.0], [0, math.inf], 2, 0.7, 0.5), "finite"),
    (([], [], 2, 0.7, 0.5), "non-empty"),
    (([0.0, 1.0], [0, 1], 0.5, 0.7, 0.5), "^n must be a finite number >= 1"),
    (([0.0, 1.0], [0, 1], True, 0.7, 0.5), "^n must be"),
    (([0.0, 1.0], [0, 1], 2, 1.7, 0.5), "^r must be"),
    (([0.0, 1.0], [0, 1], 2, 0.4, 0.5), "l <= r"),
    (([0.0, 1.0], [0, 1], 2, 0.0, 0.0), "r > 0"),
])
def test_zone_errors_rejects(args, match):
    with pytest.raises(ConfigError, match=match):
        zone_errors(*args)


# ---------------------------------------------------------------- dense_grid

@pytest.mark.parametrize("n", [1.5, 45, 1e5])
def test_dense_grid(n):
    c = fit(n, "minimax")
    x = dense_grid(n, c.l, c.cutoff)
    assert x[0] == 0.0 and x[-1] == 1.0
    assert np.all(np.diff(x) > 0)
    assert c.l in x and c.cutoff in x and np.nextafter(c.cutoff, 0.0) in x
    r, l, zr, zl = zone_bounds(n)
    zone = x[x >= min(l, c.cutoff)]
    # the zone is resolved: thousands of points across 1 - r at any n
    assert np.max(np.diff(zone)) < zr / 1000
    assert np.sum(x >= r) > 5000


def test_dense_grid_finds_the_jump_below_the_cutoff():
    c = fit(45)
    x = dense_grid(45, c.l, c.cutoff)
    e = zone_errors(x, c.unit(x), 45, c.r, c.l)
    assert e.total_abs >= c.g * (1 - 1e-12)      # just below l the error is x^n ~ G


def test_dense_grid_rejects():
    with pytest.raises(ConfigError, match="^l must be"):
        dense_grid(45, 1.5)
    with pytest.raises(ConfigError, match="^n must be"):
        dense_grid(math.nan, 0.9)


# ---------------------------------------------------------------- SUMMARY table (variant 1)

# n, a, b, c, epicentre abs, epicentre rel %, blooming abs, Schlick epicentre rel %
SUMMARY_TABLE = [
    (5, "3.992", "-4.180", "1.187", "0.0050", "0.69", "0.0156", "14.7"),
    (10, "17.62", "-27.12", "10.51", "0.0120", "1.66", "0.0470", "16.4"),
    (45, "364.0", "-690.3", "327.2", "0.0192", "2.69", "0.0915", "17.8"),
    (100, "1797", "-3510", "1714", "0.0205", "2.87", "0.1007", "18.0"),
    (1000, "1.796e5", "-3.584e5", "1.788e5", "0.0215", "3.01", "0.1080", "18.1"),
]


def _close(value, printed):
    """``value`` rounds to the printed number (half a unit of its last digit, plus a hair)."""
    mant, _, exp = printed.partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    half = 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exp) if exp else 0)
    return abs(value - float(printed)) <= half * 1.02


@pytest.mark.parametrize("row", SUMMARY_TABLE, ids=[str(r[0]) for r in SUMMARY_TABLE])
def test_summary_table(row):
    n, a, b, c, epi_abs, epi_rel, bloom, s_rel = row
    d = compare(fit(n))
    assert _close(d["a"], a) and _close(d["b"], b) and _close(d["c"], c)
    assert _close(d["errors"]["epicentre_abs"], epi_abs)
    assert _close(100 * d["errors"]["epicentre_rel"], epi_rel)
    assert _close(d["errors"]["blooming_abs"], bloom)
    assert _close(100 * d["schlick"]["epicentre_rel"], s_rel)


def test_summary_variant2_n45():
    d = compare(fit(45, "minzero"))
    assert _close(d["errors"]["epicentre_abs"], "0.0198")
    assert _close(100 * d["errors"]["epicentre_rel"], "2.77")
    assert _close(d["errors"]["blooming_abs"], "0.1035")


# ---------------------------------------------------------------- compare

def test_compare_keys_and_consistency():
    c = fit(45)
    d = compare(c)
    for key in ("n", "variant", "q", "g", "a", "b", "c", "r", "l", "cutoff", "errors", "schlick"):
        assert key in d
    for part in ("errors", "schlick"):
        for key in ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs", "mean_abs"):
            assert isinstance(d[part][key], float)
    x = dense_grid(45, c.l, c.cutoff)
    s = zone_errors(x, np.clip(schlick(x, 45), 0, 1), 45, c.r, c.l)
    assert d["schlick"]["epicentre_rel"] == s.epicentre_rel
    assert d["artifacts"] == ["non-monotone"]
    assert d["variant"] == "interp" and d["q"] == 0.5


def test_baselines():
    x = np.array([0.0, 0.5, 1.0])
    assert np.array_equal(exact(x, 3), [0.0, 0.125, 1.0])
    # Schlick at x = 1/2, n = 4: (1/2) / (4 - 2 + 1/2) = 1/5
    assert schlick(x, 4)[1] == pytest.approx(0.2, rel=1e-15)
    assert schlick(x, 4)[0] == 0.0 and schlick(x, 4)[2] == 1.0


@pytest.mark.parametrize("n", [1.0, 3.0, 45.0, 120.5, 1000.0, 1e4])
def test_exact_writes_underflow_as_numpy_power_does(n):
    """exact() skips np.power where the power rounds to 0.0: every code of a
    20-bit input, and the floats on both sides of its threshold, give what
    np.power gives, bit for bit (0.0 below the threshold, subnormals and
    normals above it)."""
    x = np.arange((1 << 20) + 1) / (1 << 20)
    edge = 2.0 ** (-1080.0 / n)
    x = np.concatenate([x, np.nextafter(edge, 0.0) * (1 + np.arange(-8, 9) * 2.0 ** -52), [edge]])
    got, want = exact(x, n), np.power(x, n)
    assert got.view(np.int64).tolist() == want.view(np.int64).tolist()
    # And against exact arithmetic, just above the threshold: x**n is
    # subnormal or zero there, never wrongly flushed.
    for v in (edge, np.nextafter(edge, 1.0), 2.0 ** (-1070.0 / n), 2.0 ** (-1030.0 / n)):
        true = mpmath.mpf(float(v)) ** mpmath.mpf(n)
        assert abs(float(exact(np.array([v]), n)[0]) - float(true)) <= 2.0 ** -1074
    # Negative x and a non-positive n are np.power's own cases.
    with np.errstate(invalid="ignore"):
        assert np.isnan(exact(np.array([-0.25]), 0.5)[0])
    assert exact(np.array([0.0]), 0.0)[0] == 1.0


# ---------------------------------------------------------------- artifacts

def _cubic(a, b, c, cutoff):
    return Cubic(45.0, "interp", a, b, c, cutoff, None, None, 0.98, 0.94)


def test_artifacts_cases():
    # x (x - 0.6)(x - 0.9) / 0.04: negative on (0.6, 0.9), decreasing around 0.75
    assert artifacts(_cubic(25.0, -37.5, 13.5, 0.5)) == ["negative", "non-monotone"]
    # 2 x (x - 0.5): increasing for x > 1/4, but f(0.3) = -0.12
    assert artifacts(_cubic(0.0, 2.0, -1.0, 0.3)) == ["negative"]
    # cutoff above the root: clean
    assert artifacts(_cubic(0.0, 2.0, -1.0, 0.5)) == []
    # x^3 from 0: clean even though f'(0) = 0
    assert artifacts(_cubic(1.0, 0.0, 0.0, 0.0)) == []
    # the paper's variant 1 at n = 45 dips inside the blooming zone
    assert artifacts(fit(45)) == ["non-monotone"]
    # below 8 it does not (SUMMARY: not monotone on [l, 1] for n >= 8)
    assert artifacts(fit(7)) == [] and artifacts(fit(8)) == ["non-monotone"]


def test_artifacts_double_root_at_cutoff_is_clean():
    # a x (x - m)^2 with the cutoff exactly at the double root
    for n in (5, 45, 1e4, 1e5):
        assert artifacts(fit(n, "minzero")) == []


def test_compare_means_are_over_x_not_over_grid_points():
    # dense_grid crowds points near 1; compare() must still report means over
    # [0, 1]. Reference: a plain mean on a fine uniform grid.
    from cubispec.model.fit import fit
    from cubispec.model.metrics import compare
    cubic = fit(45)
    d = compare(cubic)
    x = np.linspace(0.0, 1.0, 2**21 + 1)
    err = np.abs(cubic.unit(x) - x**45)
    assert d["errors"]["mean_abs"] == pytest.approx(err.mean(), rel=2e-3)
    assert d["errors"]["rms"] == pytest.approx(np.sqrt((err**2).mean()), rel=2e-3)


# ---------------------------------------------------------------- in chunks

def _chunks(size, rng):
    """Cut points 0 .. size into runs of whole SUM_BLOCKs (the last ragged)."""
    cuts, at = [0], 0
    while at < size:
        at = min(size, at + SUM_BLOCK * int(rng.integers(1, 4)))
        cuts.append(at)
    return list(zip(cuts[:-1], cuts[1:]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_accumulator_in_chunks_is_bit_identical_and_exact(seed):
    rng = np.random.default_rng(seed)
    size = SUM_BLOCK * 9 + int(rng.integers(1, SUM_BLOCK))
    x = np.sort(rng.random(size))
    n = 45.0
    r, l = 0.97, 0.8
    y = np.clip(x ** n + rng.normal(0, 1e-3, size), 0, None)
    whole = zone_errors(x, y, n, r, l)
    acc = ZoneAccumulator(n, r, l)
    for lo, hi in _chunks(size, rng):
        acc.add(x[lo:hi], y[lo:hi])
    assert acc.result() == whole
    # Ranges measured apart and merged in order: the same errors again.
    parts = [ZoneAccumulator(n, r, l).add(x[lo:hi], y[lo:hi]) for lo, hi in _chunks(size, rng)]
    merged = parts[0]
    for p in parts[1:]:
        merged.extend(p)
    assert merged.result() == whole and merged.count == size
    # Against exact arithmetic: the mean is the correctly rounded mean of the float errors.
    err = [abs(Fraction(float(b)) - Fraction(float(a) ** n)) for a, b in zip(x, y)]
    assert whole.mean_abs == pytest.approx(float(sum(err) / size), rel=1e-12)
    assert whole.total_abs == float(max(err))
    epi = [e for a, e in zip(x, err) if a >= r]
    assert whole.epicentre_abs == float(max(epi))
    assert acc.zone_counts["epicentre"] == len(epi)


def test_accumulator_copy_is_apart_from_its_original():
    rng = np.random.default_rng(4)
    x = np.sort(rng.random(SUM_BLOCK * 3))
    y = x ** 45.0 + 1e-3
    first, second = x[:SUM_BLOCK * 2], x[SUM_BLOCK * 2:]
    acc = ZoneAccumulator(45.0, 0.97, 0.8).add(first, y[:first.size])
    twin = acc.copy()
    assert twin.result() == acc.result()
    # More points into each, different ones: neither sees the other's.
    acc.add(second, y[first.size:])
    twin.add(second, np.zeros(second.size))
    assert acc.result() == zone_errors(x, y, 45.0, 0.97, 0.8)
    assert twin.result() == zone_errors(x, np.concatenate([y[:first.size], np.zeros(second.size)]), 45.0, 0.97, 0.8)
    assert acc.count == twin.count == x.size


def test_accumulator_monotone_across_a_chunk_boundary():
    x = np.linspace(0, 1, 2 * SUM_BLOCK)
    y = x ** 2
    y[SUM_BLOCK] = y[SUM_BLOCK - 1] - 1e-9            # the first point of the second chunk drops
    a = ZoneAccumulator(2, 0.5, 0.25).add(x[:SUM_BLOCK], y[:SUM_BLOCK])
    b = ZoneAccumulator(2, 0.5, 0.25).add(x[SUM_BLOCK:], y[SUM_BLOCK:])
    assert a.monotone and b.monotone and not a.extend(b).result().monotone
    assert not zone_errors(x, y, 2, 0.5, 0.25).monotone


def test_accumulator_refuses_a_ragged_chunk_before_others_and_points_out_of_order():
    x = np.linspace(0, 1, SUM_BLOCK + 10)
    acc = ZoneAccumulator(2, 0.5, 0.25).add(x[:10], x[:10] ** 2)
    with pytest.raises(ValueError, match="multiple of"):
        acc.add(x[10:], x[10:] ** 2)
    acc = ZoneAccumulator(2, 0.5, 0.25).add(x[SUM_BLOCK:], x[SUM_BLOCK:])
    with pytest.raises(ConfigError, match="sorted"):
        acc.add(x[:SUM_BLOCK], x[:SUM_BLOCK])
    with pytest.raises(ValueError, match="no points"):
        ZoneAccumulator(2, 0.5, 0.25).result()


def test_code_errors_equals_zone_errors_on_every_code():
    from cubispec.model.golden import CODE_BLOCK, output_codes
    from cubispec.model.metrics import code_errors
    from cubispec.model.scene import parse_scene, plan
    # 20 bits in: 2^19 + 1 codes to 1.0, three blocks of code_errors
    p = plan(parse_scene('[datapath]\ninput_bits = 20\n[[material]]\nname = "m"\nn = 45\n'))
    (_, cu), cfg = p.cubics[0], p.cfg
    codes = np.arange(cfg.x_sat.one + 1)
    assert codes.size > 2 * CODE_BLOCK
    x = codes / cfg.x_sat.one
    y = output_codes(cfg, p.rom, 0, codes) / cfg.out.one
    fixed, ideal = code_errors(cfg, p.rom, 0, cu.n, cu.r, cu.l, ideal=cu.unit)
    assert fixed == zone_errors(x, y, cu.n, cu.r, cu.l)
    assert ideal == zone_errors(x, cu.unit(x), cu.n, cu.r, cu.l)


def test_an_accumulator_given_x_to_the_n_gives_what_it_computes_itself():
    x = np.arange(2 * 4096) / 8191
    y = np.clip(x ** 45 + 1e-4 * np.sin(50 * x), 0, 1)
    own, given = ZoneAccumulator(45, 0.5, 0.05), ZoneAccumulator(45, 0.5, 0.05)
    own.add(x, y)
    given.add(x, y, ref=x ** 45)
    assert own.result().as_dict() == given.result().as_dict()
    with pytest.raises(ConfigError, match="ref must have the shape"):
        ZoneAccumulator(45, 0.5, 0.05).add(x, y, ref=x[:10])


@pytest.mark.parametrize("n, r, l", [(45, 0.985, 0.94), (5, 0.87, 0.56), (1000, 0.9993, 0.9971)])
def test_add_codes_is_add_bit_for_bit(n, r, l):
    """The accumulator of consecutive codes (no checks, zones as slices)
    against add's (checked, zones as masks), chunk by chunk, on a made-up
    unit's outputs: every field of the result the same float."""
    one = 1 << 14
    codes = np.arange(one + 1)
    x = codes / one
    rng = np.random.default_rng(7)
    y = np.clip(x ** n + rng.normal(0, 1e-3, x.size), 0, 1)
    a, b = ZoneAccumulator(n, r, l), ZoneAccumulator(n, r, l)
    for lo in range(0, x.size, 3 * SUM_BLOCK):
        part = slice(lo, lo + 3 * SUM_BLOCK)
        a.add(x[part], y[part])
        b.add_codes(x[part], y[part], np.power(x[part], float(n)))
    assert a.result().as_dict() == b.result().as_dict()
    assert a.zone_counts == b.zone_counts and a.count == b.count
    assert zone_errors(x, y, n, r, l).as_dict() == b.result().as_dict()
