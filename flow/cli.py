"""The ``cubispec`` command line.

Every bad flag, value or scene ends with one line on stderr and exit status 2;
a failed proof (a mismatch) with exit status 1.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cubispec.flow.args import integer, number
from cubispec.model.errors import ConfigError
from cubispec.flow.output import progress as _progress
from cubispec.tools.versions import versions

__all__ = ["main"]


class UsageError(ConfigError):
    pass


class _Parser(argparse.ArgumentParser):
    # argparse prints the whole usage block; the convention here is one line.
    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


class _Counter:
    """A ``progress(done, total)`` callback that prints at most every 10 %."""

    def __init__(self, what):
        self.what, self.shown = what, -1

    def __call__(self, done, total):
        tenth = 10 * done // max(total, 1)
        if tenth != self.shown:
            self.shown = tenth
            _progress(f"{self.what}: {done:,} / {total:,} ({10 * tenth} %)")


def _print_json(obj):
    from cubispec.flow.output import dumps
    print(dumps(obj))


def _plan(path):
    # A scene with a [budget] gets the cheapest widths that meet it.
    from cubispec.flow.widths import plan_with_budget
    from cubispec.model.scene import load_scene
    return plan_with_budget(load_scene(path), progress=_progress)


# -- fit -----------------------------------------------------------------
def cmd_fit(args):
    from cubispec.model.fit import fit
    from cubispec.model.metrics import compare
    cubic = fit(args.n, args.variant, q=args.q, g=args.g)
    report = compare(cubic)
    if args.json:
        _print_json(report)
        return 0
    print(f"n = {cubic.n:g}, variant {cubic.variant}, Q = {report['q']}, G = {report['g']}")
    print(f"f(x) = {cubic.a:.10g} x^3 + {cubic.b:.10g} x^2 + {cubic.c:.10g} x;  0 below x = {cubic.cutoff:.8f}")
    print(f"zones: epicentre x >= r = {cubic.r:.8f}, blooming {cubic.l:.8f} <= x < r")
    print(f"{'':10} {'epi abs':>10} {'epi rel':>10} {'bloom abs':>10} {'total abs':>10} {'mean abs':>10}")
    for label, e in (("cubic", report["errors"]), ("Schlick", report["schlick"])):
        print(f"{label:10} {e['epicentre_abs']:10.5f} {100 * e['epicentre_rel']:9.3f}% {e['blooming_abs']:10.5f} "
              f"{e['total_abs']:10.5f} {e['mean_abs']:10.6f}")
    return 0


# -- info ----------------------------------------------------------------
def cmd_info(args):
    from cubispec.flow.summary import material_rows
    p = _plan(args.scene)
    rows = material_rows(p)
    cfg = p.cfg
    if args.json:
        _print_json({"scene": args.scene, "datapath": cfg.describe(), "rom_bits": p.rom.bits,
                     "rom_word_bits": p.rom.word_width, "materials": rows})
        return 0
    powers = f", x2 {cfg.x2_format!r}, x3 {cfg.x3_format!r}" if cfg.structure == "direct" else ""
    print(f"scene {args.scene}: {len(rows)} material(s), {cfg.structure} form, input {cfg.x!r}, "
          f"output {cfg.out!r}, coefficients a {cfg.a!r} b {cfg.b!r} c {cfg.c!r}{powers}")
    print(p.rom.dump())
    print(f"{'material':12} {'n':>8} {'epi abs':>9} {'epi rel':>9} {'bloom abs':>9} {'total abs':>9} {'mean abs':>9}")
    for r in rows:
        e = r["errors"]
        print(f"{r['name']:12} {r['n']:8g} {e['epicentre_abs']:9.5f} {100 * e['epicentre_rel']:8.3f}% "
              f"{e['blooming_abs']:9.5f} {e['total_abs']:9.5f} {e['mean_abs']:9.6f}")
    return 0


# -- eval ----------------------------------------------------------------
def _read_codes(text, source, n_materials, x_max):
    lines = text.splitlines()
    tokens = text.split()
    if len(tokens) != 2 * sum(1 for ln in lines if ln.strip()):
        for i, ln in enumerate(lines, 1):
            if ln.strip() and len(ln.split()) != 2:
                raise ConfigError(f"{source}:{i}: expected 'material_index x_code', not {ln.strip()!r}")
    try:
        arr = np.array(tokens, dtype=np.int64).reshape(-1, 2)
    except (ValueError, OverflowError):
        for i, ln in enumerate(lines, 1):
            for t in ln.split():
                try:
                    int(t)
                except ValueError:
                    raise ConfigError(f"{source}:{i}: expected integers, not {t!r}") from None
        raise ConfigError(f"{source}: a code does not fit 64 bits") from None
    material, x = arr[:, 0], arr[:, 1]
    for col, lo, hi, what in ((material, 0, n_materials - 1, "material index"), (x, 0, x_max, "x code")):
        bad = np.flatnonzero((col < lo) | (col > hi))
        if bad.size:
            row = int(bad[0])
            line = [i for i, ln in enumerate(lines, 1) if ln.strip()][row]
            raise ConfigError(f"{source}:{line}: {what} must be in {lo} .. {hi}, not {int(col[row])}")
    return material, x


def cmd_eval(args):
    from cubispec.model.golden import output_codes
    p = _plan(args.scene)
    if args.codes is None or args.codes == "-":
        text, source = sys.stdin.read(), "<stdin>"
    else:
        try:
            text, source = Path(args.codes).read_text(), args.codes
        except OSError as e:
            raise ConfigError(f"--codes: cannot read {args.codes!r} ({e.strerror})") from None
    material, x = _read_codes(text, source, len(p.rom), p.cfg.x.max_code)
    y = output_codes(p.cfg, p.rom, material, x).tolist()
    if y:
        sys.stdout.write("\n".join(map(str, y)) + "\n")
    return 0


# -- verilog -------------------------------------------------------------
def cmd_verilog(args):
    from cubispec.hw.verilog import emit
    p = _plan(args.scene)
    manifest = emit(p.unit, args.output)
    print(f"wrote {Path(args.output) / 'specular.v'} and {Path(args.output) / 'specular.json'} "
          f"(latency {manifest['latency']} cycles, {len(p.rom)} material(s))")
    return 0


# -- sim -----------------------------------------------------------------
def _run_sim(p, engine, exhaustive, vectors, seed, vcd):
    from cubispec.sim.engines import simulate
    return simulate(p.unit, engine=engine, exhaustive=exhaustive, vectors=vectors or 10000, seed=seed,
                    vcd=vcd, progress=_Counter(f"{engine} vectors"))


def _sim_dict(res):
    fm = res.first_mismatch
    return {"engine": res.engine, "exhaustive": res.exhaustive, "backpressure": res.backpressure,
            "vectors": res.vectors, "expected_vectors": res.total, "mismatches": res.mismatches,
            "first_mismatch": None if fm is None else {"vector": fm.index, "material": fm.material, "x": fm.x,
                                                       "expected": fm.expected, "got": fm.got},
            "protocol_errors": res.protocol_errors, "protocol_error": res.protocol_error,
            "passed": res.passed, "latency": res.latency, "cycles": res.cycles,
            "seconds": res.seconds, "vectors_per_second": res.vectors_per_second,
            "build_seconds": res.build_seconds, "unit": res.unit, "tools": versions()}


def _report_sim(res, as_json=False):
    d = _sim_dict(res)
    if as_json:
        _print_json(d)
    else:
        print(res.describe() + f" (build {res.build_seconds:.1f} s)")
    return d


def cmd_sim(args):
    if args.exhaustive and args.vectors:
        raise UsageError("cubispec sim: give --exhaustive or --vectors N, not both")
    vectors = args.vectors or (None if args.exhaustive else 10000)
    p = _plan(args.scene)
    if args.vcd:
        vcd_dir = Path(args.vcd).resolve().parent
        if not vcd_dir.is_dir():
            raise ConfigError(f"--vcd: directory {str(vcd_dir)!r} does not exist")
    res = _run_sim(p, args.engine, args.exhaustive, vectors, args.seed, args.vcd)
    _report_sim(res, args.json)
    return 0 if res.passed else 1


# -- demo ----------------------------------------------------------------
def cmd_demo(args):
    from cubispec.flow.report import build_report
    from cubispec.flow.output import dumps
    from cubispec.tools.files import write_atomic
    from cubispec.flow.summary import material_rows, summary_markdown
    from cubispec.hw.verilog import emit
    t0 = time.perf_counter()
    p = _plan(args.scene)  # a bad scene stops here, before any output
    _progress(f"fitted and quantized {len(p.rom)} material(s) of {args.scene}")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    # The Verilog first: emit() refuses a directory it did not write, before
    # anything else lands in out/.
    _progress("generating Verilog")
    vdir = out / "verilog"
    manifest = emit(p.unit, vdir)
    _progress("measuring the fixed-point unit on every input code")
    rows = material_rows(p)
    write_atomic(out / "summary.md", summary_markdown(p, rows))
    write_atomic(out / "rom.txt", p.rom.dump() + "\n")
    _progress("exhaustive proof in Verilator (every input code of every material)")
    res = _run_sim(p, "verilator", True, None, args.seed, None)
    proof = _report_sim(res)
    write_atomic(out / "proof.json", dumps(proof) + "\n")
    _progress("report: errors against run time, pictures, stability, the paper's claims")
    build_report(p, out / "report", progress=_progress)
    print(f"summary: {out / 'summary.md'}")
    print(f"verilog: {vdir / 'specular.v'} (manifest {vdir / 'specular.json'}, latency {manifest['latency']})")
    print(f"proof:   {out / 'proof.json'} ({res.vectors} vectors, {res.mismatches} mismatches)")
    print(f"report:  {out / 'report' / 'index.html'}")
    _progress(f"done in {time.perf_counter() - t0:.1f} s")
    return 0 if res.passed else 1


def build_parser():
    from cubispec.model.fit import VARIANTS
    ap = _Parser(prog="cubispec", description="Fit, quantize, generate and prove a cubic specular unit.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    f = sub.add_parser("fit", help="fit the cubic for one n and compare it with x^n and Schlick")
    f.add_argument("--n", required=True, type=number("--n", lo=1), help="shininess exponent, real >= 1")
    f.add_argument("--variant", default="interp", choices=VARIANTS)
    f.add_argument("--q", type=number("--q", 0, 1, lo_open=True, hi_open=True), default=None,
                   help="epicentre level Q (default 0.5)")
    f.add_argument("--g", type=number("--g", 0, 1, lo_open=True, hi_open=True), default=None,
                   help="blooming level G (default 1/18)")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=cmd_fit)

    i = sub.add_parser("info", help="quantized codes, formats and fixed-point errors of a scene")
    i.add_argument("scene")
    i.add_argument("--json", action="store_true")
    i.set_defaults(func=cmd_info)

    e = sub.add_parser("eval", help="golden-model output codes for lines 'material_index x_code'")
    e.add_argument("scene")
    e.add_argument("--codes", default=None, help="input file (default: stdin)")
    e.set_defaults(func=cmd_eval)

    v = sub.add_parser("verilog", help="write specular.v and specular.json")
    v.add_argument("scene")
    v.add_argument("-o", "--output", required=True, help="output directory")
    v.set_defaults(func=cmd_verilog)

    s = sub.add_parser("sim", help="prove the RTL against the golden model in simulation")
    s.add_argument("scene")
    s.add_argument("--engine", default="verilator", choices=("verilator", "amaranth"))
    s.add_argument("--exhaustive", action="store_true", help="every input code of every material")
    s.add_argument("--vectors", type=integer("--vectors", 1), default=None, help="random vectors (default 10000)")
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--vcd", default=None, help="write a waveform")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_sim)

    d = sub.add_parser("demo", help="the main job: fit, summary, Verilog and exhaustive proof")
    d.add_argument("scene")
    d.add_argument("-o", "--output", default="out")
    d.add_argument("--seed", type=int, default=1)
    d.set_defaults(func=cmd_demo)

    from cubispec.flow import report, stability, sweep, synth, widths
    for module in (sweep, widths, report, stability, synth):
        module.add_parser(sub)
    return ap


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except ConfigError as e:
        msg = str(e).replace("\n", " ")
        print(msg if msg.startswith("cubispec") else f"cubispec: {msg}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print("cubispec: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
