"""Faults planted in each timed family's netlist, and whether the netlist proof catches each.

The unit is the netlist tests' small one (tests/sim/test_netlist.py: two
materials, 8 input bits, 512 vectors) built for each target with inferred
products, synthesised by Yosys alone (``flow.unit_netlist``) and proven with
the family's cell models (``sim.netlist.target_models``). The real netlist
must pass; then, each in a netlist of its own:

* **LUT**: the ``INIT`` table of one LUT complemented, for several LUTs in
  the netlist's order (every parameter of a GateMate ``CC_L2T4``'s table);
* **carry**: the first carry cell's carry-in that is a net (CCU2C ``CIN``,
  SB_CARRY and CC_ADDF ``CI``) tied to 1;
* **DSP**: the two lowest bits of the first multiplier's ``A`` (else ``B``)
  operand swapped where they are two different nets.

A kind the netlist has no cell for is said, not counted. Exit status 1 when
the real netlist fails or a planted fault passes.

Run::

    python benchmarks/bench_faults.py [--targets ecp5-25k,ice40-up5k,...] [--luts 3] [--json]
"""

import argparse
import json
import re
import sys
import tempfile
import time
from pathlib import Path

from cubispec.hw.verilog import verilog_text
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.netlist import prove_netlist, target_models
from cubispec.tools.targets import flow, parse_target

ROOT = Path(__file__).resolve().parent.parent
TARGETS = ("ecp5-25k", "ice40-up5k", "nexus-LIFCL-40", "gatemate-CCGM1A1")


def small_scene(target):
    """The netlist tests' small scene, on ``target``, products inferred."""
    text = (ROOT / "tests" / "sim" / "test_netlist.py").read_text().split('SMALL = """')[1].split('"""')[0]
    return text.replace('dsp = "ecp5"', f'dsp = "inferred"\ntarget = "{target}"')


# A LUT's table: 16'h..., 4'h... (ECP5, iCE40, GateMate) or "0x..." (Nexus).
_TABLE = re.compile(r"\.(?:INIT|LUT_INIT|INIT_L\d\d)\((?:(\d+)'h([0-9a-fA-F]+)|\"0x([0-9a-fA-F]+)\")\)")
_CARRY_IN = re.compile(r"^\s*(?:CCU2C|CCU2|SB_CARRY|CC_ADDF) .*?\.(CIN|CI)\(([A-Za-z_\\][^)]*)\)", re.M | re.S)
_MULT = re.compile(r"^\s*(MULT18X18D|MULT18X18|SB_MAC16|CC_MULT)\b.*?\);\n", re.M | re.S)


def _instance_name(netlist, at):
    """The name of the cell instance whose parameter list holds offset ``at``."""
    m = re.compile(r"\n\s*\)\s*(\S+)\s*\(").search(netlist, at)
    return m.group(1).lstrip("\\") if m else ""


def lut_faults(netlist, count):
    """``[(label, netlist)]``: ``count`` LUT tables complemented, one each:
    first those of the LUTs that compute an output register's input (an
    instance named after ``o_y``, where synthesis names them so), then the
    others in the netlist's order. A LUT elsewhere may be one whose
    complement no input reaches (the clamp's compare of a sum that never
    overflows), and the netlist is then still the unit."""
    out = []
    tables = sorted(_TABLE.finditer(netlist), key=lambda m: not _instance_name(netlist, m.end()).startswith("o_y"))
    for m in tables[:count]:
        if m.group(3) is not None:
            digits = m.group(3)
            wrong = f'"0x{int(digits, 16) ^ ((1 << 4 * len(digits)) - 1):0{len(digits)}x}"'
        else:
            bits = int(m.group(1))
            wrong = f"{bits}'h{int(m.group(2), 16) ^ ((1 << bits) - 1):0{len(m.group(2))}x}"
        start = m.start() + m.group(0).index("(") + 1
        out.append((f"LUT {_instance_name(netlist, m.end())}: {m.group(0)} -> {wrong}",
                     netlist[:start] + wrong + netlist[m.end() - 1:]))
    return out


def carry_fault(netlist):
    """``(label, netlist)`` with the first net carry-in tied to 1, or ``None``."""
    m = _CARRY_IN.search(netlist)
    if m is None:
        return None
    return (f"carry-in .{m.group(1)}({m.group(2).strip()}) -> 1'h1",
            netlist[:m.start(2)] + "1'h1" + netlist[m.end(2):])


def dsp_fault(netlist):
    """``(label, netlist)`` with the two lowest bits of a multiplier's A (else
    B) operand swapped where they are two different nets, or ``None``."""
    for m in _MULT.finditer(netlist):
        inst = m.group(0)
        for port in "AB":
            scalar = dict(re.findall(rf"\.{port}([01])\(([^)]*)\)", inst))
            cat = re.search(rf"\.{port}\(\{{([^}}]*)\}}\)", inst)
            if len(scalar) == 2 and scalar["0"] != scalar["1"]:
                lo, hi = f".{port}0({scalar['0']})", f".{port}1({scalar['1']})"
                swapped = inst.replace(lo, "\0").replace(hi, f".{port}1({scalar['0']})").replace(
                    "\0", f".{port}0({scalar['1']})")
            elif cat is not None:
                parts = [q.strip() for q in cat.group(1).split(",")]
                if len(parts) < 2 or parts[-1] == parts[-2]:
                    continue
                parts[-1], parts[-2] = parts[-2], parts[-1]
                swapped = inst[:cat.start(1)] + " " + ", ".join(parts) + " " + inst[cat.end(1):]
            else:
                continue
            return (f"{m.group(1)} operand bits {port}[0] and {port}[1] swapped",
                    netlist[:m.start()] + swapped + netlist[m.end():])
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--targets", default=",".join(TARGETS), help=f"comma-separated (default {','.join(TARGETS)})")
    ap.add_argument("--luts", type=int, default=3, help="LUT tables to complement, one netlist each (default 3)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    args = ap.parse_args(argv)
    say = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    rows, bad = [], 0
    with tempfile.TemporaryDirectory(prefix="bench-faults-") as tmp:
        for target in (t for t in args.targets.split(",") if t):
            fpga, _ = parse_target(target)
            work = Path(tmp) / target
            work.mkdir()
            p = plan(parse_scene(small_scene(target), str(work / "small.toml")))
            text = verilog_text(p.unit)
            net = flow.unit_netlist(text, "specular", target=target).read_text()
            models = [m for m, _ in target_models(fpga, net, work)]
            faults = [("none (the real netlist)", net), *lut_faults(net, args.luts)]
            faults += [f for f in (carry_fault(net), dsp_fault(net)) if f is not None]
            for i, (label, text_i) in enumerate(faults):
                path = work / f"fault{i}.v"
                path.write_text(text_i)
                sub = work / f"fault{i}"
                sub.mkdir()
                t0 = time.perf_counter()
                res, _ = prove_netlist(p.unit, text, path, models, work=sub, workers=1)
                caught = not res.passed
                ok = caught != (i == 0)
                bad += not ok
                fm = res.first_mismatch
                rows.append({"target": target, "fault": label, "passed": res.passed, "mismatches": res.mismatches,
                             "first": None if fm is None else {"material": fm.material, "x": fm.x,
                                                               "expected": fm.expected, "got": fm.got},
                             "protocol_error": res.protocol_error, "seconds": time.perf_counter() - t0, "ok": ok})
                verdict = "PASS" if res.passed else (f"caught: {res.mismatches} mismatches" if res.mismatches else
                                                     f"caught: {res.protocol_error}")
                say(f"{target:<18} {label[:70]:<70} {verdict}{'' if ok else '  <- WRONG'}")
            if carry_fault(net) is None:
                say(f"{target:<18} no carry cell with a net carry-in in this netlist")
            if dsp_fault(net) is None:
                say(f"{target:<18} no multiplier with two distinct low operand bits in this netlist")
    say(f"\n{sum(r['ok'] for r in rows)} of {len(rows)} as they should be"
        f" (the real netlists pass, every planted fault is caught)")
    if args.json:
        print(json.dumps(rows, indent=2))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
