"""``cubispec prove``: the unit's stream protocol, proven formally (``docs/formal.md``)."""

import argparse
import sys
import tempfile
from importlib import metadata
from pathlib import Path

from cubispec.cli.args import integer
from cubispec.cli.common import output_dir, plan_of, print_json
from cubispec.hw.verilog import emit
from cubispec.model.errors import ConfigError
from cubispec.model.unit import TIMED_STAGES
from cubispec.tools.output import dumps, progress as _progress
from cubispec.tools.versions import versions

__all__ = ["RECORD", "add_parser", "run_formal", "formal_record", "formal_files"]

#: The file the proof's record goes to, beside the unit and its harnesses.
RECORD = "proof-formal.json"


# sim.formal is imported where it is used, not at module top: cli/main imports
# every command, and the simulators (sim/) would add 20 ms to the start of
# each (30 ms without bytecode caches).
def _solver(text):
    from cubispec.sim.formal import SOLVERS
    if text not in SOLVERS:
        raise argparse.ArgumentTypeError(f"--solver must be one of {', '.join(SOLVERS)}, not {text!r}")
    return text


def run_formal(spec, solver="yices", bmc_depth=None, progress=_progress, verilog=None, deep=False):
    """Prove ``spec`` in a scratch directory; returns the result and the
    files to keep: ``{name: text}`` (the harnesses, the cover's trace, and on
    a failure the counterexample as VCD and as a table). ``verilog``: the
    text to prove instead of the unit's own (:func:`~cubispec.sim.formal.prove_formal`)."""
    from cubispec.sim.formal import FormalError, prove_formal, read_vcd, trace_table  # see _solver
    with tempfile.TemporaryDirectory(prefix="cubispec-formal-") as tmp:
        work = Path(tmp)
        try:
            res = prove_formal(spec, work, solver=solver, bmc_depth=bmc_depth, progress=progress, verilog=verilog,
                               deep=deep)
        except FormalError as e:
            raise ConfigError(f"cubispec prove: {e}") from None
        files = {"protocol.sv": (work / "protocol.sv").read_text(), "data.sv": (work / "data.sv").read_text()}
        cover = next(c for c in res.checks if c.kind == "cover")
        if cover.vcd:
            files["cover.vcd"] = (work / cover.vcd).read_text()
        bad = res.failure
        if bad is not None and bad.vcd:
            files["counterexample.vcd"] = (work / bad.vcd).read_text()
            files["counterexample.txt"] = trace_table(read_vcd(work / bad.vcd)) + "\n"
    return res, files


def formal_record(res, spec, scene):
    """The JSON record of a formal proof (``proof-formal.json``)."""
    from cubispec.sim.formal import SOLVERS  # see _solver
    d = res.as_dict()
    d.update(verdict=res.verdict, summary=res.describe(), scene=str(scene),
             multiplier_stages=spec.multiplier_stages, prune=spec.prune, user_bits=spec.user_bits, dsp=spec.dsp,
             materials=len(spec.rom), structure=spec.cfg.structure,
             tools={**versions(), SOLVERS[res.solver]: metadata.version(SOLVERS[res.solver])})
    return d


def formal_files(res, spec, scene, files):
    """Every file a proof writes beside the unit's Verilog: the harnesses, the
    cover's trace, the record and (on a failure) the counterexample; and the record."""
    record = formal_record(res, spec, scene)
    record["traces"] = {k: f for k, f in (("cover", "cover.vcd"), ("counterexample", "counterexample.vcd"),
                                           ("counterexample_table", "counterexample.txt")) if f in files}
    return {**files, RECORD: dumps(record) + "\n"}, record


def cmd_prove(args):
    output_dir(args.output)
    p = plan_of(args.scene)
    spec = p.unit if args.depth is None else p.unit.at_depth(args.depth)
    res, files = run_formal(spec, args.solver, args.bmc_depth, deep=args.deep)
    files, record = formal_files(res, spec, args.scene, files)
    emit(spec, args.output, extra=files)
    if args.json:
        print_json(record)
    else:
        print(res.describe())
        bad = res.failure
        if bad is not None and bad.vcd:
            print(f"counterexample ({bad.kind}, {len(files['counterexample.txt'].splitlines()) - 1} cycles; "
                  f"VCD {Path(args.output) / 'counterexample.vcd'}):")
            print(files["counterexample.txt"], end="")
        print(f"record: {Path(args.output) / RECORD}", file=sys.stderr)
    return 0 if res.passed else 1


def add_parser(sub):
    """Add ``prove`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("prove", description="Prove the scene's unit formally, for every pattern of rst, i_valid, "
                       "o_ready and input: no item lost, duplicated or reordered, exact latency, outputs held "
                       "under stall, the i_ready rule, reset, and each item's output independent of the stalls "
                       "(BMC, k-induction and a cover with Yosys' smtbmc and a PyPI SMT solver). Writes the unit, its harnesses and "
                       "proof-formal.json; exit 1 if the proof fails.",
                       help="prove the stream protocol formally (every valid/ready/reset pattern)")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    p.add_argument("-o", "--output", required=True, help="output directory (created; an existing one must be empty "
                   "or hold a previous output)")
    p.add_argument("--depth", type=integer("--depth", 0, TIMED_STAGES), default=None,
                   help=f"multiplier_stages of the unit to prove, 0 .. {TIMED_STAGES} (default: the scene's)")
    p.add_argument("--solver", type=_solver, default="yices", help="yices, boolector or bitwuzla (default yices)")
    p.add_argument("--bmc-depth", type=integer("--bmc-depth", 1), default=None,
                   help="cycles of the protocol BMC (default and least: latency + 4)")
    p.add_argument("--deep", action="store_true",
                   help="BMC the data properties to the BMC depth too, not only the induction's 2 cycles "
                        "(minutes at multiplier_stages 4)")
    p.add_argument("--json", action="store_true", help="print proof-formal.json on stdout")
    p.set_defaults(func=cmd_prove)
    return p
