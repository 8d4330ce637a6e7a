"""Helpers shared by the test modules: generated pages, the command line run in
this process, and the one stream driver of the RTL in Amaranth's simulator."""

import contextlib
import io
import random
import sys
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest
from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from cubispec.sim.stream import user_tag
from cubispec.tools.versions import stale

ROOT = Path(__file__).resolve().parent.parent

# A report's scene: 14 bits keep every golden-model row cheap and are the
# fewest that give n = 1000's epicentre its 4 codes (model.scene.MIN_ZONE_CODES);
# n = 1000 gives the x axis three decimals ("1.000" at its right end), where a
# narrow margin used to clip it.
REPORT_SCENE = """
[datapath]
input_bits = 14
output_bits = 12
coef_frac = 10
x2_frac = 22
x3_frac = 22
product_frac = 16

[hardware]
multiplier_stages = 1
clock_mhz = 125

[[material]]
name = "matte"
n = 8

[[material]]
name = "chrome"
n = 1000
"""


def check_generated(rel, regenerate=None):
    """Fail unless the generated page ``rel`` (relative to the repository) was
    made with the installed tools and, when ``regenerate`` (a callable giving
    the generator's text now) is given, equals that text.

    A page made with other tools fails with one line that names the tool, both
    versions and ``make docs``: its numbers are never compared with another
    toolchain's.
    """
    text = (ROOT / rel).read_text(encoding="utf-8")
    why = stale(text, rel)
    if why:
        pytest.fail(why, pytrace=False)
    if regenerate is not None:
        assert text == regenerate(), f"{rel} is not its generator's output: regenerate it with 'make docs'"


# -- the command line in this process ----------------------------------------------

@dataclass(frozen=True)
class MainResult:
    """What :func:`run_main` saw: the exit status, both streams, and the
    traceback of an exception that escaped ``main`` (``None`` if none did)."""

    returncode: int | None
    stdout: str
    stderr: str
    escaped: str | None

    def error_lines(self):
        """The non-empty lines of stderr that are not ``[cubispec] `` progress."""
        return [ln for ln in self.stderr.splitlines() if ln.strip() and not ln.startswith("[cubispec] ")]


def run_main(argv, stdin=b""):
    """``cubispec.cli.main.main(argv)`` in this process, without a fresh
    interpreter's second of start-up: stdout, stderr and stdin replaced, every
    warning a user would see shown on the captured stderr, and an
    exception that escapes ``main`` (a traceback for a user) caught and
    returned instead of raised. ``stdin``: bytes (or text, as UTF-8), read
    through ``sys.stdin`` or its ``buffer`` as from a pipe."""
    from cubispec.cli.main import main
    out, err = io.StringIO(), io.StringIO()
    escaped, rc = None, None
    old_stdin = sys.stdin
    sys.stdin = io.TextIOWrapper(io.BytesIO(stdin.encode() if isinstance(stdin, str) else stdin), encoding="utf-8")
    try:
        with warnings.catch_warnings(record=True) as caught, \
                contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            warnings.simplefilter("always")
            # hidden by the interpreter's default filters: a user never sees these
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.filterwarnings("ignore", category=category)
            try:
                rc = main([str(a) for a in argv])
            except SystemExit as e:        # argparse's --help and --version
                rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
            except Exception:              # a user would see its traceback
                escaped = traceback.format_exc()
    finally:
        sys.stdin = old_stdin
    text = err.getvalue() + "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno)
                                    for w in caught)
    return MainResult(rc, out.getvalue(), text, escaped)


# -- the stream driver ------------------------------------------------------------

class Trace:
    """What the bench saw, cycle by cycle, and the transfers."""

    def __init__(self):
        self.cycles = []      # (rst, i_valid, i_ready, o_valid, o_ready, o_y, o_user)
        self.accepted = []    # (cycle, segment, item index)
        self.taken = []       # (cycle, segment, y, user)


def drive(unit, items, *, p_valid=1.0, p_ready=1.0, resets=(), seed=0, tail=None):
    """Stream ``items`` through ``unit`` (its ``i`` and ``o`` streams);
    ``resets`` are ``(cycle, length)`` pulses of ``rst``. Item ``k`` carries
    the user bits ``user_tag(k, unit.user_bits)``. Stops when every item is
    in and every result of the last segment is out (or after a generous
    cycle limit)."""
    rnd = random.Random(seed)
    top = Module()
    top.domains.sync = cd = ClockDomain("sync")
    top.submodules.dut = unit
    sim = Simulator(top)
    sim.add_clock(1e-6)
    reset_cycles = {c + i for c, n in resets for i in range(n)}
    last_reset = max(reset_cycles, default=-1)
    limit = 30 * len(items) + 50 * unit.latency + last_reset + 100
    trace = Trace()

    async def bench(ctx):
        i, segment, prev_rst = 0, 0, False
        for cycle in range(limit):
            rst = cycle in reset_cycles
            if rst and not prev_rst:
                segment += 1
            prev_rst = rst
            pending = sum(1 for a in trace.accepted if a[1] == segment) - \
                sum(1 for t in trace.taken if t[1] == segment)
            if i >= len(items) and pending == 0 and cycle > last_reset:
                break
            ctx.set(cd.rst, rst)
            offer = i < len(items) and rnd.random() < p_valid
            ctx.set(unit.i.valid, offer)
            if offer:
                m, x = items[i]
                ctx.set(unit.i.payload.x, x)
                if unit.has_rom:
                    ctx.set(unit.i.payload.material, m)
                if unit.user_bits:
                    ctx.set(unit.i.payload.user, user_tag(i, unit.user_bits))
            ready = rnd.random() < p_ready
            ctx.set(unit.o.ready, ready)
            i_ready, o_valid, o_y = ctx.get(unit.i.ready), ctx.get(unit.o.valid), ctx.get(unit.o.payload.y)
            o_user = ctx.get(unit.o.payload.user) if unit.user_bits else 0
            trace.cycles.append((rst, offer, i_ready, o_valid, ready, o_y, o_user))
            if offer and i_ready:
                trace.accepted.append((cycle, segment, i))
                i += 1
            if o_valid and ready:
                trace.taken.append((cycle, segment, o_y, o_user))
            await ctx.tick()
        else:
            raise AssertionError(f"the stream did not finish in {limit} cycles")

    sim.add_testbench(bench)
    sim.run()
    return trace


def check_protocol(unit, trace):
    """Cycle-by-cycle rules of the handshake."""
    for t, (rst, _, i_ready, o_valid, o_ready, o_y, o_user) in enumerate(trace.cycles):
        assert i_ready == ((not o_valid or o_ready) and not rst), f"cycle {t}: i_ready"
        if rst:
            assert not o_valid, f"cycle {t}: o_valid during reset"
        if t and not rst:
            p_rst, _, _, p_valid, p_ready, p_y, p_user = trace.cycles[t - 1]
            if p_valid and not p_ready and not p_rst:
                assert o_valid and (o_y, o_user) == (p_y, p_user), f"cycle {t}: a stalled result changed"
