"""``cubispec verilog``: ``NAME.v`` and ``NAME.json`` of a scene's unit, and
on request its testbench, vectors and instantiation template."""

import argparse
import sys

from cubispec.analysis.netlist import NetlistMismatch, record_text
from cubispec.analysis.synthesis import synth_scene
from cubispec.cli.args import integer, number
from cubispec.cli.common import add_target, output_dir, plan_of
from cubispec.hw.testbench import check_vectors, testbench_files
from cubispec.hw.verilog import check_name, check_ports, emit
from cubispec.model.errors import ConfigError
from cubispec.tools.output import progress as _progress

__all__ = ["add_parser", "add_unit_options", "depth_for_clock", "depth_status", "write_unit"]


def _module_name(text):
    try:
        return check_name(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _port_style(text):
    try:
        return check_ports(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_unit_options(p):
    """The options of ``verilog`` that ``generate`` shares: where and how the
    unit is written, and the clock its depth is chosen for."""
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="output directory (created; an existing one must be empty or hold a previous output)")
    p.add_argument("--name", type=_module_name, default="specular",
                   help="the top module's name and the files' stem (default specular): NAME.v, NAME.json")
    p.add_argument("--ports", type=_port_style, default="native",
                   help="port naming: native (clk rst i_valid i_ready i_x ... o_y) or axis "
                        "(AXI4-Stream: aclk aresetn s_axis_* m_axis_*); default native")
    p.add_argument("--testbench", action="store_true",
                   help="also write testbench.v (self-checking, Icarus and Verilator), vectors.hex and "
                        "NAME.veo (an instantiation template to paste, not a source)")
    p.add_argument("--vectors", type=integer("--vectors", 1), default=None, metavar="N",
                   help="with --testbench: N random vectors instead of every input code of every material "
                        "(a testbench holds at most 4,194,304)")
    p.add_argument("--clock", type=number("--clock", lo=0, lo_open=True, unit="of MHz"), default=None,
                   metavar="MHZ", help="synthesise the unit at multiplier_stages 0 .. 4 on the scene's target and "
                                       "write the cheapest depth that meets MHZ (as `synth --clock`; cached); "
                                       "exit 1 if none does (the fastest is written)")
    p.add_argument("--seeds", type=integer("--seeds", 1, 50), default=3,
                   help="with --clock: placement seeds per depth (default 3; Fmax is their median)")
    p.add_argument("--no-netlist-proof", action="store_true",
                   help="with --clock: do not prove the chosen unit's netlist after synthesis against the golden "
                        "model (by default it is, as by `synth`)")
    add_target(p)


def depth_for_clock(p, clock, seeds, prove_netlist=True):
    """``(plan's unit at the depth chosen for clock, DepthChoice)``; the
    synthesis of :func:`cubispec.analysis.synthesis.synth_scene`, the chosen
    unit's netlist proven unless ``prove_netlist`` is false.

    Raises
    ------
    NetlistMismatch
        When the chosen unit's netlist after synthesis is not the unit
        (the command exits 1, before it writes anything).
    """
    out = synth_scene(p, clock_mhz=clock, seeds=tuple(range(1, seeds + 1)), baseline=False, progress=_progress,
                      prove_netlist=prove_netlist)
    net = out["netlist"]
    _progress(f"netlist: {record_text(net)}")
    if net["proven"] is False:
        raise NetlistMismatch(f"the netlist of the unit chosen for {clock:g} MHz is {record_text(net)}")
    return p.unit.at_depth(out["stages"]), out["choice"]


def write_unit(p, args, extra=None, spec=None):
    """Write the unit of plan ``p`` (or ``spec``) as ``args`` asks; returns the manifest."""
    spec = spec or p.unit
    files = dict(extra or {})
    if args.testbench:
        check_vectors(spec, args.vectors)
        _progress("writing the testbench and its vectors")
        files.update(testbench_files(spec, args.name, args.ports, vectors=args.vectors))
    return emit(spec, args.output, name=args.name, ports=args.ports, extra=files)


def cmd_verilog(args):
    if args.vectors is not None and not args.testbench:
        raise ConfigError("cubispec verilog: --vectors needs --testbench")
    output_dir(args.output)
    p = plan_of(args.scene, getattr(args, "target", None))
    spec, choice = p.unit, None
    if args.clock is not None:
        spec, choice = depth_for_clock(p, args.clock, args.seeds, prove_netlist=not args.no_netlist_proof)
    manifest = write_unit(p, args, spec=spec)
    print(f"wrote {', '.join(manifest['written'])} in {args.output} (module {manifest['top']}, "
          f"{manifest['port_style']} ports, latency {manifest['latency']} cycles, {len(p.rom)} material(s))")
    return depth_status(choice, args.clock, "verilog")


def depth_status(choice, clock, command):
    """The exit status of a command that chose a depth (``choice``, or
    ``None`` without ``--clock``): 0, or 1 with one line on stderr when no
    depth meets ``clock``."""
    if choice is None:
        return 0
    print(f"depth: {choice.reason}")
    if choice.met:
        return 0
    print(f"cubispec {command}: {clock:g} MHz is not met by any depth; wrote the fastest", file=sys.stderr)
    return 1


def add_parser(sub):
    """Add ``verilog`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("verilog", help="write the unit's Verilog and manifest (and a testbench)",
                       description="Write NAME.v (one module, no submodules) and NAME.json (ports, formats, "
                                   "latency, materials, ROM) for the scene's unit; --testbench adds a "
                                   "self-checking testbench, its vectors and an instantiation template.")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    add_unit_options(p)
    p.set_defaults(func=cmd_verilog)
    return p
