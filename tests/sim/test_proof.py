"""The streamed exhaustive proof (sim/proof.py): ranges that cover every code
once, errors that do not depend on the ranges or the workers, a first mismatch
named in the whole proof's order, bounded memory, and a Dask cluster."""

import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from cubispec.analysis.measure import material_rows
from cubispec.model.errors import ConfigError
from cubispec.model.metrics import SUM_BLOCK
from cubispec.model.rom import Rom
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.engines import exhaustive_stimulus, expected_codes
from cubispec.sim.proof import RANGES_PER_WORKER, _order_seed, code_ranges, prove

SCENE = ('[datapath]\ninput_bits = {bits}\noutput_bits = 12\n[hardware]\nmultiplier_stages = 2\n'
         '[[material]]\nname = "a"\nn = 45\n[[material]]\nname = "b"\nn = 5\n[[material]]\nname = "c"\nn = 900\n')


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("verilator")


@pytest.fixture(scope="module")
def three():
    return plan(parse_scene(SCENE.format(bits=15), "p.toml"))


def _zones(p):
    return [(c.n, c.r, c.l) for _, c in p.cubics]


@pytest.mark.parametrize("max_code, materials, workers, most", [
    (2 ** 16 - 1, 5, 2, 1 << 20), (2 ** 16 - 1, 1, 1, 1 << 14), (999, 3, 2, 1 << 20),
    (2 ** 24 - 1, 2, 2, 1 << 20), (2 ** 13 - 1, 7, 8, 100)])
def test_code_ranges_cover_every_code_once_in_whole_blocks(max_code, materials, workers, most):
    ranges = code_ranges(max_code, materials, workers, most)
    assert ranges[0][0] == 0 and ranges[-1][1] == max_code + 1
    assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))
    assert all(lo % SUM_BLOCK == 0 for lo, _ in ranges)
    assert all((hi - lo) * materials <= max(most, SUM_BLOCK * materials) for lo, hi in ranges)
    if (max_code + 1) // SUM_BLOCK >= RANGES_PER_WORKER * workers and most >= SUM_BLOCK * materials * 64:
        assert len(ranges) >= RANGES_PER_WORKER * workers


def test_a_proof_in_process_cuts_its_codes_only_at_the_range_size():
    # One worker in this process: no ranges to balance, one per RANGE_VECTORS.
    assert code_ranges(2 ** 16 - 1, 5, 1, 1 << 20, per_worker=1) == [(0, 2 ** 16)]
    ranges = code_ranges(2 ** 20 - 1, 3, 1, 1 << 20, per_worker=1)
    assert len(ranges) == 4 and all((hi - lo) * 3 <= 1 << 20 for lo, hi in ranges)
    assert len(code_ranges(2 ** 16 - 1, 5, 1, 1 << 20)) == RANGES_PER_WORKER


def test_every_range_of_every_seed_draws_its_own_order():
    """The orders' seeds: one 64-bit value per (seed, range), none repeated
    over a grid of seeds (negative and past 63 bits too) and ranges."""
    seeds = [*range(-3, 40), 2 ** 63 + 1]
    drawn = [_order_seed(seed, index) for seed in seeds for index in range(300)]
    assert len(set(drawn)) == len(drawn) and all(0 <= v < 2 ** 64 for v in drawn)
    assert _order_seed(7, 3) == _order_seed(7, 3)


def test_errors_do_not_depend_on_ranges_or_workers(three, cache):
    rows = material_rows(three)
    runs = [prove(three.unit, _zones(three), seed=3, workers=w, range_vectors=v, cache_dir=cache)
            for w, v in ((1, 1 << 20), (1, 3 * SUM_BLOCK), (2, 1 << 20), (2, 3 * SUM_BLOCK))]
    assert [r.runs for r in runs] == [1, 8, 8, 8]     # 2^15 codes: 8 blocks of 4096
    for r in runs:
        assert r.vectors == r.total == 3 * 2 ** 15 and r.mismatches == 0 and r.protocol_errors == 0
        assert [e.as_dict() for e in r.measured] == [e.as_dict() for e in r.predicted] == [x["errors"] for x in rows]
        covered = sorted((g["lo"], g["hi"]) for g in r.ranges)
        assert covered[0][0] == 0 and covered[-1][1] == 2 ** 15
        assert sum(g["vectors"] for g in r.ranges) == r.vectors


def test_a_mismatch_in_a_late_range_is_named_in_the_whole_proofs_order(three, cache):
    """Material c's ROM word as the golden side sees it differs in c: the
    first mismatch of the proof lies in the first range that holds a
    differing vector (within a range the order is shuffled), and its index
    counts every vector of the ranges before it."""
    good = three.rom
    codes = list(good.materials)
    codes[2] = replace(codes[2], c=codes[2].c + 3)
    wrong = Rom(good.cfg, tuple(codes))
    material, x = exhaustive_stimulus(three.cfg, good, shuffle=False)
    differ = expected_codes(three.cfg, wrong, material, x) != expected_codes(three.cfg, good, material, x)
    first_code = int(x[np.flatnonzero(differ)[0]])
    r = prove(three.unit, _zones(three), golden_rom=wrong, workers=2, range_vectors=3 * SUM_BLOCK, cache_dir=cache)
    assert r.mismatches == int(np.count_nonzero(differ))
    m = r.first_mismatch
    start = next(g for g in sorted(r.ranges, key=lambda g: g["lo"]) if g["lo"] <= first_code < g["hi"])
    assert m.material == 2 and start["lo"] <= m.x < start["hi"] and differ[m.x * 3 + 2]
    assert start["lo"] > 0 and m.expected != m.got
    before = sum(g["vectors"] for g in r.ranges if g["hi"] <= start["lo"])
    assert before <= m.index < before + start["vectors"]
    assert r.measured[:2] == r.predicted[:2] and r.measured[2] != r.predicted[2]


def test_memory_stays_bounded_whatever_the_width(cache):
    """2^20 vectors in ranges of 2^15: this process holds the arrays of one
    range at a time (numpy reports its allocations to tracemalloc), less
    than the whole stimulus's x and expected codes alone (2^20 x 16 bytes)."""
    p = plan(parse_scene('[datapath]\ninput_bits = 20\n[[material]]\nname = "m"\nn = 300\n', "w.toml"))
    prove(p.unit, None, workers=1, range_vectors=1 << 12, cache_dir=cache)       # build outside the count
    tracemalloc.start()
    try:
        r = prove(p.unit, _zones(p), workers=1, range_vectors=1 << 15, cache_dir=cache)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert r.vectors == 1 << 20 and r.mismatches == 0 and r.runs == 32
    assert peak < (1 << 20) * 16, peak
    assert r.measured[0].as_dict() == material_rows(p)[0]["errors"]


def test_on_a_dask_local_cluster(three, cache):
    from distributed import LocalCluster     # in the lock: missing is a failure, not a skip
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        r = prove(three.unit, _zones(three), seed=3, scheduler=lc.scheduler_address, cache_dir=cache)
    local = prove(three.unit, _zones(three), seed=3, workers=1, cache_dir=cache)
    assert r.scheduler == lc.scheduler_address and r.vectors == r.total == local.total
    assert r.mismatches == 0 and r.measured == local.measured
    assert len({g["host"] for g in r.ranges}) >= 1


def test_a_scheduler_nobody_listens_on_is_one_clear_error(three, cache):
    with pytest.raises(ConfigError, match="cannot reach a Dask scheduler"):
        prove(three.unit, None, scheduler="tcp://127.0.0.1:9", cache_dir=cache)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_workers_must_be_a_positive_integer(three, bad):
    with pytest.raises(ConfigError, match="workers must be an integer >= 1"):
        prove(three.unit, None, workers=bad)
