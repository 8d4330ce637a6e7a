"""Every unit of the synthesis matrix proven bit-exact after synthesis, on a target.

Each scene of :data:`cubispec.analysis.synthesis.MATRIX`, with its products
as the family's vendor primitives and inferred (``--dsp``), is synthesised by
Yosys alone (no placement) and its netlist proven against the golden model
through the unit's ports (:func:`cubispec.analysis.netlist.netlist_proof`:
every input code of every material, random gaps and back-pressure, mid-stream
resets; cached with the synthesis results). Prints a row per unit: vectors,
seconds, vectors per second and the verdict. Exit status 1 when a netlist is
not the unit.

Run::

    python benchmarks/bench_netlist.py [--target ecp5-25k] [--dsp FAMILY,inferred] [--json out.json] [SCENE ...]
"""

import argparse
import json
import sys
import time
from pathlib import Path

from cubispec.analysis.netlist import netlist_proof, record_text
from cubispec.analysis.synthesis import matrix_scenes, matrix_unit
from cubispec.hw.cost import plan_scene
from cubispec.tools.output import progress
from cubispec.tools.targets import parse_target

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*", help="scene files (default: the matrix)")
    ap.add_argument("--target", default=None, help="<family>-<device> (default: the registry's default)")
    ap.add_argument("--dsp", default=None,
                    help="comma-separated dsp modes (default: the family's primitive, if any, and inferred)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    fpga, device = parse_target(args.target)
    target = fpga.name(device)
    modes = (args.dsp.split(",") if args.dsp else
             [*([fpga.family] if fpga.vendor_dsp is not None else []), "inferred"])
    paths = [Path(p) for p in args.scenes] or matrix_scenes(ROOT)
    rows, seen, t0 = [], set(), time.perf_counter()
    for path in paths:
        plan = plan_scene(path)
        for dsp in modes:
            unit = matrix_unit(plan, dsp)
            if (path, unit.dsp) in seen:     # a schedule that takes no primitive: one unit in both modes
                continue
            seen.add((path, unit.dsp))
            rec = netlist_proof(unit, target=target, progress=progress)
            rows.append({"scene": path.stem, "dsp": unit.dsp, "netlist": rec})
            print(f"{path.stem:20} {unit.dsp:9} {record_text(rec)}", flush=True)
    failed = [r for r in rows if r["netlist"]["proven"] is False]
    print(f"{target}: {len(rows)} units, {sum(r['netlist']['proven'] is True for r in rows)} proven, "
          f"{len(failed)} not the unit, in {time.perf_counter() - t0:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"target": target, "rows": rows}, indent=1) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
