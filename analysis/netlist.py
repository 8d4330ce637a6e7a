"""A synthesised unit's netlist proven bit-exact against the golden model: the ``netlist`` record.

:func:`netlist_proof` is what ``cubispec synth`` (and everything that
synthesises through :func:`cubispec.analysis.synthesis.synth_scene`) runs on
the unit it reports: the post-synthesis netlist of the unit alone
(:func:`cubispec.tools.targets.flow.unit_netlist`: why alone is said there),
proven through the unit's ports with the target's cell models
(:func:`cubispec.sim.netlist.prove_netlist`: every input code of every
material, random gaps and back-pressure, mid-stream resets, the user tags).
The record is cached beside the synthesis results, keyed by the netlist, the
models, the unit's Verilog and the proof's harness and options.

A family whose cells Yosys ships no simulation models of
(:attr:`~cubispec.tools.targets.base.Target.cell_models` ``== ()``) gets a
record that says so (``proven: None`` and the reason), never none.
"""

import json
import tempfile
import time
from pathlib import Path

from cubispec.hw.verilog import verilog_text
from cubispec.hw.vendor import sim_models
from cubispec.tools.files import content_key, write_atomic
from cubispec.tools.targets import parse_target
from cubispec.tools.targets.flow import default_cache_dir, unit_netlist
from cubispec.tools.output import quiet

__all__ = ["SYNTHESIS", "SKIPPED", "netlist_proof", "netlist_record", "unproven_record", "skipped_record",
           "record_text", "NetlistMismatch"]

#: The ``stage`` of a record of the netlist after synthesis.
SYNTHESIS = "synthesis"

#: The reason of a record of a proof skipped on request.
SKIPPED = "not proven: skipped (--no-netlist-proof)"

#: Bumped when the proof or its record changes: part of the cache key.
PROOF_VERSION = 2


class NetlistMismatch(RuntimeError):
    """A synthesised netlist is not the unit: a synthesis tool's bug (or its cell models')."""


def skipped_record(stage=SYNTHESIS):
    """The record of a netlist proof skipped on request (``--no-netlist-proof``)."""
    return unproven_record(stage, SKIPPED)


def netlist_proof(spec, target=None, cache_dir=None, progress=None, verilog=None):
    """The ``netlist`` record of the unit ``spec`` synthesised for ``target``.

    Parameters
    ----------
    spec : UnitSpec
    target : str or None
        ``"<family>-<device>"`` (``None``: the default target).
    cache_dir : path-like or None
        The synthesis cache (``None``: :func:`~cubispec.tools.targets.flow.default_cache_dir`).
    progress : callable or None
    verilog : str or None
        The unit's Verilog (default: :func:`cubispec.hw.verilog.verilog_text`
        of ``spec``), with no simulation model: synthesis takes the vendor's cells.

    Returns
    -------
    dict
        :func:`cubispec.sim.netlist.netlist_record` (``proven`` ``True`` or
        ``False``), or, for a family with no cell models,
        :func:`~cubispec.sim.netlist.unproven_record` naming why.
    """
    # Not at module top: every command imports this module (cli/main, through
    # analysis/synthesis), and the simulators (sim/: the harness, the proof's
    # process pool) would slow the start of each.
    from cubispec.sim.netlist import (PROOF_OPTIONS, models_text, prove_netlist, reset_cycles, target_models,
                                      unmodelled_cells)
    from cubispec.sim.toolchain import verilator_version
    from cubispec.sim.verilator import HARNESS_SOURCE, HarnessError
    progress = progress or quiet
    fpga, _ = parse_target(target, key="target")
    if not fpga.cell_models:
        return unproven_record(SYNTHESIS, f"not proven: Yosys ships no simulation models of the {fpga.title} "
                                          f"cells (Target.cell_models is empty)")
    cache_dir = Path(default_cache_dir() if cache_dir is None else cache_dir)
    text = verilog_text(spec) if verilog is None else verilog
    t0 = time.perf_counter()
    path = unit_netlist(text, "specular", target=fpga.name(), cache_dir=cache_dir, progress=progress,
                        label="the unit")
    netlist = path.read_text()
    with tempfile.TemporaryDirectory(prefix="cubispec-netproof-") as work:
        models = target_models(fpga, netlist, work)
        shipped = models_text([p for p, _ in models])
        bare = unmodelled_cells(netlist, shipped)
        if bare:
            # Gowin's MULT18X18, for one: Yosys ships only its blackbox. Said, never a pass.
            return {**unproven_record(SYNTHESIS, f"not proven: Yosys ships no simulation model of the "
                                                 f"{fpga.title} cell(s) {', '.join(bare[:8])} this netlist uses"),
                    "models": [{"file": Path(p).name, "source": s} for p, s in models]}
        key = content_key({"proof": PROOF_VERSION, "netlist": netlist, "unit": text,
                           "models": shipped,
                           "sources": [s for _, s in models], "options": repr(PROOF_OPTIONS),
                           "resets": repr(reset_cycles((spec.cfg.x.max_code + 1) * len(spec.rom))),
                           "harness": HARNESS_SOURCE.read_text(), "verilator": verilator_version(),
                           "sim_models": sorted(sim_models(spec))})
        cached = cache_dir / f"netproof-{key}.json"
        try:
            return json.loads(cached.read_text())
        except (OSError, ValueError):
            pass
        progress(f"proving the {fpga.title} netlist of the unit after synthesis "
                 f"({len(spec.rom)} material(s) x {spec.cfg.x.max_code + 1} codes)")
        try:
            res, _ = prove_netlist(spec, text, path, [p for p, _ in models], work=work)
        except HarnessError as e:
            # Not a verdict on the netlist: its cell models do not build. Said in the record, not cached
            # (the models or Verilator may change), never a pass.
            first = next((line for line in str(e).splitlines() if "%Error" in line), str(e).splitlines()[0])
            return {**unproven_record(SYNTHESIS, f"not proven: the harness does not build with the "
                                                 f"{fpga.title} cell models ({first.strip()[:200]})"),
                    "models": [{"file": Path(p).name, "source": s} for p, s in models]}
    record = netlist_record(SYNTHESIS, res, models, time.perf_counter() - t0)
    cache_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(cached, json.dumps(record))
    return record


def netlist_record(stage, res, models, seconds):
    """The JSON-ready ``netlist`` record of a proof (stable keys).

    ``stage``: ``"synthesis"`` or ``"place and route"``; ``res``: the
    :class:`~cubispec.sim.result.SimResult`; ``models``: ``(path, source)``
    pairs of :func:`cubispec.sim.netlist.target_models`; ``seconds``: the whole proof's wall time
    (writing the netlist, building and running the harness).
    """
    fm = res.first_mismatch
    return {"stage": stage, "proven": res.passed, "vectors": res.vectors, "expected_vectors": res.total,
            "mismatches": res.mismatches, "protocol_errors": res.protocol_errors,
            "protocol_error": res.protocol_error, "resets": res.resets,
            "first_mismatch": None if fm is None else {"vector": fm.index, "material": fm.material, "x": fm.x,
                                                       "expected": fm.expected, "got": fm.got},
            "seconds": round(seconds, 3), "run_seconds": round(res.seconds, 3),
            "vectors_per_second": round(res.vectors_per_second),
            "models": [{"file": Path(p).name, "source": s} for p, s in models], "reason": None}


def unproven_record(stage, reason):
    """The ``netlist`` record of a netlist not proven, and why (never left out silently)."""
    return {"stage": stage, "proven": None, "vectors": 0, "expected_vectors": 0, "mismatches": 0,
            "protocol_errors": 0, "protocol_error": None, "resets": 0, "first_mismatch": None, "seconds": 0.0,
            "run_seconds": 0.0, "vectors_per_second": 0, "models": [], "reason": reason}



def record_text(record):
    """One line of a ``netlist`` record: ``proven after synthesis: ...``,
    ``NOT the unit after synthesis: vector ...``, or why it is not proven."""
    if record["proven"] is None:
        return record["reason"]
    models = ", ".join(m["source"] for m in record["models"]) or "no cell models"
    if record["proven"]:
        return (f"proven after {record['stage']}: {record['vectors']:,} vectors, 0 mismatches, "
                f"{record['resets']} mid-stream resets, {record['seconds']:.1f} s "
                f"({record['vectors_per_second']:,} vectors/s); models: {models}")
    fm = record["first_mismatch"]
    first = (f"first mismatch vector {fm['vector']} material {fm['material']} x {fm['x']} expected "
             f"{fm['expected']} got {fm['got']}" if fm else record["protocol_error"]
             or f"{record['vectors']} of {record['expected_vectors']} vectors delivered")
    return (f"NOT the unit after {record['stage']}: {record['mismatches']} mismatches in {record['vectors']:,} "
            f"vectors; {first}; cell models: {models}")
