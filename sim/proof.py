"""The exhaustive proof, streamed: every input code of every material, range by range.

The input codes ``0 .. cfg.x.max_code`` are cut into ranges (:func:`code_ranges`);
a range holds every material's vectors for its codes. Each range is one job
(:func:`run_range`): the golden model's codes for its vectors, one run of the
bulk Verilator harness (:mod:`.verilator`) with random input gaps and random
back-pressure over them in a seeded random order, and the zone errors of what
the unit delivered and of what the golden model predicted
(:class:`~cubispec.model.metrics.ZoneAccumulator`). Memory is that of one
range per worker, whatever the input width.

:func:`prove` runs the jobs in this process, on local worker processes, or on
a Dask cluster (``scheduler``: the engine the sweeps use), and merges their
verdicts in code order into one :class:`~cubispec.sim.result.SimResult`.
The ranges start at multiples of :data:`~cubispec.model.metrics.SUM_BLOCK`
codes, so the merged errors are
bit-identical to :func:`cubispec.model.metrics.code_errors` of the whole
range, whatever the number of ranges or workers.
"""

import ctypes
import functools
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model.baselines import exact
from ..model.errors import ConfigError
from ..model.golden import output_codes
from ..model.metrics import SUM_BLOCK, ZoneAccumulator
from .result import SimResult
from .verilator import HarnessLibrary, build_harness, start_harness

__all__ = ["RANGE_VECTORS", "ProofJob", "code_ranges", "run_range", "prove"]

#: The most vectors in one range: about 200 MB of golden-model arrays,
#: stimulus and outputs per worker at a time.
RANGE_VECTORS = 1 << 20

#: Ranges per worker process (at least, when the codes allow): the slowest
#: worker's last range is then a small part of the run. A proof in this
#: process cuts its codes only into ranges of at most :data:`RANGE_VECTORS`:
#: each range costs a harness job's setup and the golden model's fixed work
#: again (about a millisecond each: a tenth of a 2^16-vector proof).
RANGES_PER_WORKER = 4

#: The most vectors a proof runs in this process unless more workers are
#: asked for: starting worker processes (about a second) costs more than
#: they save.
SMALL_PROOF = 1 << 20


@dataclass(frozen=True)
class ProofJob:
    """Everything a worker needs to prove one range, picklable.

    Attributes
    ----------
    spec : UnitSpec
        The unit, whole.
    verilog : str
        Its Verilog (``hw.verilog.verilog_text(spec)``); a worker builds, or
        finds in its cache, the harness of exactly this text.
    latency : int
        The unit's latency in cycles: a vector delivered sooner fails.
    zones : tuple of (n, r, l) or None
        Per material, the exponent and zone bounds its errors are measured
        with (``None``: the outputs are checked, not measured).
    seed : int
        Seeds every range's vector order and handshake (with the range's index).
    ready_prob, valid_prob : float
        Probabilities of ``o_ready`` and ``i_valid`` per cycle.
    reset_at : tuple of int
        Cycles of every range's run at which the unit is reset mid-stream.
    golden_rom : Rom or None
        The ROM whose golden codes are expected (``None``: the unit's own;
        another one tests that the proof can fail).
    vcd : str or None
        Write the waveform of the first range there.
    cache_dir : str or None
        Where harness builds are cached (``None``: the default cache,
        :func:`~cubispec.sim.verilator.default_cache_dir`, of the worker's machine).
    netlist : tuple of str or None
        ``None``: the unit's own Verilog (:attr:`verilog`). Else the paths of
        other Verilog to prove in its place, as the worker's machine reads
        them: first a design whose top module is ``specular`` with the
        unit's ports (a synthesised netlist, :mod:`cubispec.sim.netlist`),
        then its simulation model files. They are built as one text (so
        that the build cache keys on every file's content), each file's
        folder on the include path.
    """

    spec: object
    verilog: str
    latency: int
    zones: tuple | None
    seed: int = 0
    ready_prob: float = 2.0 / 3.0
    valid_prob: float = 1.0
    reset_at: tuple = ()
    golden_rom: object = None
    vcd: str | None = None
    cache_dir: str | None = None
    netlist: tuple | None = None


def code_ranges(max_code, n_materials, workers=1, range_vectors=RANGE_VECTORS, per_worker=RANGES_PER_WORKER):
    """``[(lo, hi), ...]``: the input codes ``0 .. max_code`` in ranges.

    Every range but the last holds a multiple of
    :data:`~cubispec.model.metrics.SUM_BLOCK` codes, at most
    ``range_vectors`` vectors (codes times materials, but never fewer than
    one block of codes), and there are at least ``per_worker * workers``
    ranges when the codes allow.
    """
    codes = max_code + 1
    most = max(SUM_BLOCK, range_vectors // n_materials // SUM_BLOCK * SUM_BLOCK)
    share = -(-codes // (per_worker * max(1, workers)))
    size = min(most, max(SUM_BLOCK, -(-share // SUM_BLOCK) * SUM_BLOCK))
    return [(lo, min(lo + size, codes)) for lo in range(0, codes, size)]


# A worker builds a unit's harness once and keeps its path (the build cache
# would find it again, at the cost of hashing the Verilog per range).
_BINARIES = {}


def _binary(job, trace):
    # The netlist's files by content: a file rewritten in place is another design.
    files = [Path(f) for f in job.netlist or ()]
    texts = tuple(f.read_text() for f in files)
    key = (job.verilog, texts, trace, job.cache_dir)
    if key not in _BINARIES:
        with tempfile.TemporaryDirectory(prefix="cubispec-proof-") as tmp:
            src = Path(tmp) / "specular.v"
            src.write_text(job.verilog if job.netlist is None else "\n".join(texts))
            spec = job.spec
            _BINARIES[key] = build_harness(src, len(spec.rom), spec.cfg.x.width, spec.cfg.out.width,
                                           trace=trace, user_bits=spec.user_bits, cache_dir=job.cache_dir,
                                           extra_verilator_args=_netlist_args(files, texts))
    return _BINARIES[key]


def _netlist_args(files, texts):
    """Verilator's options for a netlist's files: the folder of each file
    that includes others on the include path (only those: a folder is part
    of the build's cache key); one output file, since the wheel's
    verilated.mk leaves CFG_CXXFLAGS_PCH_I empty and a design big enough to
    be split into several C++ files then fails to compile; no DFG optimisation
    (-fno-dfg), which mis-simulated a Yosys ECP5 netlist that Icarus and
    Verilator -O0 run right (docs/synthesis.md; reduced to 28 lines in
    docs/bugs/verilator-dfg/)."""
    if not files:
        return ()
    folders = dict.fromkeys(str(f.resolve().parent) for f, t in zip(files, texts) if "`include" in t)
    return ("--output-split", "0", "-fno-dfg", *(f"-I{d}" for d in folders))


@functools.cache
def _keep_freed_memory():
    """Keep what the process frees below 32 MB for its next allocations
    (glibc's mallopt: such blocks from the heap, the heap never trimmed).

    A range's arrays are freed and allocated again for the next range; a
    page the system hands out afresh costs about 10 us on some virtual
    machines (here: a twentieth of the proof's time at 2^24 codes), more than
    the vectors it holds take to compute. Elsewhere than glibc, nothing.
    Once per process: the settings stay."""
    if sys.platform != "linux":
        return
    mallopt = getattr(ctypes.CDLL(None), "mallopt", None)
    if mallopt is not None:
        mallopt(-3, 32 << 20)           # M_MMAP_THRESHOLD: the most glibc takes
        mallopt(-1, 2 ** 31 - 1)        # M_TRIM_THRESHOLD


@functools.cache
def _library(binary):
    """The unit's harness loaded into this worker's process, once (a library
    is never unloaded: a model's code is a few hundred kB)."""
    return HarnessLibrary(binary)


def run_range(job, index, lo, hi, first_vector=0):
    """Prove the codes ``lo .. hi - 1`` of every material.

    ``first_vector`` is the number of vectors in the ranges before this one:
    the first mismatch counts vectors and positions from the start of the
    whole proof (ranges in code order, each range in its streamed order).

    Returns
    -------
    SimResult
        The harness run's, with ``ranges`` its one range (codes, vectors,
        seconds, host), and ``measured`` and ``predicted`` per material the
        accumulators of the range's codes ``<= 1.0`` (``None`` when the run
        did not deliver every vector or the job measures nothing).
    """
    _keep_freed_memory()                # in a worker's process: its first range
    return _finish(_start(job, index, _golden(job, lo, hi)), first_vector)


def _golden(job, lo, hi):
    """``(codes, expected)``: the range's codes and the golden model's output
    codes of its vectors, x-major with the material changing fastest
    (material m's codes are every nm-th vector, in increasing order)."""
    spec = job.spec
    cfg, nm = spec.cfg, len(spec.rom)
    codes = np.arange(lo, hi, dtype=np.int64)
    # Each material's golden codes come from its own run of codes (one ROM
    # word for all: no gathers); the codes above 1.0 are the golden model's
    # code at 1.0 (its first step saturates them to it): the last of the
    # run's when the run reaches 1.0, else evaluated once.
    rom = spec.rom if job.golden_rom is None else job.golden_rom
    one = cfg.x_sat.one
    below = codes[codes <= one]
    expected = np.empty(codes.size * nm, dtype=np.int64)
    for m in range(nm):
        col = output_codes(cfg, rom, m, below)
        top = col if below.size else output_codes(cfg, rom, m, np.array([one], dtype=np.int64))
        if col.dtype == object or top.dtype == object:
            raise ConfigError("the Verilator harness compares output codes of at most 64 bits")
        expected[m::nm][:below.size] = col
        expected[m::nm][below.size:] = top[-1:] if below.size < codes.size else col[:0]
    return codes, expected


def _start(job, index, golden):
    """The range's harness run, started: ``(job, index, codes, expected, run)``."""
    codes, expected = golden
    trace = job.vcd is not None and index == 0
    # The harness streams the range in a random order it draws from the
    # seed (a Fisher-Yates permutation) and gives the outputs back in this
    # order; the range's inputs are implied by it (x-major, material fastest).
    binary = _binary(job, trace)
    run = start_harness(binary if trace else _library(binary), None, None, expected.view(np.uint64),
                        first=int(codes[0]), seed=job.seed + index, ready_prob=job.ready_prob,
                        valid_prob=job.valid_prob, latency=job.latency, reset_at=job.reset_at,
                        vcd=job.vcd if trace else None, outputs=True, shuffle=_order_seed(job.seed, index))
    return job, index, codes, expected, run


def _finish(started, first_vector):
    """:func:`run_range`'s result of a started range."""
    job, index, codes, expected, run = started
    cfg = job.spec.cfg
    # While the harness simulates: the golden model's own errors.
    predicted = None if job.zones is None else _accumulate(cfg, job.zones, codes, expected)[0]
    r = run.result()
    first = r.first_mismatch
    if first is not None:
        first = replace(first, index=first_vector + first.index, position=first_vector + first.position)
    measured = None
    if predicted is not None and r.vectors == expected.size and r.outputs is not None \
            and r.outputs.size == expected.size:
        if np.array_equal(r.outputs.view(np.int64), expected):
            # Every output is its golden code (checked here again, apart from
            # the harness): the errors of the outputs are those of the codes.
            measured = tuple(acc.copy() for acc in predicted)
        else:
            measured = _accumulate(cfg, job.zones, codes, r.outputs)[0]
    if measured is None:
        predicted = None
    # The outputs stay here: a worker sends back the verdict and the errors.
    return replace(r, first_mismatch=first, measured=measured, predicted=predicted, outputs=None,
                   ranges=({"lo": int(codes[0]), "hi": int(codes[-1]) + 1, "vectors": r.vectors,
                            "seconds": r.seconds, "cpu_seconds": r.cpu_seconds, "host": os.uname().nodename},))


def _in_order(job, ranges, before):
    """:func:`run_range` of every range in this process, in order, with the
    next range's golden codes computed while the harness runs this one
    (one harness at a time: one core for it, the rest of the work beside)."""
    golden = _golden(job, *ranges[0]) if ranges else None
    for i in range(len(ranges)):
        started = _start(job, i, golden)
        golden = _golden(job, *ranges[i + 1]) if i + 1 < len(ranges) else None
        yield _finish(started, int(before[i]))




def _order_seed(seed, index):
    """The seed of range ``index``'s streamed order (apart from its handshake's,
    ``seed + index``): splitmix64's mix of the two, in Python integers (numpy's
    SeedSequence took 21 ms the first time in a process, its import, twice
    the loop's time at 2^16 vectors)."""
    mask = (1 << 64) - 1
    z = ((seed & mask) * 0x9E3779B97F4A7C15 + index + 1) & mask
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
    return z ^ (z >> 31)


def _accumulate(cfg, zones, codes, *outputs):
    """For each array of ``outputs`` (x-major, material fastest), per
    material, the accumulator of its values at the codes ``<= 1.0`` among
    ``codes``; ``x^n`` is computed once for them all."""
    one, nm = cfg.x_sat.one, len(zones)
    k = int(np.count_nonzero(codes <= one))
    x = codes[:k] / one
    out = [[] for _ in outputs]
    for m, (n, r, l) in enumerate(zones):
        ref = exact(x, n) if k else None
        for accs, y in zip(out, outputs):
            acc = ZoneAccumulator(n, r, l)
            if k:
                acc.add_codes(x, y[m::nm][:k].astype(np.float64) / cfg.out.one, ref)
            accs.append(acc)
    return tuple(tuple(accs) for accs in out)


def _pool(workers, scheduler):
    """``(submit, close, completed)`` for the chosen place to run ranges:
    ``submit(job, index, lo, hi, first_vector)`` gives a future,
    ``completed(futures)`` yields them as they finish; ``submit`` is
    ``None`` when the ranges run in this process."""
    if scheduler is not None:
        try:
            # Dask is optional (a dev extra; 0.35 s to import): only --scheduler needs it.
            from distributed import Client
        except ImportError:
            raise ConfigError("--scheduler needs Dask's distributed package (pip install distributed)") from None
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as e:
            raise ConfigError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there ({e})") from None
        return (lambda *a: client.submit(run_range, *a, pure=False)), client.close, _dask_done
    if workers == 1:
        return None, (lambda: None), None
    # Workers come from a fork server, not a fork of this process: a fork
    # of a process with threads (a test runner's, a GUI's) can deadlock.
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload([__name__])
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    return (lambda *a: pool.submit(run_range, *a)), (lambda: pool.shutdown(cancel_futures=True)), as_completed


def _dask_done(futures):
    from distributed import as_completed as dask_completed  # optional, as in _pool
    return dask_completed(futures)


def prove(spec, zones, *, seed=0, ready_prob=2.0 / 3.0, valid_prob=1.0, reset_at=(), golden_rom=None,
          vcd=None, workers=None, scheduler=None, counter=None, range_vectors=RANGE_VECTORS, cache_dir=None,
          netlist=None):
    """Prove every input code of every material of ``spec`` in the Verilator harness.

    Parameters
    ----------
    spec : UnitSpec
    zones : sequence of (n, r, l) or None
        Per material, the exponent and zones its errors are measured with
        (``None``: not measured).
    seed, ready_prob, valid_prob, reset_at, golden_rom, vcd
        As in :class:`ProofJob`.
    workers : int or None
        Local worker processes (1 runs in this process). The default is every
        CPU, or 1 for a proof of at most :data:`SMALL_PROOF` vectors.
        Ignored with ``scheduler``.
    scheduler : str or None
        Address of a Dask scheduler (``tcp://host:port``): the ranges run on
        its workers, each of which builds (or finds in its own cache) the
        harness of the unit's Verilog.
    counter : callable or None
        ``counter(done, total)`` in vectors, as ranges complete.
    range_vectors : int
        The most vectors per range (:func:`code_ranges`).
    cache_dir : path-like or None
        Where harness builds are cached (``None``: the default cache,
        ``verilator/`` under the one cache root).
    netlist : sequence of path-like or None
        As in :class:`ProofJob`: other Verilog proven through the unit's
        ports in its place (``None``: the unit's own).

    Returns
    -------
    SimResult
        Of engine ``"verilator"``, every range merged in code order:
        ``seconds`` is the wall time of running the ranges and
        ``build_seconds`` that of the build (or of finding it); ``measured``
        and ``predicted`` are per material the
        :class:`~cubispec.model.metrics.ZoneErrors` of the unit's outputs
        and of the golden model's on every code ``0 .. 1.0`` (``None``
        when a range did not deliver every vector); ``ranges`` lists every
        range's codes, vectors, seconds and host; ``workers`` the local
        processes used (``None`` on a Dask cluster). The unit's latency,
        and the rest of what :func:`~cubispec.sim.engines.simulate` reports,
        are its to add.

    Notes
    -----
    From the first proof on, the process keeps the memory it frees for its
    next allocations (:func:`_keep_freed_memory`): its resident size stays
    at its peak, about that of one range.
    """
    # Not at module top: the workers import this module for run_range (the
    # forkserver preloads it, Dask workers unpickle it) and need neither
    # Amaranth nor the Verilog writer (0.2 s and 9 MB more per worker; their
    # memory is what docs/proof.md measures).
    from ..hw.pipeline import pipeline
    from ..hw.vendor import with_sim_model
    from ..hw.verilog import verilog_text
    if workers is None:
        small = (spec.cfg.x.max_code + 1) * len(spec.rom) <= SMALL_PROOF
        workers = 1 if small else (os.cpu_count() or 1)
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ConfigError(f"workers must be an integer >= 1, not {workers!r}")
    nm = len(spec.rom)
    if zones is not None and len(zones) != nm:
        raise ValueError(f"zones must give one (n, r, l) per material ({nm}), not {len(zones)}")
    job = ProofJob(spec=spec, verilog=with_sim_model(spec, verilog_text(spec)), latency=pipeline(spec).latency,
                   zones=None if zones is None else tuple(tuple(map(float, z)) for z in zones),
                   seed=int(seed), ready_prob=float(ready_prob), valid_prob=float(valid_prob),
                   reset_at=tuple(int(c) for c in reset_at), golden_rom=golden_rom,
                   vcd=None if vcd is None else str(Path(vcd).resolve()),
                   cache_dir=None if cache_dir is None else str(cache_dir),
                   netlist=None if netlist is None else tuple(str(Path(f).resolve()) for f in netlist))
    _keep_freed_memory()
    t0 = time.perf_counter()
    _binary(job, vcd is not None)          # build here first: a broken build fails once, not per range
    build_seconds = time.perf_counter() - t0
    submit, close, completed = _pool(workers, scheduler)
    # The pool decides whether the ranges run in this process (submit None).
    ranges = code_ranges(spec.cfg.x.max_code, nm, workers if scheduler is None else 1, range_vectors,
                         per_worker=1 if submit is None else RANGES_PER_WORKER)
    before = np.cumsum([0] + [(hi - lo) * nm for lo, hi in ranges])
    total = int(before[-1])
    results, done = [], 0
    if counter is not None:
        counter(0, total)
    t1 = time.perf_counter()
    try:
        if submit is None:
            stream = _in_order(job, ranges, before)
        else:
            futures = [submit(job, i, lo, hi, int(before[i])) for i, (lo, hi) in enumerate(ranges)]
            stream = (f.result() for f in completed(futures))
        for res in stream:
            results.append(res)
            done += res.total
            if counter is not None:
                counter(done, total)
    finally:
        close()
    seconds = time.perf_counter() - t1
    return _merge(job, sorted(results, key=lambda r: r.ranges[0]["lo"]), total, seconds, build_seconds,
                  None if scheduler else workers, scheduler)


def _merge(job, results, total, seconds, build_seconds, workers, scheduler):
    first = next((r.first_mismatch for r in results if r.first_mismatch is not None), None)
    proto = next((r.protocol_error for r in results if r.protocol_error), None)
    lat = [r.min_latency for r in results if r.min_latency is not None]
    lat_hi = [r.max_latency for r in results if r.max_latency is not None]
    whole = bool(results) and all(r.measured is not None for r in results)
    measured = predicted = None
    if whole:
        measured, predicted = (tuple(_chain(getattr(r, side)[m] for r in results).result()
                                     for m in range(len(results[0].measured)))
                               for side in ("measured", "predicted"))
    return SimResult(engine="verilator", vectors=sum(r.vectors for r in results), total=total,
                     mismatches=sum(r.mismatches for r in results), first_mismatch=first,
                     cycles=sum(r.cycles for r in results), seconds=seconds,
                     min_latency=min(lat) if lat else None, max_latency=max(lat_hi) if lat_hi else None,
                     protocol_errors=sum(r.protocol_errors for r in results), protocol_error=proto,
                     resets=sum(r.resets for r in results),
                     resent_after_reset=sum(r.resent_after_reset for r in results),
                     latency=job.latency, backpressure=job.ready_prob < 1.0, build_seconds=build_seconds,
                     runs=len(results), ranges=tuple(g for r in results for g in r.ranges),
                     workers=workers, scheduler=scheduler, measured=measured, predicted=predicted)


def _chain(accumulators):
    accumulators = iter(accumulators)
    whole = next(accumulators)
    for acc in accumulators:
        whole.extend(acc)
    return whole
