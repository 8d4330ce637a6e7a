"""cocotb + Verilator bench of the generated ``specular`` Verilog.

This module is both the cocotb test module (its ``@cocotb.test`` coroutines
run inside the simulator) and, through :func:`run_cocotb`, the Python function
that emits the Verilog, builds it with ``cocotb_tools.runner`` (Verilator),
runs the tests and reads their verdict from the results XML.

The bench knows nothing of the model: :func:`run_cocotb` writes the stimulus
and the golden model's expected codes, the latency and the manifest's path to
a JSON file named by the environment variable ``CUBISPEC_COCOTB_DATA``. The
bench writes what it measured (vectors, cycles, seconds per test) to the JSON
file named by ``CUBISPEC_COCOTB_REPORT``.

Tests
-----
``stream_random_handshake``
    The ports and widths of the manifest are those of the module. Every vector (the edge codes of every material - 0, the cutoff code and
    its neighbours, 1.0 and its neighbours, codes above 1.0 up to the largest
    - then random ones) under random ``i_valid`` and random ``o_ready``
    (low about a third of the time), with a reset in mid-stream while vectors
    are in flight; every output compared with the golden code in order, and
    nothing from before the reset may come out after it.
``full_throughput``
    ``o_ready`` held high and ``i_valid`` always high: the unit accepts one
    vector per cycle, the first result comes out exactly ``latency`` cycles
    after the first input and then one per cycle (checked by cycle count).
``reset_flushes_pipeline``
    The pipeline filled and stalled, then reset: ``o_valid`` stays low after
    the reset until new vectors have gone through, which then come out right.
``angle_sweep``
    Angles, not codes: ``gamma`` from 0 to 90 degrees in fine steps, ``x =
    cos(gamma)`` rounded to the input format, every material. Every simulated
    output is compared with ``cos(gamma)^n`` within the unit's error budget
    (``docs/fixed-point.md``, "The error budget against cos^n"); the largest
    error and its angle are reported per material.
"""

import json
import math
import os
import random
import shutil
import subprocess
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, ReadOnly
from cocotb_tools.check_results import get_results
from cocotb_tools.runner import get_runner

from ..model.golden import output_codes
from ..model.metrics import cos_power_bound
from ..tools.files import cache_root, content_key, parts_key
from .stream import StreamChecker, random_stimulus
from .toolchain import verilator_env, verilator_version

__all__ = ["DATA_ENV", "REPORT_ENV", "CocotbResult", "run_cocotb"]

DATA_ENV = "CUBISPEC_COCOTB_DATA"
REPORT_ENV = "CUBISPEC_COCOTB_REPORT"
RESET_CYCLES = 2
# The PyPI wheel's verilated.mk leaves CFG_CXXFLAGS_PCH_I (the compiler's
# "include this precompiled header" flag) empty, so a model that Verilator
# splits into several files fails to compile ("Vtop__pch.h.fast: linker input
# file not found"); g++'s flag is -include.
COCOTB_MAKE_OPTIONS = ("OPT_FAST=-O0", "OPT_SLOW=-O0", "OPT_GLOBAL=-O0", "CFG_CXXFLAGS_PCH_I=-include")
STALL_LIMIT = 10_000


# ---------------------------------------------------------------------------
# The bench (runs inside the simulator)
# ---------------------------------------------------------------------------

def _data():
    """The bench's data, checked against the manifest written beside the Verilog."""
    path = os.environ.get(DATA_ENV)
    if not path:
        raise RuntimeError(f"the bench needs its data file named in ${DATA_ENV}")
    with open(path) as f:
        data = json.load(f)
    with open(data["manifest"]) as f:
        manifest = json.load(f)
    assert manifest["latency"] == data["latency"], (manifest["latency"], data["latency"])
    assert ("i_material" in manifest["ports"]) == data["has_material"]
    assert len(manifest["materials"]) == data["n_materials"]
    data["ports"] = manifest["ports"]
    return data


def _check_ports(dut, data):
    """Every port of the manifest is on the module, with the manifest's width."""
    for name, port in data["ports"].items():
        assert hasattr(dut, name), f"the manifest lists port {name}, the module has none"
        assert len(getattr(dut, name)) == port["width"], f"port {name}: {len(getattr(dut, name))} bits, " \
                                                          f"manifest says {port['width']}"


def _report(test, **values):
    path = os.environ.get(REPORT_ENV)
    if not path:
        return
    report = {}
    if os.path.exists(path):
        with open(path) as f:
            report = json.load(f)
    report[test] = values
    with open(path, "w") as f:
        json.dump(report, f, indent=2)


def _u(handle):
    """The value of a port as an unsigned int."""
    v = handle.value
    return v.to_unsigned() if hasattr(v, "to_unsigned") else int(v)


class _Port:
    """Drives the unit's inputs on the falling edge and samples its outputs
    once they have settled (``ReadOnly``), before the next rising edge."""

    def __init__(self, dut, has_material):
        self.dut = dut
        self.has_material = has_material

    async def start(self):
        dut = self.dut
        Clock(dut.clk, 10, unit="ns").start(start_high=False)
        dut.rst.value = 1
        dut.i_valid.value = 0
        dut.i_x.value = 0
        dut.o_ready.value = 0
        if self.has_material:
            dut.i_material.value = 0
        for _ in range(RESET_CYCLES):
            await self.cycle(rst=1, valid=0, vec=None, ready=0)

    async def cycle(self, *, rst, valid, vec, ready):
        """Present one cycle's inputs; return the settled ``(i_ready, o_valid, o_y)``."""
        dut = self.dut
        await FallingEdge(dut.clk)
        dut.rst.value = int(rst)
        dut.i_valid.value = int(valid)
        if vec is not None:
            dut.i_x.value = vec[1]
            if self.has_material:
                dut.i_material.value = vec[0]
        dut.o_ready.value = int(ready)
        await ReadOnly()
        return _u(dut.i_ready), _u(dut.o_valid), _u(dut.o_y)


async def _stream(port, checker, rng, *, valid_prob, ready_prob, reset_after=None):
    """Run ``checker``'s vectors to the end; one reset once ``reset_after``
    cycles have passed and at least two vectors are in flight."""
    reset_left, reset_done, idle = 0, reset_after is None, 0
    t0 = time.perf_counter()
    while not checker.done:
        if (not reset_done and checker.cycles >= reset_after and checker.in_idx - checker.out_idx >= 2):
            reset_left, reset_done = RESET_CYCLES, True
            port.dut._log.info("reset at cycle %d with %d vectors in flight", checker.cycles,
                               checker.in_idx - checker.out_idx)
        in_reset = reset_left > 0
        vec = checker.current()
        valid = (not in_reset) and vec is not None and rng.random() < valid_prob
        ready = rng.random() < ready_prob
        before = (checker.in_idx, checker.out_idx)
        i_ready, o_valid, o_y = await port.cycle(rst=in_reset, valid=valid, vec=vec, ready=ready)
        checker.cycle(rst=in_reset, i_valid=valid, i_ready=i_ready, o_valid=o_valid, o_ready=ready, o_y=o_y)
        if in_reset:
            reset_left -= 1
        idle = 0 if in_reset or (checker.in_idx, checker.out_idx) != before else idle + 1
        assert idle <= STALL_LIMIT, f"no handshake for {STALL_LIMIT} cycles: {_verdict(checker, t0).describe()}"


def _verdict(checker, t0):
    """The checker's verdict so far (:class:`~cubispec.sim.result.SimResult`),
    its rate over the time since ``t0``."""
    return checker.result("cocotb", time.perf_counter() - t0)


def _checker(data, count=None):
    n = len(data["x"]) if count is None else min(count, len(data["x"]))
    return StreamChecker(data["material"][:n], data["x"][:n], data["expected"][:n], latency=data["latency"])


@cocotb.test()
async def stream_random_handshake(dut):
    """Every vector, random valid, random back-pressure, a reset in mid-stream."""
    data = _data()
    _check_ports(dut, data)
    port = _Port(dut, data["has_material"])
    await port.start()
    checker = _checker(data)
    assert sorted(set(checker.material)) == list(range(data["n_materials"])), "not every material is tested"
    rng = random.Random(data["seed"])
    t0 = time.perf_counter()
    await _stream(port, checker, rng, valid_prob=data["valid_prob"], ready_prob=data["ready_prob"],
                  reset_after=data["reset_after"])
    seconds = time.perf_counter() - t0
    for line in checker.messages:
        dut._log.error(line)
    verdict = checker.result("cocotb", seconds)
    dut._log.info("%s; %d cycles, latency %s..%s, %d resets", verdict.describe(), checker.cycles,
                  checker.min_latency, checker.max_latency, checker.resets)
    _report("stream_random_handshake", vectors=checker.out_idx, cycles=checker.cycles, seconds=seconds,
            mismatches=checker.mismatches, resets=checker.resets, resent=checker.resent_after_reset,
            min_latency=checker.min_latency, max_latency=checker.max_latency)
    assert checker.resets == 1, \
        f"the mid-stream reset did not happen ({checker.resets} resets): {verdict.describe()}"
    assert verdict.passed, verdict.describe()


@cocotb.test()
async def full_throughput(dut):
    """Ready held high: one vector in and one out per cycle, after exactly the latency."""
    data = _data()
    port = _Port(dut, data["has_material"])
    await port.start()
    latency = data["latency"]
    checker = _checker(data, data["throughput_vectors"])
    n = checker.total
    first_out = None
    t0 = time.perf_counter()
    while not checker.done:
        vec = checker.current()
        i_ready, o_valid, o_y = await port.cycle(rst=0, valid=vec is not None, vec=vec, ready=1)
        if vec is not None:
            assert i_ready, f"cycle {checker.cycles}: i_ready low with o_ready held high"
        if o_valid and first_out is None:
            first_out = checker.cycles
        if first_out is not None and checker.cycles < first_out + n:
            assert o_valid, f"cycle {checker.cycles}: a gap in the output stream with o_ready held high"
        checker.cycle(rst=0, i_valid=vec is not None, i_ready=i_ready, o_valid=o_valid, o_ready=1, o_y=o_y)
        assert checker.cycles <= n + latency + STALL_LIMIT, \
            f"{checker.cycles} cycles: {_verdict(checker, t0).describe()}"
    seconds = time.perf_counter() - t0
    for line in checker.messages:
        dut._log.error(line)
    _report("full_throughput", vectors=checker.out_idx, cycles=checker.cycles, seconds=seconds,
            mismatches=checker.mismatches, first_output_cycle=first_out, latency=latency)
    verdict = checker.result("cocotb", seconds)
    assert verdict.passed, verdict.describe()
    assert first_out == latency, f"first result after {first_out} cycles, latency is {latency}"
    assert (checker.min_latency, checker.max_latency) == (latency, latency), \
        f"latency {checker.min_latency}..{checker.max_latency}: {verdict.describe()}"
    assert checker.cycles == n + latency, f"{n} vectors took {checker.cycles} cycles, not {n + latency}"


@cocotb.test()
async def reset_flushes_pipeline(dut):
    """A full, stalled pipeline is emptied by reset; the unit then works again."""
    data = _data()
    port = _Port(dut, data["has_material"])
    await port.start()
    latency = data["latency"]
    # Fill: valid inputs, output stalled, until the pipeline refuses more.
    accepted = 0
    for k in range(latency + 4):
        vec = (data["material"][k % len(data["x"])], data["x"][k % len(data["x"])])
        i_ready, o_valid, _ = await port.cycle(rst=0, valid=1, vec=vec, ready=0)
        accepted += i_ready
    assert o_valid, "the output was not valid after filling the pipeline"
    assert accepted >= latency, f"a stalled pipeline of latency {latency} took only {accepted} vectors"
    for _ in range(RESET_CYCLES):
        await port.cycle(rst=1, valid=1, vec=vec, ready=0)
    # Idle after the reset: nothing may come out.
    for k in range(latency + 8):
        i_ready, o_valid, _ = await port.cycle(rst=0, valid=0, vec=None, ready=1)
        assert not o_valid, f"o_valid high {k} cycles after reset with nothing sent"
        assert i_ready, f"i_ready low {k} cycles after reset with an empty pipeline"
    # And it works again.
    checker = _checker(data, 4 * latency + 16)
    t0 = time.perf_counter()
    await _stream(port, checker, random.Random(data["seed"] + 1), valid_prob=data["valid_prob"],
                  ready_prob=data["ready_prob"])
    _report("reset_flushes_pipeline", vectors=checker.out_idx, cycles=checker.cycles,
            mismatches=checker.mismatches)
    verdict = _verdict(checker, t0)
    assert verdict.passed, verdict.describe()


@cocotb.test()
async def angle_sweep(dut):
    """cos(gamma) for gamma in [0, 90] degrees: every output within the error budget of cos(gamma)^n."""
    data = _data()
    sweep = data["angles"]
    port = _Port(dut, data["has_material"])
    await port.start()
    checker = StreamChecker(sweep["material"], sweep["x"], sweep["expected"], latency=data["latency"])
    outputs = []
    t0 = time.perf_counter()
    while not checker.done:
        vec = checker.current()
        i_ready, o_valid, o_y = await port.cycle(rst=0, valid=vec is not None, vec=vec, ready=1)
        if o_valid:
            outputs.append(o_y)
        checker.cycle(rst=0, i_valid=vec is not None, i_ready=i_ready, o_valid=o_valid, o_ready=1, o_y=o_y)
        assert checker.cycles <= checker.total + data["latency"] + STALL_LIMIT, \
            f"{checker.cycles} cycles: {_verdict(checker, t0).describe()}"
    worst = {}
    for m, g, y in zip(sweep["material"], sweep["gamma_deg"], outputs):
        err = abs(y / sweep["out_one"] - math.cos(math.radians(g)) ** sweep["n"][m])
        if m not in worst or err > worst[m][0]:
            worst[m] = (err, g)
    per = {str(m): {"n": sweep["n"][m], "max_error": e, "at_gamma_deg": g, "bound": sweep["bound"][m]}
           for m, (e, g) in sorted(worst.items())}
    for m, r in per.items():
        dut._log.info("material %s (n = %g): largest error %.6g at gamma = %.3f degrees, bound %.6g",
                      m, r["n"], r["max_error"], r["at_gamma_deg"], r["bound"])
    _report("angle_sweep", vectors=checker.out_idx, materials=per)
    verdict = _verdict(checker, t0)
    assert verdict.passed, verdict.describe()
    assert len(per) == data["n_materials"], "not every material was swept"
    over = [f"material {m}: {r['max_error']:.6g} at {r['at_gamma_deg']:.3f} degrees > {r['bound']:.6g}"
            for m, r in per.items() if r["max_error"] > r["bound"]]
    assert not over, "outside the error budget against cos(gamma)^n: " + "; ".join(over)


# ---------------------------------------------------------------------------
# The runner (runs in the caller's Python)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class CocotbResult:
    """The verdict of one :func:`run_cocotb` run.

    ``vectors`` and ``seconds`` are those of the random-handshake stream
    test (its vectors per second is the cocotb rate); ``report`` holds what
    every test measured; ``failures`` maps failed test names to messages.
    """

    passed: bool
    tests: int
    failed: int
    vectors: int
    seconds: float
    vectors_per_second: float
    build_seconds: float
    test_seconds: float
    latency: int
    results_xml: Path
    log: Path
    report: dict = field(default_factory=dict)
    failures: dict = field(default_factory=dict)


@contextmanager
def _environment(env):
    """``os.environ`` replaced by ``env`` (cocotb_tools reads it) and restored after."""
    saved = dict(os.environ)
    try:
        os.environ.clear()
        os.environ.update(env)
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


def _failures(xml_path):
    out = {}
    if not Path(xml_path).is_file():
        return out
    for case in ElementTree.parse(xml_path).getroot().iter("testcase"):
        for tag in ("failure", "error"):
            for node in case.findall(tag):
                out[case.get("name", "?")] = (node.get("message") or node.text or tag).strip()
    return out


def _runtime_archive(cache_dir, waves):
    key = content_key(" ".join((verilator_version(), *COCOTB_MAKE_OPTIONS, str(bool(waves)))).encode(), 16)
    return cache_dir / f"runtime-{key}" / "libverilated_cocotb.a"


def _build(runner, sources, build_dir, cache_dir, build_args, waves, log_file):
    """Build the simulation into ``build_dir`` (through a temporary directory).

    Verilator's runtime library (``verilated*.o``, most of the compile time)
    does not depend on the design: the first build keeps it as an archive,
    later ones link that archive instead of compiling it again (make
    variables given through ``MAKEFLAGS``). Should such a build fail, it is
    done again the plain way.
    """
    archive = _runtime_archive(cache_dir, waves)
    plain = os.environ.get("MAKEFLAGS", "")
    attempts = []
    if archive.is_file():
        lib = str(archive).replace(" ", "\\ ")
        attempts.append(" ".join(filter(None, [plain, "VM_GLOBAL_FAST=", "VM_GLOBAL_SLOW=", f"USER_LDLIBS={lib}"])))
    attempts.append(plain)
    error = None
    for makeflags in attempts:
        tmp_build = Path(tempfile.mkdtemp(prefix=build_dir.name + ".tmp-", dir=cache_dir))
        os.environ["MAKEFLAGS"] = makeflags
        try:
            runner.build(sources=sources, hdl_toplevel="specular", build_dir=tmp_build, build_args=build_args,
                         timescale=("1ns", "1ps"), waves=waves, log_file=log_file)
        except RuntimeError as e:
            tail = "\n".join(Path(log_file).read_text(errors="replace").splitlines()[-30:])
            error = f"building the cocotb simulation failed: {e}\n{tail}"
            shutil.rmtree(tmp_build, ignore_errors=True)
            continue
        finally:
            os.environ["MAKEFLAGS"] = plain
        objects = sorted(tmp_build.glob("verilated*.o"))
        if objects and not archive.is_file():
            archive.parent.mkdir(parents=True, exist_ok=True)
            part = archive.with_name(f"{archive.name}.tmp-{os.getpid()}")
            if subprocess.run(["ar", "rcs", str(part), *map(str, objects)], capture_output=True).returncode == 0:
                os.replace(part, archive)
        try:
            os.rename(tmp_build, build_dir)
        except OSError:
            shutil.rmtree(tmp_build, ignore_errors=True)
            if not (build_dir / "specular").is_file():
                raise
        return
    raise RuntimeError(error)


def cocotb_stimulus(cfg, rom, vectors=2000, seed=0):
    """The bench's ``(material, x)``: every material's edge codes, then ``vectors`` random ones."""
    return random_stimulus(cfg, rom, vectors, seed, edges=True)


#: Angles of the ``angle_sweep`` test: 0 to 90 degrees in steps of 90 / ANGLE_STEPS.
ANGLE_STEPS = 1800


def angle_sweep_data(spec, bounds=None, steps=ANGLE_STEPS):
    """The ``angle_sweep`` test's data for the unit ``spec``: per material
    ``steps + 1`` angles from 0 to 90 degrees, ``x = cos(gamma)`` rounded to
    the nearest input code, the golden codes, and the error budget of each
    material (:func:`cubispec.model.metrics.cos_power_bound`, or ``bounds``)."""
    cfg, rom = spec.cfg, spec.rom
    one, xf = cfg.x_sat.one, cfg.x.frac_bits
    gamma = np.linspace(0.0, 90.0, steps + 1)
    codes = np.clip(np.rint(np.cos(np.radians(gamma)) * (1 << xf)), 0, one).astype(np.int64)
    all_codes = np.arange(one + 1, dtype=np.int64)
    ns = [float(m.n) for m in rom.materials]
    if bounds is None:
        bounds = []
        for i, n in enumerate(ns):
            code_error = np.max(np.abs(output_codes(cfg, rom, i, all_codes) / cfg.out.one - (all_codes / one) ** n))
            bounds.append(cos_power_bound(code_error, n, xf))
    material = np.repeat(np.arange(len(rom)), gamma.size)
    x = np.tile(codes, len(rom))
    return {"material": [int(v) for v in material], "x": [int(v) for v in x],
            "gamma_deg": [float(g) for g in np.tile(gamma, len(rom))],
            "expected": [int(v) for v in output_codes(cfg, rom, material, x)],
            "n": ns, "bound": [float(b) for b in bounds], "out_one": cfg.out.one}


def run_cocotb(spec, *, vectors=2000, seed=0, work_dir=None, cache_dir=None,
               waves=False, throughput_vectors=512, valid_prob=0.8, ready_prob=2.0 / 3.0, expected=None,
               testcase=None, angle_bounds=None):
    """Emit the unit's Verilog, build it with Verilator through
    ``cocotb_tools.runner`` and run this module's cocotb tests on it.

    Parameters
    ----------
    spec : UnitSpec
        The unit, whole (:class:`~cubispec.model.unit.UnitSpec`).
    vectors : int
        Random vectors after the edge codes.
    seed : int
        Seeds the stimulus, the random handshake and cocotb.
    work_dir : path-like or None
        Where the Verilog and manifest (``rtl/``), the data file, the log and
        the results XML go (a new directory under ``cache_dir`` when ``None``).
    cache_dir : path-like or None
        Where simulator builds are cached by a hash of the Verilog
        (``cocotb/`` under :func:`cubispec.tools.files.cache_root` when ``None``).
    waves : bool
        Build with tracing and write ``dump.vcd`` in ``work_dir``.
    expected : array or None
        Expected codes to use instead of the golden model's (to test the bench).
    testcase : str or None
        Run only this test.
    angle_bounds : sequence of float or None
        Per material, the error allowed against ``cos(gamma)^n`` in the
        ``angle_sweep`` test (default: the unit's documented error budget).

    Returns
    -------
    CocotbResult
        ``passed`` is false if any cocotb test failed or the simulator did
        not finish.
    """
    # Not at module top: the simulator imports this module as its cocotb test
    # module, where Amaranth (through hw.verilog and sim.engines) would only
    # add 0.2 s to every run.
    from ..hw.verilog import emit
    from .engines import expected_codes

    cache_dir = cache_root() / "cocotb" if cache_dir is None else Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    if work_dir is None:
        work_dir = Path(tempfile.mkdtemp(prefix="run-", dir=cache_dir))
    work_dir = Path(work_dir).resolve()
    work_dir.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    cfg, rom = spec.cfg, spec.rom
    manifest = emit(spec, work_dir / "rtl")
    verilog = work_dir / "rtl" / "specular.v"
    # The unit and the simulation models of the primitives it instantiates.
    sources = [verilog, *(work_dir / "rtl" / f for f in manifest["simulation_models"])]
    latency = manifest["latency"]

    material, x = cocotb_stimulus(cfg, rom, vectors, seed)
    if expected is None:
        expected = expected_codes(cfg, rom, material, x)
    data = {
        "latency": latency, "n_materials": len(rom), "has_material": len(rom) > 1, "seed": seed,
        "valid_prob": valid_prob, "ready_prob": ready_prob,
        "reset_after": int(0.4 * len(x) / max(min(valid_prob, ready_prob), 0.05)),
        "throughput_vectors": int(throughput_vectors),
        "manifest": str(work_dir / "rtl" / "specular.json"),
        "material": [int(v) for v in material], "x": [int(v) for v in x],
        "expected": [int(v) for v in np.asarray(expected).ravel()],
        "angles": angle_sweep_data(spec, angle_bounds),
    }
    data_path = work_dir / "bench_data.json"
    data_path.write_text(json.dumps(data))
    report_path = work_dir / "bench_report.json"
    report_path.unlink(missing_ok=True)

    build_args = ["--no-timing", "-O3", "--x-assign", "fast", "--x-initial", "fast", "-Wno-fatal", "-Wno-lint",
                  "-Wno-style"]
    key = parts_key(*(s.read_bytes() for s in sources), "\0".join((*build_args, *COCOTB_MAKE_OPTIONS)), str(bool(waves)),
                    verilator_version())
    build_dir = cache_dir / f"sim-{key}"
    env = verilator_env()
    env.pop("PYTEST_CURRENT_TEST", None)  # keep cocotb_tools from exiting the caller on a failure
    # The simulation's speed is cocotb's (Python per cycle), not the C++'s: compile for build time.
    # (Variables in MAKEFLAGS act as make command-line assignments.)
    env["MAKEFLAGS"] = " ".join(filter(None, [env.get("MAKEFLAGS", ""), *COCOTB_MAKE_OPTIONS]))
    log = work_dir / "sim.log"
    xml = work_dir / "results.xml"

    with _environment(env):
        runner = get_runner("verilator")
        if not (build_dir / "specular").is_file():
            _build(runner, sources, build_dir, cache_dir, build_args, waves, work_dir / "build.log")
        build_seconds = time.perf_counter() - t0
        t1 = time.perf_counter()
        sim_failed = None
        try:
            runner.test(test_module="cubispec.sim.cocotb_bench", hdl_toplevel="specular",
                        hdl_toplevel_lang="verilog", build_dir=build_dir, test_dir=work_dir, results_xml=str(xml),
                        seed=seed, waves=waves, log_file=log, testcase=testcase,
                        extra_env={DATA_ENV: str(data_path), REPORT_ENV: str(report_path)})
        except (SystemExit, RuntimeError) as e:
            sim_failed = f"the simulator did not finish: {e}"
        test_seconds = time.perf_counter() - t1

    try:
        tests, failed = get_results(xml)
    except RuntimeError as e:
        tests, failed = 0, 1
        sim_failed = sim_failed or str(e)
    failures = _failures(xml)
    if sim_failed:
        failures.setdefault("<simulator>", sim_failed)
    report = json.loads(report_path.read_text()) if report_path.is_file() else {}
    stream = report.get("stream_random_handshake", {})
    n, secs = stream.get("vectors", 0), stream.get("seconds", 0.0)
    return CocotbResult(passed=(failed == 0 and tests > 0 and not sim_failed), tests=tests, failed=failed,
                        vectors=n, seconds=secs, vectors_per_second=n / secs if secs else 0.0,
                        build_seconds=build_seconds, test_seconds=test_seconds, latency=latency,
                        results_xml=xml, log=log, report=report, failures=failures)
