"""``cubispec verilog``: ``specular.v`` and ``specular.json`` of a scene's unit."""

from pathlib import Path

from cubispec.cli.common import output_dir, plan_of

__all__ = ["add_parser"]


def cmd_verilog(args):
    from cubispec.hw.verilog import emit
    output_dir(args.output)
    p = plan_of(args.scene)
    manifest = emit(p.unit, args.output)
    print(f"wrote {Path(args.output) / 'specular.v'} and {Path(args.output) / 'specular.json'} "
          f"(latency {manifest['latency']} cycles, {len(p.rom)} material(s))")
    return 0


def add_parser(sub):
    """Add ``verilog`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("verilog", help="write specular.v and specular.json")
    p.add_argument("scene")
    p.add_argument("-o", "--output", required=True, help="output directory")
    p.set_defaults(func=cmd_verilog)
    return p
