"""The unit's Fmax over a matrix of scenes, against the bare multiplier of the same run.

Each scene of :data:`cubispec.analysis.synthesis.MATRIX` (the default scene
and ``scenes/matrix/``) is synthesised at its own depth on an FPGA target
(``--target``, default the registry's default; ``cubispec targets`` lists
them) with Yosys and nextpnr over three
placement seeds, in worker processes, with the cache of
``tools/targets/flow.py``. Prints per scene the median Fmax, its ratio to the
bare 18x18 multiplier's median, DSP blocks against the 18x18 blocks its
products need, LUTs, carry cells, FF and latency; then the worst ratio and
its critical path. Exit status 1 when a scene is below 0.95x the bare
multiplier, or when a unit's netlist after synthesis is not the unit
(each row's netlist is proven, :mod:`cubispec.analysis.netlist`), or when a
tool fails on a scene (its row says how). A scene that does not fit the
device is listed with the reason and not synthesised;
on an estimate target (synthesis alone) the table has resources and no Fmax,
and the exit status is 0 unless a netlist is not the unit or a tool failed.

Run::

    python benchmarks/bench_synth.py [--jobs 2] [--seeds 1,2,3] [--dsp scene|inferred|FAMILY] [--target T]
        [--json out.json] [--markdown out.md] [SCENE ...]
"""

import argparse
import json
import sys
import time
from pathlib import Path

from cubispec.analysis.synthesis import matrix_scenes, synth_matrix
from cubispec.report.synthesis import matrix_markdown
from cubispec.tools.output import jsonable, progress
from cubispec.tools.targets import dsp_modes, parse_target, target_names

ROOT = Path(__file__).resolve().parent.parent

FLOOR = 0.95


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*", help="scene files (default: the matrix)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--json", default=None)
    ap.add_argument("--markdown", default=None)
    ap.add_argument("--dsp", choices=("scene", *dsp_modes()), default="scene",
                    help="how every timed unit writes its limb products (default: as each scene says)")
    ap.add_argument("--target", choices=target_names(), default=None, metavar="FAMILY-DEVICE",
                    help="the FPGA target (default: the registry's default; cubispec targets lists them)")
    args = ap.parse_args(argv)
    fpga, _ = parse_target(args.target)
    if args.dsp not in ("scene", "inferred") and args.dsp != fpga.family:
        args.dsp = "inferred"     # another family's primitive: the target's portable products
    paths = [Path(p) for p in args.scenes] or matrix_scenes(ROOT)
    t0 = time.perf_counter()
    result = synth_matrix(paths, seeds=tuple(int(s) for s in args.seeds.split(",")), jobs=args.jobs,
                          dsp=None if args.dsp == "scene" else args.dsp, progress=progress, target=args.target)
    text = matrix_markdown(result)
    print(text)
    print(f"{len(paths)} scenes in {time.perf_counter() - t0:.0f} s with {args.jobs} worker(s)")
    if args.markdown:
        Path(args.markdown).write_text(text)
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable({**result, "baseline": result["baseline"].as_dict()}),
                                              indent=1) + "\n")
    failed = [r["name"] for r in result["rows"] if r.get("failed")]
    if failed:       # a tool that crashed on a scene: that scene is measured by nothing
        print(f"synthesis failed on: {', '.join(failed)}", file=sys.stderr)
    unproven = [r["name"] for r in result["rows"] if r.get("netlist", {}).get("proven") is False]
    if unproven:     # a netlist after synthesis that is not the unit fails the benchmark, whatever its Fmax
        print(f"netlist NOT the unit after synthesis: {', '.join(unproven)}", file=sys.stderr)
        return 1
    return 0 if not failed and (result["worst"] is None or result["worst"]["ratio"] >= FLOOR) else 1


if __name__ == "__main__":
    sys.exit(main())
