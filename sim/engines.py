"""One entry point to prove the RTL against the golden model: :func:`simulate`.

Two engines run the same check (every output code equal to
:func:`cubispec.model.golden.evaluate`, in order, under random input gaps and
random output back-pressure, protocol and latency checked):

``"verilator"``
    The generated Verilog in the bulk C++ harness (:mod:`.verilator`);
    millions of vectors per second, for exhaustive proofs.
``"amaranth"``
    The Amaranth component in ``amaranth.sim`` with the Python
    :class:`~.stream.StreamChecker`; thousands of vectors per second, for
    small runs and quick waveforms.

Both end in one :class:`~cubispec.sim.result.SimResult`.
"""

import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from amaranth.hdl import ClockDomain, Elaboratable, Module
from amaranth.sim import Simulator

from ..model.errors import ConfigError
from ..model.golden import output_codes
from ..model.unit import require_spec
from ..hw.pipeline import pipeline
from ..hw.unit import SpecularUnit
from ..hw.vendor import with_sim_model
from ..hw.verilog import verilog_text
from .proof import prove
from .stream import StreamChecker, random_stimulus
from .verilator import build_harness, run_harness

__all__ = ["ENGINES", "expected_codes", "exhaustive_stimulus", "simulate"]

ENGINES = ("verilator", "amaranth")


def expected_codes(cfg, rom, material, x):
    """Golden output codes (:func:`cubispec.model.golden.output_codes`)."""
    return output_codes(cfg, rom, material, x)


def exhaustive_stimulus(cfg, rom, seed=0, shuffle=True):
    """Every input code ``0 .. cfg.x.max_code`` of every material, as
    ``(material, x)`` arrays; in a seeded random order when ``shuffle`` (so
    that consecutive vectors differ in material and code), else x-major with
    the material changing fastest."""
    codes = np.arange(cfg.x.max_code + 1, dtype=np.int64)
    n = len(rom)
    material = np.tile(np.arange(n, dtype=np.int64), codes.size)
    x = np.repeat(codes, n)
    if shuffle:
        order = np.random.default_rng(seed).permutation(x.size)
        material, x = material[order], x[order]
    return material, x


def _check_args(spec, engine, vectors):
    require_spec(spec)
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, not {engine!r}")
    if not isinstance(vectors, (int, np.integer)) or isinstance(vectors, bool) or vectors < 1:
        raise ConfigError(f"vectors must be an integer >= 1, not {vectors!r}")


def simulate(spec, engine="verilator", exhaustive=True, vectors=10_000, seed=0, vcd=None, backpressure=True,
             counter=None, *, valid_prob=1.0, reset_at=(), cache_dir=None, expected=None, zones=None,
             golden_rom=None, workers=None, scheduler=None):
    """Stream vectors through the unit and compare every output with the golden model.

    Parameters
    ----------
    spec : UnitSpec
        The unit, whole (:class:`~cubispec.model.unit.UnitSpec`): the one
        ``cubispec verilog`` writes for the same scene.
    engine : {"verilator", "amaranth"}
    exhaustive : bool
        Every input code of every material (``vectors`` ignored); otherwise
        the edge codes of every material and ``vectors`` random ones. With
        Verilator the proof is streamed in ranges of codes over ``workers``
        processes or a Dask cluster (:func:`.proof.prove`), each range run
        from reset.
    vectors : int
        Random vectors when not exhaustive.
    seed : int
        Seeds the stimulus order and the random handshake.
    vcd : path-like or None
        Write a waveform of the run there (Verilator: a ``--trace`` build;
        of the first range, when exhaustive).
    backpressure : bool
        Drive ``o_ready`` low about a third of the time; otherwise hold it
        high, and (with ``valid_prob == 1``) require every vector to come out
        exactly ``latency`` cycles after it went in, one per cycle.
    counter : callable or None
        ``counter(done, total)`` as vectors are delivered.
    valid_prob : float
        Probability that ``i_valid`` is high in a cycle (random input gaps).
    reset_at : sequence of int
        Cycles at which to reset the unit in mid-stream (vectors in flight
        are lost and sent again); of every range, when exhaustive.
    cache_dir : path-like or None
        Where Verilator builds are cached (``None``: the default cache,
        ``verilator/`` under the one cache root).
    expected : array or None
        Expected codes to compare with instead of the golden model's (for
        testing the checker itself); same order as the stimulus. Not for an
        exhaustive Verilator run, which computes them range by range: give
        ``golden_rom`` there.
    zones : sequence of (n, r, l) or None
        Per material, the zones to measure an exhaustive Verilator run's
        errors with (``measured`` and ``predicted`` of the result).
    golden_rom : Rom or None
        The ROM whose golden codes are expected (default the unit's own;
        another one tests that the proof can fail).
    workers : int or None
        Processes of an exhaustive Verilator run (default every CPU).
    scheduler : str or None
        A Dask scheduler's address to run an exhaustive Verilator proof on.

    Returns
    -------
    cubispec.sim.result.SimResult
        With the unit's latency, ``unit`` (which unit ran: its
        ``multiplier_stages``, ``schedule``, ``prune`` and what was pruned)
        and ``build_seconds`` (emitting and compiling; about 0 when the
        Verilator build was cached).
    """
    _check_args(spec, engine, vectors)

    cfg, rom = spec.cfg, spec.rom
    t_build = time.perf_counter()
    st = pipeline(spec)
    latency = st.latency
    ready_prob = 2.0 / 3.0 if backpressure else 1.0
    exact_timing = not backpressure and valid_prob >= 1.0 and not len(reset_at)
    streamed = exhaustive and engine == "verilator"
    if streamed:
        if expected is not None:
            raise ValueError("an exhaustive Verilator proof computes its expected codes range by range; "
                             "give golden_rom instead of expected")
        res = prove(spec, zones, seed=seed, ready_prob=ready_prob, valid_prob=valid_prob, reset_at=reset_at,
                    golden_rom=golden_rom, vcd=vcd, workers=workers, scheduler=scheduler, counter=counter,
                    cache_dir=cache_dir)
        res = replace(res, build_seconds=time.perf_counter() - t_build - res.seconds)
    else:
        if exhaustive:
            material, x = exhaustive_stimulus(cfg, rom, seed)
        else:
            material, x = random_stimulus(cfg, rom, vectors, seed)
        if expected is None:
            expected = expected_codes(cfg, rom if golden_rom is None else golden_rom, material, x)
        elif np.shape(expected) != np.shape(x):
            raise ValueError(f"expected has shape {np.shape(expected)}, the stimulus {np.shape(x)}")
        if engine == "verilator":
            res = _run_verilator(spec, latency, material, x, expected, seed=seed, vcd=vcd, ready_prob=ready_prob,
                                 valid_prob=valid_prob, reset_at=reset_at, cache_dir=cache_dir, counter=counter,
                                 t_build=t_build)
        else:
            res = _run_amaranth(SpecularUnit(spec), material, x, expected, seed=seed, vcd=vcd,
                                ready_prob=ready_prob, valid_prob=valid_prob, reset_at=reset_at,
                                counter=counter, t_build=t_build)
    res = replace(res, engine=engine, latency=latency, exhaustive=bool(exhaustive), backpressure=bool(backpressure),
                  unit={"multiplier_stages": spec.multiplier_stages, "schedule": spec.schedule,
                        "prune": spec.prune, "pruned": list(st.pruned)})
    if exact_timing and res.protocol_errors == 0 and res.vectors:
        # Ready held high and no gaps: one in and one out per cycle, each after
        # exactly `latency`; every run (range) starts empty.
        total, runs = res.total, res.runs
        if (res.min_latency, res.max_latency) != (latency, latency):
            res = replace(res, protocol_errors=1, protocol_error=(f"with o_ready held high the latency was "
                                                                  f"{res.min_latency}..{res.max_latency} cycles, "
                                                                  f"not {latency}"))
        elif res.cycles != total + latency * runs:
            res = replace(res, protocol_errors=1, protocol_error=(f"{total} vectors in {runs} run(s) took "
                                                                  f"{res.cycles} cycles with o_ready held high, "
                                                                  f"not {total + latency * runs}"))
    return res


def _run_verilator(spec, latency, material, x, expected, *, seed, vcd, ready_prob, valid_prob, reset_at,
                   cache_dir, counter, t_build):
    if any(int(v) < 0 or int(v) >= 1 << 64 for v in (np.min(expected), np.max(expected))):
        raise ConfigError("the Verilator harness compares output codes of at most 64 bits")
    with tempfile.TemporaryDirectory(prefix="cubispec-v-") as tmp:
        src = Path(tmp) / "specular.v"
        src.write_text(with_sim_model(spec, verilog_text(spec)))
        binary = build_harness(src, len(spec.rom), spec.cfg.x.width, spec.cfg.out.width, trace=vcd is not None,
                               cache_dir=cache_dir, user_bits=spec.user_bits)
    build_seconds = time.perf_counter() - t_build
    res = run_harness(binary, material, x, np.asarray(expected, dtype=np.uint64), seed=seed,
                      ready_prob=ready_prob, valid_prob=valid_prob, latency=latency, reset_at=reset_at,
                      vcd=vcd, counter=counter)
    return replace(res, build_seconds=build_seconds)


def _run_amaranth(unit, material, x, expected, *, seed, vcd, ready_prob, valid_prob, reset_at, counter,
                  t_build, reset_cycles=2, stall_limit=100_000):
    class Top(Elaboratable):
        """The unit with its `sync` domain made explicit, so that the bench can drive reset."""

        def __init__(self):
            self.cd = ClockDomain("sync")

        def elaborate(self, platform):
            m = Module()
            m.domains.sync = self.cd
            m.submodules.unit = unit
            return m

    top = Top()

    checker = StreamChecker(material, x, expected, latency=unit.latency, user_bits=unit.user_bits)
    rng = np.random.default_rng(seed)
    has_material = unit.has_rom
    resets = sorted(int(c) for c in reset_at)
    step = max(1, checker.total // 100)

    async def bench(ctx):
        rst = top.cd.rst
        # Power-on reset with both sides idle.
        ctx.set(rst, 1)
        for _ in range(reset_cycles):
            await ctx.tick()
        ctx.set(rst, 0)
        reset_left, next_reset, last_done, idle = 0, 0, 0, 0
        while not checker.done:
            if reset_left == 0 and next_reset < len(resets) and checker.cycles >= resets[next_reset]:
                reset_left = reset_cycles
                # Resets scheduled inside this one merge with it.
                while next_reset < len(resets) and resets[next_reset] < checker.cycles + reset_cycles:
                    next_reset += 1
            in_reset = reset_left > 0
            vec = checker.current()
            valid = (not in_reset) and vec is not None and rng.random() < valid_prob
            ready = rng.random() < ready_prob
            ctx.set(rst, in_reset)
            if vec is not None:
                ctx.set(unit.i.payload.x, vec[1])
                if has_material:
                    ctx.set(unit.i.payload.material, vec[0])
                if unit.user_bits:
                    ctx.set(unit.i.payload.user, checker.current_user())
            ctx.set(unit.i.valid, valid)
            ctx.set(unit.o.ready, ready)
            before = (checker.in_idx, checker.out_idx)
            checker.cycle(rst=in_reset, i_valid=valid, i_ready=ctx.get(unit.i.ready),
                          o_valid=ctx.get(unit.o.valid), o_ready=ready, o_y=ctx.get(unit.o.payload.y),
                          o_user=ctx.get(unit.o.payload.user) if unit.user_bits else 0)
            if in_reset:
                reset_left -= 1
            idle = 0 if (in_reset or (checker.in_idx, checker.out_idx) != before) else idle + 1
            if idle > stall_limit:
                checker._protocol(f"no handshake for {stall_limit} cycles (stalled)")
                break
            if counter is not None and checker.out_idx - last_done >= step:
                last_done = checker.out_idx
                counter(checker.out_idx, checker.total)
            await ctx.tick()
        ctx.set(unit.i.valid, 0)

    sim = Simulator(top)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    build_seconds = time.perf_counter() - t_build
    t0 = time.perf_counter()
    if vcd is not None:
        with sim.write_vcd(str(vcd)):
            sim.run()
    else:
        sim.run()
    seconds = time.perf_counter() - t0
    if counter is not None:
        counter(checker.out_idx, checker.total)
    return checker.result("amaranth", seconds, build_seconds=build_seconds)
