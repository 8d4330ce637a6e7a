"""The bulk C++ Verilator harness: build it, feed it, read its verdict.

:func:`build_harness` compiles ``harness.cpp`` (beside this file) with a
generated ``specular.v`` into one executable and one shared library of the
same code, cached under a directory named by a hash of everything that goes
into them. :func:`run_harness` writes a stimulus file (material, x code,
expected output code per vector), runs the executable, and returns its
verdict, a :class:`~cubispec.sim.result.SimResult`; given a
:class:`HarnessLibrary` instead, it runs the job in this process, on the
caller's arrays, as a proof's ranges do. The harness streams every vector
through the design with optional random input gaps and random output
back-pressure, checks each output against the expected code in order, checks
the valid/ready protocol (no output without an input in flight, output held
while not taken, minimum latency), and exits non-zero on any failure.
"""

import ctypes
import json
import os
import platform
import shutil
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from ..tools.files import cache_root, content_key, parts_key
from .result import Mismatch, SimResult
from .toolchain import verilator_bin, verilator_env, verilator_version

__all__ = ["HARNESS_SOURCE", "HarnessError", "build_harness",
           "default_cache_dir", "write_stimulus", "run_harness", "start_harness", "HarnessRun", "HarnessLibrary"]

HARNESS_SOURCE = Path(__file__).with_name("harness.cpp")
BINARY_NAME = "harness"
LIBRARY_NAME = "harness.so"
MAGIC = b"CUBISIM1"
RANGE_MAGIC = b"CUBISIM2"

# Verilator options of every harness build. -O3 for Verilator's own
# optimisations, fast X handling (the design has no X after reset), no timing
# (a plain clocked design; Verilator 5 would otherwise want C++20 coroutines).
VERILATOR_OPTIONS = ("-O3", "--x-assign", "fast", "--x-initial", "fast", "--no-timing",
                     "-Wno-fatal", "-Wno-lint", "-Wno-style")
# Position-independent code with only the loaded job's entry points exported,
# so that the same objects link into the executable and into a library that
# several units' proofs load into one process, each its own model and runtime;
# the model's $fatal (VL_USER_FATAL: the harness's vl_fatal) fails the job
# instead of ending the process that loaded it.
CXX_OPTIONS = ("-march=native", "-fPIC", "-fvisibility=hidden", "-DVL_USER_FATAL")
# The library's link rule, beside the executable's in Verilator's makefile.
LIBRARY_MAKEFILE = """include Vspecular.mk
$(LIBRARY): $(VK_USER_OBJS) $(VK_GLOBAL_OBJS) $(VM_PREFIX)__ALL.a
\t$(LINK) -shared $(LDFLAGS) $^ $(LOADLIBES) $(LDLIBS) $(LIBS) -o $@
"""
# Verilator compiles its generated code -Os by default; the model and the
# harness are the hot loop (-O3), its runtime library is not (-O1, quick to build).
MAKE_OPTIONS = ("OPT_FAST=-O3", "OPT_SLOW=-O1", "OPT_GLOBAL=-O1")


class HarnessError(RuntimeError):
    """The harness could not be built or did not run to a verdict."""


def default_cache_dir():
    """``verilator/`` under the one cache root (:func:`cubispec.tools.files.cache_root`)."""
    return cache_root() / "verilator"


def _material_defines(n_materials, x_width, y_width, trace, user_bits):
    for name, value in (("n_materials", n_materials), ("x_width", x_width), ("y_width", y_width)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, not {value!r}")
    if x_width > 64 or y_width > 64:
        raise ValueError(f"the harness drives ports of at most 64 bits, not i_x {x_width} / o_y {y_width}")
    if not isinstance(user_bits, int) or isinstance(user_bits, bool) or not 0 <= user_bits <= 64:
        raise ValueError(f"user_bits must be an integer in 0 .. 64, not {user_bits!r}")
    return [f"-DHARNESS_N_MATERIALS={n_materials}", f"-DHARNESS_X_WIDTH={x_width}",
            f"-DHARNESS_Y_WIDTH={y_width}", f"-DHARNESS_TRACE={int(bool(trace))}",
            *([f"-DHARNESS_USER_WIDTH={user_bits}"] if user_bits else [])]


def build_harness(verilog_path, n_materials, x_width, y_width, *, trace=False, cache_dir=None,
                  jobs=None, extra_verilator_args=(), progress=None, user_bits=0):
    """Compile the harness with a generated ``specular.v``; return the executable's path.

    Parameters
    ----------
    verilog_path : path-like
        The Verilog of top module ``specular`` (ports ``clk rst i_valid i_ready
        i_x [i_material] o_valid o_ready o_y``; ``i_material`` exactly when
        ``n_materials > 1``).
    n_materials, x_width, y_width : int
        Materials in the ROM, widths of ``i_x`` and ``o_y`` (each <= 64).
    user_bits : int
        Width of ``i_user``/``o_user`` (0: none); the harness sends a tag
        with every vector and checks it on the vector's output.
    trace : bool
        Build with ``--trace`` so that the executable accepts ``--vcd FILE``.
    cache_dir : path-like or None
        Where builds are kept; :func:`default_cache_dir` when ``None``. The
        build lives in ``<cache_dir>/<hash>`` with the hash taken over the
        Verilog text, the harness source, every option, the Verilator
        version and the CPU (the build uses ``-march=native``), so an
        unchanged design is not rebuilt. Verilator's runtime objects are
        kept in ``<cache_dir>/runtime-<hash>`` and linked into later builds.
    jobs : int or None
        Parallel compile jobs (default: the CPU count).
    extra_verilator_args : sequence of str
        More Verilator options (part of the hash).
    progress : callable or None
        ``progress(message)`` when a build starts and ends (``None``: silent).

    Returns
    -------
    pathlib.Path
        The executable; the library (:class:`HarnessLibrary`) is beside it.

    Raises
    ------
    HarnessError
        If Verilator or the C++ compiler fails (with their output).
    ToolchainError
        If Verilator cannot be found.
    """
    verilog_path = Path(verilog_path)
    if not verilog_path.is_file():
        raise HarnessError(f"no Verilog file at {verilog_path}")
    defines = _material_defines(n_materials, x_width, y_width, trace, user_bits)
    options = [*VERILATOR_OPTIONS, *(["--trace"] if trace else []), *map(str, extra_verilator_args)]
    root = Path(default_cache_dir() if cache_dir is None else cache_dir)
    verilog = verilog_path.read_bytes()
    # The fast build calls Verilator's internal root evaluation directly; should
    # a Verilator version not have it, fall back (once, remembered) to eval().
    fast_key = _key(verilog, options, defines)
    fallback = [*defines, "-DHARNESS_DIRECT_EVAL=0"]
    if not trace and not (root / f"{fast_key}.no-direct-eval").exists():
        try:
            return _compile(root, fast_key, verilog_path, options, defines, jobs, progress,
                            dict(n_materials=n_materials, x_width=x_width, y_width=y_width, trace=bool(trace),
                                 user_bits=user_bits))
        except HarnessError as e:
            if "Vspecular___024root" not in str(e):
                raise
            (root / f"{fast_key}.no-direct-eval").write_text(str(e))
            if progress is not None:
                progress("the direct-evaluation harness does not build with this Verilator; using eval()")
    elif trace:
        fallback = defines
    return _compile(root, _key(verilog, options, fallback), verilog_path, options, fallback, jobs, progress,
                    dict(n_materials=n_materials, x_width=x_width, y_width=y_width, trace=bool(trace),
                                 user_bits=user_bits))


def _host():
    """The machine the build is for (builds use -march=native)."""
    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            model = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    except OSError:
        pass
    return f"{platform.machine()} {model}"


def _key(verilog, options, defines):
    return parts_key(verilog, HARNESS_SOURCE.read_bytes(), "\0".join(options), " ".join((*CXX_OPTIONS, *defines)),
                     verilator_version(), _host())


def _compile(root, key, verilog_path, options, defines, jobs, progress, facts):
    final = root / key
    binary = final / BINARY_NAME
    if binary.is_file():
        return binary
    root.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f"{key}.tmp-", dir=root))
    try:
        shutil.copyfile(verilog_path, work / "specular.v")
        shutil.copyfile(HARNESS_SOURCE, work / "harness.cpp")
        jobs = jobs or os.cpu_count() or 1
        obj = work / "obj"
        cmd = [verilator_bin(), "--cc", "--exe", "--top-module", "specular", "--prefix", "Vspecular",
               "-Mdir", str(obj), "-o", str(work / BINARY_NAME), *options,
               "-CFLAGS", " ".join((*CXX_OPTIONS, *defines)),
               str(work / "harness.cpp"), str(work / "specular.v")]
        make = ["make", "-C", str(obj), "-f", "library.mk", "-j", str(jobs), *MAKE_OPTIONS,
                f"LIBRARY={work / LIBRARY_NAME}", "default", str(work / LIBRARY_NAME)]
        if progress is not None:
            progress(f"building Verilator harness {key}{' with tracing' if facts['trace'] else ''}")
        t0 = time.perf_counter()
        env = verilator_env()
        # The tools' output may quote a netlist's bytes (a GateMate netlist's did, 0x84): never fatal to read.
        proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, errors="replace")
        reused = []
        runtime = root / _runtime_key()
        if proc.returncode == 0:
            reused = _reuse_runtime(runtime, obj)
            (obj / "library.mk").write_text(LIBRARY_MAKEFILE)
            proc = subprocess.run(make, cwd=work, env=env, capture_output=True, text=True, errors="replace")
        if proc.returncode != 0 or not (work / BINARY_NAME).is_file() or not (work / LIBRARY_NAME).is_file():
            tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-40:])
            raise HarnessError(f"building the Verilator harness failed (exit {proc.returncode}):\n"
                               f"$ {' '.join(proc.args)}\n{tail}")
        _keep_runtime(runtime, obj, reused)
        (work / "build.json").write_text(json.dumps({
            "command": [cmd, make], "reused_runtime": reused, "seconds": time.perf_counter() - t0,
            "verilator": verilator_version(), **facts,
        }, indent=2) + "\n")
        shutil.rmtree(work / "obj", ignore_errors=True)  # the executable and the library are all that is needed
        try:
            os.rename(work, final)
        except OSError:
            # Another process finished the same build first; use theirs.
            if not binary.is_file():
                raise
        if progress is not None:
            progress(f"built {key} in {time.perf_counter() - t0:.1f} s")
    finally:
        if work.exists():
            shutil.rmtree(work, ignore_errors=True)
    return binary


def _runtime_key():
    """Name of the cache of Verilator's runtime objects (``verilated.o`` ...).

    They do not depend on the design (nor on tracing, but for the extra
    ``verilated_vcd_c.o``), and compiling them is most of a harness build, so
    every build keeps them for the next ones.
    """
    return f"runtime-{content_key(' '.join((verilator_version(), _host(), *CXX_OPTIONS, *MAKE_OPTIONS)).encode(), 16)}"


def _reuse_runtime(runtime, obj):
    """Copy the cached runtime objects into ``obj``, newer than the makefiles
    so that make keeps them; return their names."""
    files = sorted(runtime.glob("*.o")) if runtime.is_dir() else []
    now = time.time() + 1
    for f in files:
        shutil.copyfile(f, obj / f.name)
        os.utime(obj / f.name, (now, now))
    return [f.name for f in files]


def _keep_runtime(runtime, obj, reused):
    runtime.mkdir(parents=True, exist_ok=True)
    for f in sorted(obj.glob("verilated*.o")):
        if f.name in reused or (runtime / f.name).exists():
            continue
        tmp = runtime / f"{f.name}.tmp-{os.getpid()}"
        shutil.copyfile(f, tmp)
        os.replace(tmp, runtime / f.name)


def write_stimulus(path, material, x, expected, *, first=None):
    """Write a stimulus file for the harness.

    ``material``, ``x`` and ``expected`` are equal-length integer arrays
    (``material`` may be a scalar): per vector the ROM index, the input code
    and the expected output code. With ``first`` (an input code),
    ``material`` and ``x`` are ``None`` and the vectors are an exhaustive
    range: vector ``i`` is material ``i % n_materials`` at code
    ``first + i // n_materials`` (the file then holds only ``expected``).
    """
    _check_range(material, x, first)
    if first is None:
        x = np.ascontiguousarray(x, dtype=np.uint64).ravel()
        material = np.ascontiguousarray(np.broadcast_to(np.asarray(material), x.shape), dtype=np.uint32).ravel()
        if np.size(expected) != x.size:
            raise ValueError(f"expected has {np.size(expected)} codes for {x.size} inputs")
    expected = _expected_codes(expected)
    if first is None:
        arrays, head = ((x, "<u8"), (expected, "<u8"), (material, "<u4")), (MAGIC, 0)
    else:
        arrays, head = ((expected, "<u8"),), (RANGE_MAGIC, int(first))
    path = Path(path)
    with open(path, "wb") as f:
        f.write(head[0])
        f.write(np.array([expected.size, head[1]], dtype="<u8").tobytes())
        # Written from the arrays' own memory (no copy on a little-endian host).
        for a, t in arrays:
            f.write(memoryview(np.ascontiguousarray(a.astype(t, copy=False))).cast("B"))
    return path


def _expected_codes(expected):
    """The expected codes as one contiguous uint64 array of at least one vector."""
    expected = np.ascontiguousarray(expected, dtype=np.uint64).ravel()
    if expected.size == 0:
        raise ValueError("the stimulus needs at least one vector")
    return expected


def _check_range(material, x, first):
    """An exhaustive range (``first``) implies its inputs."""
    if first is None:
        return
    if material is not None or x is not None:
        raise ValueError("with first, the inputs are implied: material and x must be None")
    if not isinstance(first, (int, np.integer)) or first < 0:
        raise ValueError(f"first must be an input code >= 0, not {first!r}")


def _scratch_dir():
    """Where a run's stimulus and outputs go: memory (``/dev/shm``) when the
    host has it, so that neither is written to a disk."""
    shm = Path("/dev/shm")
    return str(shm) if shm.is_dir() and os.access(shm, os.W_OK | os.X_OK) else None


def run_harness(binary, material, x, expected, *, seed=0, backpressure=True, ready_prob=None,
                valid_prob=1.0, latency=None, reset_at=(), reset_cycles=2, repeat=1, vcd=None,
                counter=None, stall_limit=1_000_000, max_report=10, work_dir=None, timeout=None,
                check=False, outputs=False, shuffle=None, first=None):
    """Run every vector through the harness and return its verdict.

    Parameters
    ----------
    binary : path-like or HarnessLibrary
        From :func:`build_harness` (with ``trace=True`` if ``vcd`` is given),
        or its :class:`HarnessLibrary`, which runs the job in this process.
    material, x, expected : array-like of int
        Per vector: ROM index (scalar allowed), input code, expected output
        code, in the order they are streamed.
    first : int or None
        An exhaustive range instead of ``material`` and ``x`` (both
        ``None``): vector ``i`` is material ``i % n_materials`` at input
        code ``first + i // n_materials`` (:func:`write_stimulus`).
    seed : int
        Seeds the random valid gaps and back-pressure.
    backpressure : bool
        Drive ``o_ready`` low about a third of the time (``ready_prob = 2/3``)
        instead of holding it high.
    ready_prob, valid_prob : float or None
        Probability that ``o_ready`` / ``i_valid`` is high in a cycle
        (``ready_prob`` overrides ``backpressure``).
    latency : int or None
        The unit's latency, when given: a vector delivered sooner than this
        many cycles after it was accepted is a protocol error.
    reset_at : sequence of int
        Cycles (counted from the end of the power-on reset) at which ``rst``
        is asserted for ``reset_cycles`` cycles in mid-stream. Vectors in
        flight are lost and sent again after the reset; anything that comes
        out of the unit before they could is an error. A reset scheduled
        while one is under way merges with it.
    repeat : int
        Stream the stimulus this many times (for throughput measurements).
    vcd : path-like or None
        Write a waveform (needs a ``trace=True`` build).
    counter : callable or None
        ``counter(done, total)`` called as vectors are delivered.
    check : bool
        Raise :class:`HarnessError` unless the run passed.
    outputs : bool
        Also return the output code the unit delivered for every vector
        (:attr:`SimResult.outputs`, a uint64 array in stimulus order).
    shuffle : int or None
        Stream the vectors in a random order that this seeds (a permutation
        drawn inside the harness) instead of the stimulus's; outputs and the
        first mismatch's ``position`` stay in stimulus order.

    Returns
    -------
    SimResult
        Of engine ``"verilator"``; ``seconds`` times the simulation loop
        alone (inside the executable), ``wall_seconds`` with writing the
        stimulus and starting the process.

    :func:`start_harness` takes the same arguments and returns at once with
    the run under way: its :meth:`HarnessRun.result` is this function's
    result, so that the caller can work while the harness simulates.

    Raises
    ------
    HarnessError
        If the executable did not run to a verdict (or with ``check``, if
        the run failed).
    """
    return start_harness(binary, material, x, expected, seed=seed, backpressure=backpressure,
                         ready_prob=ready_prob, valid_prob=valid_prob, latency=latency, reset_at=reset_at,
                         reset_cycles=reset_cycles, repeat=repeat, vcd=vcd, counter=counter,
                         stall_limit=stall_limit, max_report=max_report, work_dir=work_dir, timeout=timeout,
                         check=check, outputs=outputs, shuffle=shuffle, first=first).result()


def start_harness(binary, material, x, expected, *, seed=0, backpressure=True, ready_prob=None,
                  valid_prob=1.0, latency=None, reset_at=(), reset_cycles=2, repeat=1, vcd=None,
                  counter=None, stall_limit=1_000_000, max_report=10, work_dir=None, timeout=None,
                  check=False, outputs=False, shuffle=None, first=None):
    """Start :func:`run_harness`'s run and return its :class:`HarnessRun`
    (the same arguments), without waiting for it."""
    return HarnessRun(binary, material, x, expected, seed=seed, backpressure=backpressure, ready_prob=ready_prob,
                      valid_prob=valid_prob, latency=latency, reset_at=reset_at, reset_cycles=reset_cycles,
                      repeat=repeat, vcd=vcd, counter=counter, stall_limit=stall_limit, max_report=max_report,
                      work_dir=work_dir, timeout=timeout, check=check, outputs=outputs, shuffle=shuffle,
                      first=first)


class HarnessLibrary:
    """A unit's harness loaded into this process (its shared library).

    A proof runs many ranges through one unit's harness. Loaded, a range is a
    call on the proof's own arrays: no process is started, and neither the
    stimulus nor the outputs go through files. :func:`start_harness` with the
    library in place of the executable runs the job in a thread of this
    process (the model releases the interpreter while it runs), so that the
    caller works beside it; jobs on several threads at once are each their
    own model. A loaded job is an exhaustive range (``first``), and has no
    waveform, timeout or progress (each needs the executable).

    Parameters
    ----------
    binary : path-like
        From :func:`build_harness`: its library is beside it.
    """

    def __init__(self, binary):
        self.binary = Path(binary)
        path = self.binary.with_name(LIBRARY_NAME)
        if not path.is_file():
            raise HarnessError(f"no harness library at {path}")
        # RTLD_LOCAL (ctypes' default): each unit's model and runtime stay its own.
        self.lib = lib = ctypes.CDLL(str(path))
        lib.cubispec_harness_job.argtypes = [ctypes.c_char_p, ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint64,
                                             ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p)]
        lib.cubispec_harness_job.restype = ctypes.c_int
        lib.cubispec_harness_free.argtypes = [ctypes.c_void_p]
        lib.cubispec_harness_free.restype = None

    def job(self, args, expected, first, outputs):
        """``(status, text)`` of the job of options ``args`` on the range of
        ``expected`` (contiguous uint64) from input code ``first``, its
        outputs into ``outputs`` (the same, or ``None``)."""
        if any("\t" in a for a in args):
            raise ValueError(f"a loaded job's options cannot hold tabs: {args!r}")
        text = ctypes.c_void_p()
        status = self.lib.cubispec_harness_job("\t".join(args).encode(), expected.ctypes.data, expected.size,
                                               first, None if outputs is None else outputs.ctypes.data,
                                               ctypes.byref(text))
        try:
            return status, ctypes.string_at(text).decode(errors="replace") if text.value else ""
        finally:
            self.lib.cubispec_harness_free(text)


class HarnessRun:
    """One harness run under way (:func:`start_harness`); :meth:`result`
    waits for its verdict."""

    def __init__(self, binary, material, x, expected, *, seed, backpressure, ready_prob, valid_prob, latency,
                 reset_at, reset_cycles, repeat, vcd, counter, stall_limit, max_report, work_dir, timeout,
                 check, outputs, shuffle, first):
        self.library = binary if isinstance(binary, HarnessLibrary) else None
        if self.library is not None:
            for name, value in (("timeout", timeout), ("vcd", vcd), ("counter", counter), ("work_dir", work_dir)):
                if value is not None:
                    raise ValueError(f"a loaded job has no {name}: run it in its own process (the binary's path)")
            if first is None:
                raise ValueError("a loaded job is an exhaustive range: first must be given")
        binary = self.library.binary if self.library else Path(binary)
        if not binary.is_file():
            raise HarnessError(f"no harness executable at {binary}")
        if ready_prob is None:
            ready_prob = 2.0 / 3.0 if backpressure else 1.0
        self.t0 = time.perf_counter()
        self.ready_prob, self.latency, self.counter = ready_prob, latency, counter
        self.timeout, self.check, self.outputs = timeout, check, outputs
        self.tmp = None
        if self.library is None and work_dir is None:
            self.tmp = tempfile.TemporaryDirectory(prefix="cubispec-harness-", dir=_scratch_dir())
            work_dir = self.tmp.name
        try:
            if self.library is None:
                stim = write_stimulus(Path(work_dir) / "stimulus.bin", material, x, expected, first=first)
                args = ["--stim", str(stim)]
            else:
                _check_range(material, x, first)
                # The job reads the caller's memory: these stay referenced until it ends.
                self.expected = _expected_codes(expected)
                self.got = np.empty_like(self.expected) if outputs else None
                args = []
            self.count = count = int(np.asarray(expected).size)
            args += ["--seed", str(int(seed)),
                    "--ready-prob", repr(float(ready_prob)), "--valid-prob", repr(float(valid_prob)),
                    "--reset-cycles", str(int(reset_cycles)), "--repeat", str(int(repeat)),
                    "--stall-limit", str(int(stall_limit)), "--max-report", str(int(max_report))]
            if latency is not None:
                args += ["--latency", str(int(latency))]
            if shuffle is not None:
                args += ["--shuffle", str(int(shuffle))]
            if len(reset_at):
                args += ["--reset-at", ",".join(str(c) for c in sorted({int(c) for c in reset_at}))]
            if vcd is not None:
                args += ["--vcd", str(Path(vcd).resolve())]
            if outputs and self.library is None:
                self.out_path = Path(work_dir) / "outputs.bin"
                args += ["--outputs", str(self.out_path)]
            if counter is not None:
                step = max(1, count * repeat // 100)
                args += ["--progress", str(step)]
            if self.library is not None:
                self.loaded = {}
                self.thread = threading.Thread(target=self._job, args=(args, int(first)), daemon=True)
                self.thread.start()
            else:
                self.proc = subprocess.Popen([str(binary), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                             text=True)
        except BaseException:
            self._cleanup()
            raise

    def _cleanup(self):
        if self.tmp is not None:
            self.tmp.cleanup()
            self.tmp = None

    def result(self):
        """Wait for the run; its :class:`SimResult` (see :func:`run_harness`)."""
        try:
            out, stderr, returncode = self._loaded() if self.library is not None else self._waited()
            summary = None
            for line in reversed(out.strip().splitlines()):
                if line.startswith("{"):
                    summary = json.loads(line)
                    break
            if summary is None:
                raise HarnessError(f"the harness exited {returncode} without a summary:\n{stderr.strip()}")
            if not self.outputs:
                got = None
            elif self.library is not None:
                got = self.got
            else:
                got = np.fromfile(self.out_path, dtype="<u8", count=self.count)
        finally:
            self._cleanup()
        if returncode not in (0, 1):
            raise HarnessError(f"the Verilator harness failed to run (exit {returncode}): {stderr.strip()}")
        first = summary.pop("first_mismatch")
        ok = summary.pop("ok")
        summary.pop("vectors_per_second")          # the record's own, from its vectors and seconds
        latency, ready_prob = self.latency, self.ready_prob
        result = SimResult(engine="verilator", first_mismatch=Mismatch(**first) if first else None,
                           latency=None if latency is None else int(latency), backpressure=float(ready_prob) < 1.0,
                           returncode=returncode, wall_seconds=time.perf_counter() - self.t0, stderr=stderr,
                           outputs=got, **summary)
        if ok != result.passed or ok != (returncode == 0):
            raise HarnessError(f"the harness's verdict (ok {ok}, exit {returncode}) is not that of its counts: "
                               f"{result.describe()}")
        if self.check and not result.passed:
            raise HarnessError(result.describe())
        return result

    def _progress(self, lines, other):
        """Hand the progress lines among ``lines`` to the counter, the rest to ``other``."""
        for line in lines:
            if self.counter is not None and line.startswith("progress "):
                _, done, total = line.split()
                self.counter(int(done), int(total))
            else:
                other.append(line)

    def _waited(self):
        """``(stdout, stderr, exit status)`` of the run's own process."""
        proc, timeout = self.proc, self.timeout
        err_lines = []
        try:
            if self.counter is not None:
                self._progress(proc.stderr, err_lines)
                out = proc.stdout.read()
                proc.wait(timeout=timeout)
            else:
                out, err = proc.communicate(timeout=timeout)
                err_lines.append(err)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            raise HarnessError(f"the harness ran longer than {timeout} s") from None
        return out, "".join(err_lines), proc.returncode

    def _job(self, args, first):
        # On the job's thread: the exception, if any, is the caller's to see in result().
        try:
            self.loaded["done"] = self.library.job(args, self.expected, first, self.got)
        except BaseException as e:
            self.loaded["error"] = e

    def _loaded(self):
        """``(summary line, report lines, status)`` of a loaded job: one
        text, the reports before the summary."""
        self.thread.join()
        if "error" in self.loaded:
            raise self.loaded["error"]
        status, text = self.loaded["done"]
        lines = text.splitlines(keepends=True)
        if status not in (0, 1) or not lines:
            raise HarnessError(f"the loaded Verilator harness failed to run (status {status}): {text.strip()}")
        return lines[-1], "".join(lines[:-1]), status
