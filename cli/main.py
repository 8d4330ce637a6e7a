"""The ``cubispec`` command line.

Every bad flag, value or scene ends with one line on stderr and exit status 2;
a failed proof (a mismatch), or a clock that ``synth`` or ``verilog --clock``
cannot meet, with exit status 1.
"""

import argparse
import sys

from cubispec.cli import (demo, fit, generate, info, prove, report, sim, stability, sweep, synth, targets, verilog,
                          widths)
from cubispec.cli import eval as eval_
from cubispec.analysis.netlist import NetlistMismatch
from cubispec.cli.common import UsageError
from cubispec.model.errors import ConfigError
from cubispec.tools.versions import versions

__all__ = ["UsageError", "build_parser", "main"]


class _Version(argparse.Action):
    # The versions are looked up only when asked for, not on every command.
    def __init__(self, option_strings, dest, help=None):
        super().__init__(option_strings, dest, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        tools = versions()
        print(f"cubispec {tools.pop('cubispec')} (" + ", ".join(f"{d} {v}" for d, v in tools.items()) + ")")
        parser.exit()


class _Parser(argparse.ArgumentParser):
    # argparse prints the whole usage block; the convention here is one line.
    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


def build_parser():
    ap = _Parser(prog="cubispec", description="Fit, quantize, generate and prove a cubic specular unit.")
    ap.add_argument("--version", action=_Version, help="the versions of cubispec and of its tools")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    for module in (fit, info, eval_, verilog, generate, sim, prove, demo, sweep, widths, report, stability, synth,
                   targets):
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
    except NetlistMismatch as e:      # a synthesised netlist that is not the unit: a failed proof
        print(f"cubispec: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print("cubispec: interrupted", file=sys.stderr)
        return 130
