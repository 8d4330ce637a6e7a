"""``cubispec demo``: the main job (fit, summary, Verilog, exhaustive proof, report)."""

import contextlib
import io
import sys
import time
from pathlib import Path

from cubispec.cli.common import output_dir, plan_of
from cubispec.model.verdicts import MEETS
from cubispec.tools.files import write_atomic
from cubispec.tools.targets.flow import SynthError
from cubispec.tools.output import dumps, progress as _progress
from cubispec.hw.verilog import emit
from cubispec.analysis.measure import material_rows
from cubispec.report.build import build_report
from cubispec.report.summary import summary_markdown
from cubispec.cli.prove import RECORD, formal_files, run_formal
from cubispec.cli.sim import measure, report_sim, run_sim, verdict
from cubispec.report.cost import fronts_line
from cubispec.report.headline import headline_lines

__all__ = ["add_parser"]


def cmd_demo(args):
    t0 = time.perf_counter()
    output_dir(args.output)
    p = plan_of(args.scene)  # a bad scene stops here, before any output
    _progress(f"fitted and quantized {len(p.rom)} material(s) of {args.scene}")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    # The Verilog first: emit() refuses a directory it did not write, before
    # anything else lands in out/.
    _progress("generating Verilog")
    vdir = out / "verilog"
    manifest = emit(p.unit, vdir)
    _progress("exhaustive proof in Verilator (every input code of every material)")
    res = run_sim(p, "verilator", True, None, args.seed, None)
    _progress("formal proof of the stream protocol (every rst/i_valid/o_ready/input pattern)")
    formal, files = run_formal(p.unit)
    files, formal_rec = formal_files(formal, p.unit, args.scene, files)
    emit(p.unit, out / "formal", extra=files)
    _progress("measuring the simulated unit's outputs against x^n")
    rows = material_rows(p)
    accuracy = measure(p, res)
    # the proof's lines come after the headline, which needs the report
    with contextlib.redirect_stdout(io.StringIO()) as proof_lines:
        proof = report_sim(res, accuracy=accuracy)
    write_atomic(out / "proof.json", dumps(proof) + "\n")
    write_atomic(out / "summary.md", summary_markdown(p, rows, accuracy))
    write_atomic(out / "rom.txt", p.rom.dump() + "\n")
    _progress("report: errors against run time and hardware cost, pictures, stability, the paper's claims")
    try:
        rep = build_report(p, out / "report", progress=_progress, measured=accuracy, formal=formal_rec, synth=True,
                           proof={"verdict": "PASS" if res.mismatches == 0 else "FAIL", "vectors": res.vectors,
                                  "mismatches": res.mismatches})
    except SynthError as e:
        print(proof_lines.getvalue(), end="")
        print(f"cubispec demo: synthesis of the unit for the report failed: {e}", file=sys.stderr)
        return 1
    for line in headline_lines(rep["headline"]):
        print(line)
    print(proof_lines.getvalue(), end="")
    print(f"summary: {out / 'summary.md'}")
    print(f"verilog: {vdir / 'specular.v'} (manifest {vdir / 'specular.json'}, latency {manifest['latency']})")
    print(f"proof:   {out / 'proof.json'} ({res.vectors} vectors, {res.mismatches} mismatches)")
    print(f"formal:  {out / 'formal' / RECORD} ({formal.verdict}, {formal.solver}, "
          f"{sum(c.seconds for c in formal.checks):.1f} s)")
    print(f"report:  {out / 'report' / 'index.html'}")
    print(f"cost:    {fronts_line(rep['cost'])}")
    stab = rep["stability"]
    mats = [c for c in stab["cases"] if c["group"] == "scene"]
    print(f"budget:  {stab['budget']:g} whole-range abs on top of each fit (cubispec stability; verdicts in the "
          f"report): {sum(c['status'] == MEETS for c in mats)} of {len(mats)} material(s) meet it")
    for c in mats:
        if c["status"] != MEETS:
            print(f"  {c['label']}: {c['message']}")
    _progress(f"done in {time.perf_counter() - t0:.1f} s")
    return max(verdict(res, accuracy), 0 if formal.passed else 1)


def add_parser(sub):
    """Add ``demo`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("demo", description='The main job on one scene: fit and quantize, write the Verilog, prove it exhaustively in Verilator and its stream protocol formally, measure its accuracy on its own outputs, and write the summary and the report. Exit 1 if either proof fails.', help="the main job: fit, summary, Verilog and exhaustive proof")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    p.add_argument("-o", "--output", default="out", help="output directory (default out)")
    p.add_argument("--seed", type=int, default=1, help="seeds the proof's vector order and handshake (default 1)")
    p.set_defaults(func=cmd_demo)
    return p
