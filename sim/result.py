"""The verdict of a simulation proof: :class:`SimResult`, and the :class:`Mismatch` it names.

Every simulation of the unit against the golden model ends in one
:class:`SimResult`: a run of the bulk Verilator harness
(:func:`~cubispec.sim.verilator.run_harness`), one range of the streamed
exhaustive proof and the whole proof merged (:mod:`cubispec.sim.proof`), a
run of the Amaranth engine or of the cocotb bench
(:meth:`~cubispec.sim.stream.StreamChecker.result`), and what
:func:`~cubispec.sim.engines.simulate` returns. ``cubispec sim`` prints its
:meth:`~SimResult.describe` line, or its :meth:`~SimResult.as_dict` (with the
tool versions and the measured accuracy) as JSON; ``cubispec demo`` writes
that JSON to ``proof.json``.
"""

from dataclasses import dataclass

__all__ = ["Mismatch", "SimResult"]


@dataclass(frozen=True)
class Mismatch:
    """The first vector whose output differed from the expected code.

    ``index`` counts delivered vectors from 0, ``position`` is the vector's
    place in the stimulus arrays, ``cycle`` the cycle it was delivered in.
    """

    index: int
    position: int
    material: int
    x: int
    expected: int
    got: int
    cycle: int

    def __str__(self):
        return (f"vector {self.index} material {self.material} x {self.x} "
                f"expected {self.expected} got {self.got}")


@dataclass(frozen=True)
class SimResult:
    """The verdict of one simulation of the unit against the golden model.

    A run passes when every vector it was to deliver came out (``vectors ==
    total``), each equal to its expected code, with no protocol error.

    Attributes
    ----------
    engine : str
        What simulated the unit: ``"verilator"`` (the bulk C++ harness),
        ``"amaranth"`` or ``"cocotb"``.
    vectors : int
        Vectors delivered and compared.
    total : int
        Vectors the run was to deliver.
    mismatches : int
    first_mismatch : Mismatch or None
    cycles : int
        Clock cycles simulated (summed over every run of a proof).
    seconds : float
        Simulation time (for Verilator the harness's own loop, build and
        stimulus excluded; for a streamed proof the wall time of its ranges).
    cpu_seconds : float or None
        One harness run's loop in CPU time of its thread (``None`` for the
        rest): what it cost a core, whatever else the machine ran.
    min_latency, max_latency : int or None
        Observed cycles from acceptance to delivery.
    protocol_errors : int
    protocol_error : str or None
        The first protocol error (handshake, latency, stall, user bits).
    resets : int
        Mid-stream resets that took place.
    resent_after_reset : int
        Vectors in flight that a reset lost and that were sent again.
    latency : int or None
        The unit's latency in cycles (:attr:`SpecularUnit.latency`); ``None``
        when the run was not told it.
    exhaustive : bool
        Every input code of every material.
    backpressure : bool
        ``o_ready`` was driven low at random.
    build_seconds : float or None
        Emitting and compiling, before the simulation (``None``: not timed,
        as for one harness run or one range).
    unit : dict or None
        Which unit ran: ``multiplier_stages``, ``schedule``, ``prune`` and
        what was pruned.
    runs : int
        Separate runs from reset (the ranges of a streamed proof).
    ranges : tuple of dict
        For a streamed proof, each range's codes (``lo``, ``hi``), vectors,
        seconds, its loop's CPU seconds (``cpu_seconds``) and host
        (:mod:`.proof`); a range's own result holds its one.
    workers : int or None
        Local processes the ranges ran on (1: this one; ``None`` on a Dask cluster).
    scheduler : str or None
        The Dask scheduler they ran on, if any.
    measured, predicted : tuple or None
        For a streamed proof given the zones, per material the errors
        against x^n of the output codes the simulated unit delivered on every
        input code ``0 .. 1.0``, and of the golden model's codes
        (:class:`~cubispec.model.metrics.ZoneErrors`; a range's own result
        holds its :class:`~cubispec.model.metrics.ZoneAccumulator`); ``None``
        otherwise.
    returncode : int or None
        The harness process's exit status, or a loaded harness job's status
        (``None`` for a merged proof and the Python engines).
    wall_seconds : float or None
        One harness run's time with writing the stimulus and starting the process.
    stderr : str
        One harness run's standard error (a line per mismatch or protocol
        error, up to its report limit).
    outputs : numpy.ndarray or None
        The output codes one harness run delivered, in stimulus order (asked
        for with ``run_harness(outputs=True)``).
    """

    engine: str
    vectors: int
    total: int
    mismatches: int
    first_mismatch: Mismatch | None
    cycles: int
    seconds: float
    min_latency: int | None
    max_latency: int | None
    protocol_errors: int
    protocol_error: str | None
    resets: int = 0
    resent_after_reset: int = 0
    latency: int | None = None
    exhaustive: bool = False
    backpressure: bool = True
    build_seconds: float | None = None
    unit: dict | None = None
    runs: int = 1
    ranges: tuple = ()
    workers: int | None = 1
    scheduler: str | None = None
    measured: tuple | None = None
    predicted: tuple | None = None
    returncode: int | None = None
    wall_seconds: float | None = None
    stderr: str = ""
    outputs: object = None
    cpu_seconds: float | None = None

    @property
    def passed(self):
        """Every vector delivered, each right, and no protocol error."""
        return self.mismatches == 0 and self.protocol_errors == 0 and self.vectors == self.total

    @property
    def vectors_per_second(self):
        """Vectors delivered per second of :attr:`seconds` (0 when no time was measured)."""
        return self.vectors / self.seconds if self.seconds > 0 else 0.0

    def describe(self):
        """The verdict line: ``PASS`` or ``FAIL``, the engine, the vectors,
        the rate, the unit's latency, the first mismatch and the first
        protocol error, and the build time and where the ranges ran."""
        text = (f"{'PASS' if self.passed else 'FAIL'} {self.engine}: {self.vectors} vectors"
                f"{' (exhaustive)' if self.exhaustive else ''}, {self.mismatches} mismatches, "
                f"{self.vectors_per_second:,.0f} vectors/s")
        if self.latency is not None:
            text += f", latency {self.latency}"
        if self.first_mismatch:
            text += f"; first mismatch: {self.first_mismatch}"
        if self.protocol_error:
            text += f"; {self.protocol_error}"
        if self.build_seconds is not None:
            where = (f", {self.runs} range{'s' if self.runs != 1 else ''} on "
                     f"{self.scheduler or f'{self.workers} process(es)'}"
                     if self.ranges else "")
            text += f" (build {self.build_seconds:.1f} s{where})"
        return text

    def as_dict(self):
        """The JSON record (``cubispec sim --json`` and ``proof.json`` add
        ``tools`` and ``accuracy``); its keys are stable."""
        fm = self.first_mismatch
        return {"engine": self.engine, "exhaustive": self.exhaustive, "backpressure": self.backpressure,
                "vectors": self.vectors, "expected_vectors": self.total, "mismatches": self.mismatches,
                "first_mismatch": None if fm is None else {"vector": fm.index, "material": fm.material, "x": fm.x,
                                                           "expected": fm.expected, "got": fm.got},
                "protocol_errors": self.protocol_errors, "protocol_error": self.protocol_error,
                "passed": self.passed, "latency": self.latency, "cycles": self.cycles,
                "seconds": self.seconds, "vectors_per_second": self.vectors_per_second,
                "build_seconds": self.build_seconds, "workers": self.workers, "scheduler": self.scheduler,
                "runs": self.runs, "ranges": [dict(r) for r in self.ranges], "unit": self.unit}
