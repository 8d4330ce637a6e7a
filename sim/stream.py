"""A cycle-by-cycle stream checker shared by the Python benches.

:class:`StreamChecker` is the Python twin of the checker inside
``harness.cpp``: the Amaranth engine (:mod:`cubispec.sim.engines`) and the
cocotb bench (:mod:`cubispec.sim.cocotb_bench`) drive the unit, sample its
handshake once per clock cycle (before the rising edge) and hand the samples
to :meth:`StreamChecker.cycle`. The checker says which vector to present next,
compares every delivered output with the expected code in order, and checks
the protocol:

* no output while no vector is in flight (so nothing from before a reset
  comes out after it);
* ``o_valid`` and ``o_y`` held while ``o_ready`` is low;
* no vector delivered sooner than ``latency`` cycles after it was accepted;
* with user bits, each output's ``o_user`` is the ``i_user`` its own input
  carried (:func:`user_tag` of the vector's index, held under stall too).

A reset loses the vectors in flight; from its first cycle on, :meth:`current`
presents them again, so every vector is still checked. ``o_valid`` must be
low in the first cycle after a reset. Latency counts cycles from the one in which a
vector was accepted (``i_valid & i_ready``) to the one in which it was
delivered (``o_valid & o_ready``). The verdict, and whether the stream
passed, is :meth:`StreamChecker.result`, a :class:`~cubispec.sim.result.SimResult`.
"""

import numpy as np

from ..model.codes import edge_codes as model_edge_codes
from .result import Mismatch, SimResult

__all__ = ["StreamChecker", "user_tag", "edge_codes", "random_stimulus"]

_MASK64 = (1 << 64) - 1


def user_tag(index, bits):
    """The user bits a bench sends with vector ``index``: the low ``bits``
    bits of splitmix64 of the index (distinct neighbours, every bit used);
    ``harness.cpp`` uses the same mixer."""
    z = (index * 0x9E3779B97F4A7C15 + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return (z ^ (z >> 31)) & ((1 << bits) - 1)


class StreamChecker:
    """Scoreboard of one stream of vectors through the unit.

    Parameters
    ----------
    material, x, expected : sequence of int
        Per vector, in stream order: ROM index, input code, expected output.
    latency : int or None
        Minimum cycles from acceptance to delivery (``None``: not checked).
    max_report : int
        How many failures to keep as text in :attr:`messages`.
    user_bits : int
        Width of the unit's user bits (0: none); vector ``i`` carries
        :func:`user_tag` ``(i, user_bits)``.
    """

    def __init__(self, material, x, expected, latency=None, max_report=10, user_bits=0):
        self.x = [int(v) for v in np.asarray(x).ravel()]
        self.expected = [int(v) for v in np.asarray(expected).ravel()]
        self.material = [int(v) for v in np.broadcast_to(np.asarray(material), (len(self.x),))]
        if len(self.expected) != len(self.x):
            raise ValueError(f"expected has {len(self.expected)} codes for {len(self.x)} inputs")
        self.latency = latency
        self.max_report = max_report
        self.user_bits = user_bits
        self.total = len(self.x)
        self.in_idx = 0
        self.out_idx = 0
        self.cycles = 0
        self.mismatches = 0
        self.protocol_errors = 0
        self.protocol_error = None
        self.first_mismatch = None
        self.min_latency = None
        self.max_latency = None
        self.resets = 0
        self.resent_after_reset = 0
        self.messages = []
        self._accept = {}
        self._held = None
        self._in_reset = False

    # -- driving -------------------------------------------------------------
    @property
    def done(self):
        """Every vector has been delivered."""
        return self.out_idx >= self.total

    def current(self):
        """``(material, x)`` of the vector to present next, or ``None`` when all were accepted."""
        if self.in_idx >= self.total:
            return None
        return self.material[self.in_idx], self.x[self.in_idx]

    def current_user(self):
        """The user bits to present with :meth:`current`'s vector."""
        return user_tag(self.in_idx, self.user_bits)

    # -- checking ------------------------------------------------------------
    def _protocol(self, what):
        text = f"cycle {self.cycles}: {what}"
        if self.protocol_errors == 0:
            self.protocol_error = text
        if len(self.messages) < self.max_report:
            self.messages.append("PROTOCOL " + text)
        self.protocol_errors += 1

    def cycle(self, *, rst, i_valid, i_ready, o_valid, o_ready, o_y, o_user=0):
        """Record one clock cycle's handshake, sampled before the rising edge.

        ``i_valid`` must be what the driver presented with :meth:`current`
        (and :meth:`current_user`).
        Returns ``True`` if the presented vector was accepted.
        """
        accepted = False
        if rst:
            if not self._in_reset:
                # The vectors in flight are lost: present them again after the reset.
                self._in_reset = True
                self.resets += 1
                self.resent_after_reset += self.in_idx - self.out_idx
                self.in_idx = self.out_idx
                self._accept.clear()
            self._held = None
        else:
            if self._in_reset:
                self._in_reset = False
                if o_valid:
                    self._protocol("o_valid high in the first cycle after reset")
            y, user = int(o_y), int(o_user)
            if self._held is not None and (not o_valid or (y, user) != self._held):
                self._protocol("o_valid/o_y/o_user changed while o_ready was low")
            if o_valid and o_ready:
                if self.out_idx >= self.in_idx:
                    self._protocol("o_valid high with no vector in flight")
                else:
                    self._deliver(y, user)
            self._held = (y, user) if (o_valid and not o_ready) else None
            if i_valid and i_ready:
                if self.in_idx >= self.total:
                    self._protocol("driver presented a vector past the end of the stream")
                else:
                    self._accept[self.in_idx] = self.cycles
                    self.in_idx += 1
                    accepted = True
        self.cycles += 1
        return accepted

    def _deliver(self, y, user):
        i = self.out_idx
        sent = user_tag(i, self.user_bits)
        if user != sent:
            self._protocol(f"vector {i} came out with user bits {user:#x}, its input carried {sent:#x}")
        lat = self.cycles - self._accept.pop(i)
        self.min_latency = lat if self.min_latency is None else min(self.min_latency, lat)
        self.max_latency = lat if self.max_latency is None else max(self.max_latency, lat)
        if self.latency is not None and lat < self.latency:
            self._protocol(f"vector {i} delivered after {lat} cycles, below the latency {self.latency}")
        e = self.expected[i]
        if y != e:
            if self.first_mismatch is None:
                self.first_mismatch = Mismatch(i, i, self.material[i], self.x[i], e, y, self.cycles)
            if len(self.messages) < self.max_report:
                self.messages.append(f"MISMATCH vector {i} (cycle {self.cycles}): material {self.material[i]} "
                                     f"x {self.x[i]} expected {e} got {y}")
            self.mismatches += 1
        self.out_idx += 1

    def result(self, engine, seconds, **run):
        """The verdict so far as a :class:`~cubispec.sim.result.SimResult`
        of ``engine`` that simulated ``seconds``; ``run`` gives the rest of
        its fields (``build_seconds``, ``exhaustive`` ...)."""
        return SimResult(engine=engine, vectors=self.out_idx, total=self.total, mismatches=self.mismatches,
                         first_mismatch=self.first_mismatch, cycles=self.cycles, seconds=seconds,
                         min_latency=self.min_latency, max_latency=self.max_latency,
                         protocol_errors=self.protocol_errors, protocol_error=self.protocol_error,
                         resets=self.resets, resent_after_reset=self.resent_after_reset, latency=self.latency,
                         **run)


def edge_codes(cfg, rom):
    """Every material's edge codes (:func:`cubispec.model.codes.edge_codes`),
    as ``(material, x)`` arrays."""
    pairs = [(i, code) for i in range(len(rom)) for code, _ in model_edge_codes(cfg, rom, i)]
    return (np.array([m for m, _ in pairs], dtype=np.int64), np.array([x for _, x in pairs], dtype=np.int64))


def random_stimulus(cfg, rom, vectors, seed=0, edges=True):
    """``vectors`` random ``(material, x)`` pairs, preceded by :func:`edge_codes`
    when ``edges`` (so there may be more than ``vectors`` in all)."""
    rng = np.random.default_rng(seed)
    mats = rng.integers(0, len(rom), size=int(vectors))
    xs = rng.integers(0, cfg.x.max_code + 1, size=int(vectors))
    if edges:
        em, ex = edge_codes(cfg, rom)
        mats, xs = np.concatenate([em, mats]), np.concatenate([ex, xs])
    return mats.astype(np.int64), xs.astype(np.int64)
