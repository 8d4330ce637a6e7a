"""``cubispec synth``: a scene's unit on its FPGA target, its resources and Fmax."""

import argparse
import json
import sys

from cubispec.cli.args import integer, number
from cubispec.analysis.netlist import record_text
from cubispec.cli.common import add_target
from cubispec.analysis.synthesis import scene_report, synth_scene
from cubispec.hw.cost import plan_scene
from cubispec.tools.output import progress as _progress
from cubispec.tools.targets import ESTIMATE, TARGETS, default_target
from cubispec.tools.targets.flow import SynthError, path_text, resources_text

__all__ = ["add_parser"]


def _choice_of(name, choices):
    def parse(text):
        if text not in choices:
            raise argparse.ArgumentTypeError(f"{name} must be one of {', '.join(choices)}, not {text!r}")
        return text
    return parse


def _all(attribute):
    """Every target's devices or packages, in registry order, once each (the
    scene's target checks its own when the scene is read)."""
    return tuple(dict.fromkeys(v for t in TARGETS.values() for v in getattr(t, attribute)))


def add_parser(subparsers):
    """Add ``synth`` to the CLI's subparsers; returns the parser (``func`` set)."""
    d = default_target()
    p = subparsers.add_parser("synth", description="Synthesise, place and route the scene's unit on its FPGA target (hardware.target) with Yosys and nextpnr (cached), beside the family's bare registered multiplier in the same run (18x18 on ECP5): Fmax, resources, latency; --clock picks the cheapest depth that meets a clock.", help="synthesise, place and route the unit on its FPGA (Fmax, cost)")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    add_target(p, "the unit is synthesised on")
    p.add_argument("--device", type=_choice_of("--device", _all("devices")), default=None,
                   help=f"the target's device (default: the scene's hardware.target, {d.name()} -> {d.default_device})")
    p.add_argument("--package", type=_choice_of("--package", _all("packages")), default=None,
                   help=f"the target's package (default: the family's, {d.default_package} for {d.title})")
    p.add_argument("--clock", type=number("--clock", lo=0, lo_open=True, unit="of MHz"), default=None,
                   help="MHz to meet: tries multiplier_stages 0 .. 4 and picks the cheapest that meets it")
    p.add_argument("--seeds", type=integer("--seeds", 1, 50), default=3, help="placement seeds (default 3)")
    p.add_argument("--no-netlist-proof", action="store_true",
                   help="do not prove the unit's netlist after synthesis against the golden model (by default "
                        "every input code of every material is, with the family's cell models; cached)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.set_defaults(func=cmd_synth)
    return p


def cmd_synth(args):
    """``cubispec synth``: returns the exit status (1 when a tool fails or the clock is not met)."""
    p = plan_scene(args.scene, _progress, target=args.target)   # progress: a metric that is n/a is said once
    try:
        out = synth_scene(p, clock_mhz=args.clock, device=args.device, package=args.package,
                          seeds=tuple(range(1, args.seeds + 1)), progress=_progress,
                          prove_netlist=not args.no_netlist_proof)
    except SynthError as e:
        print(f"cubispec synth: {e}", file=sys.stderr)
        return 1
    u, b = out["unit"], out["baseline"]
    if args.json:
        print(json.dumps(scene_report(out, args.scene), indent=2))
        return _netlist_status(out["netlist"]) or _clock_status(u)
    fpga = u.fpga
    if not fpga.timed:
        return _estimate_text(args, out, fpga)
    print(f"scene {args.scene}: {fpga.title}-{u.device} {u.package}, multiplier_stages = {out['stages']}, "
          f"seeds {', '.join(map(str, u.seeds))}")
    if out["choice"] is not None:
        print(f"depth: {out['choice'].reason} (tried "
              + ", ".join(f"{k}: {r.fmax_mhz:.1f} MHz" for k, r in out["tried"].items()) + ")")
    print(_unit_text(out, fpga))
    net = out["netlist"]
    print(f"netlist:   {record_text(net)}")
    fmax = "Fmax:     " if net["proven"] else "Fmax (of a netlist NOT proven):"
    print(f"{fmax} {u.fmax_mhz:.1f} MHz median ({u.fmax_min:.1f} .. {u.fmax_max:.1f}); "
          f"clock {u.clock_mhz:g} MHz {'met' if u.clock_met else 'NOT met'}")
    print(f"latency:   {u.latency_cycles} cycles = {u.latency_ns:.1f} ns; throughput "
          f"{u.throughput / 1e6:.1f} M results/s (II = 1)")
    if b is not None:
        w = fpga.dsp_shape(u.device).baseline_bits
        print(f"baseline:  bare {w}x{w} multiplier {b.fmax_mhz:.1f} MHz median ({b.fmax_min:.1f} .. "
              f"{b.fmax_max:.1f}); unit / baseline = {out['ratio']:.3f}")
    print(f"critical:  {path_text(u.critical_path, fpga)}")
    if getattr(fpga, "note", None):
        print(f"note:      {fpga.note}")
    if not fpga.products_timed(u.device):
        print(f"note:      {fpga.pnr.name} does not time the multiply inside the {fpga.labels['dsp']}: this Fmax "
              f"holds for the fabric, and the baseline's is the routing out of the block")
    return _netlist_status(net) or _clock_status(u)


def _netlist_status(record):
    """1 when the netlist after synthesis is not the unit (one line on stderr naming the first vector and
    the cell models); else 0."""
    if record["proven"] is not False:
        return 0
    print(f"cubispec synth: the netlist is {record_text(record)}", file=sys.stderr)
    return 1


def _unit_text(out, fpga):
    """The ``unit:`` line: the unit's resources, and what its products take of its device's DSP shape."""
    u = out["unit"]
    return (f"unit:      {resources_text(u.resources, fpga)}; "
            f"{fpga.dsp_shape(u.device).need_text(out['dsp18_needed'])}")


def _estimate_text(args, out, fpga):
    """The text of a target that is not timed: resources, and no Fmax."""
    u, b = out["unit"], out["baseline"]
    print(f"scene {args.scene}: {fpga.title}-{u.device} {u.package}, multiplier_stages = {out['stages']} "
          f"({ESTIMATE}: synthesis only, no Fmax)")
    print(_unit_text(out, fpga))
    print(f"netlist:   {record_text(out['netlist'])}")
    print(f"latency:   {u.latency_cycles} cycles")
    if b is not None:
        w = fpga.dsp_shape(u.device).baseline_bits
        print(f"baseline:  bare {w}x{w} multiplier: "
              f"{resources_text(b.resources, fpga)}")
    return _netlist_status(out["netlist"])


def _clock_status(u):
    """0 when the unit meets its clock; else 1, with one line on stderr."""
    if u.clock_met:
        return 0
    print(f"cubispec synth: the clock is not met: {u.fmax_mhz:.1f} MHz (median of {len(u.seeds)} seed(s)) "
          f"is below {u.clock_mhz:g} MHz", file=sys.stderr)
    return 1
