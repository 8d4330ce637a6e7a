"""Run one subcommand module on its own, with the CLI's conventions.

``python -m cubispec.flow.sweep SCENE ...`` (and ``widths``) behave like
``cubispec sweep SCENE ...``: a bad flag, value or scene is one line on
stderr and exit status 2. The real CLI (``flow/cli.py``) adds the same
parsers with each module's ``add_parser(subparsers)``.
"""

import sys


__all__ = ["run"]


def run(add_parser, name, argv=None):
    """``cubispec name *argv`` (``argv`` defaults to ``sys.argv[1:]``); returns
    the exit status. ``add_parser`` is the module's own, which the CLI also adds."""
    from cubispec.flow.cli import main
    return main([name, *(sys.argv[1:] if argv is None else argv)])
