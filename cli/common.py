"""What every command shares: loading a scene's plan, JSON output, progress counters."""

import argparse
import os
import time
from pathlib import Path

from cubispec.model.errors import ConfigError
from cubispec.tools.output import dumps, progress as _progress
from cubispec.hw.cost import plan_scene
from cubispec.tools.targets import parse_target

__all__ = ["UsageError", "Counter", "print_json", "plan_of", "output_dir", "add_target"]


class UsageError(ConfigError):
    """A bad command line: one line on stderr, exit status 2."""


class Counter:
    """A ``counter(done, total)`` callback that prints a progress line
    (:func:`cubispec.tools.output.progress`) at most every 10 %, with the
    rate and the time left from the rate so far."""

    def __init__(self, what):
        self.what, self.shown, self.t0 = what, -1, None

    def __call__(self, done, total):
        now = time.monotonic()
        if self.t0 is None:
            self.t0 = now
        tenth = 10 * done // max(total, 1)
        if tenth == self.shown:
            return
        self.shown = tenth
        line = f"{self.what}: {done:,} / {total:,} ({10 * tenth} %)"
        spent = now - self.t0
        if 0 < done < total and spent > 0:
            rate = done / spent
            line += f", {rate:,.0f}/s, ETA {_duration((total - done) / rate)}"
        _progress(line)


def _duration(seconds):
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


def print_json(obj):
    print(dumps(obj))


def plan_of(path, target=None):
    # A scene with a [budget] gets the cheapest widths that meet it; --target
    # replaces the scene's hardware.target.
    return plan_scene(path, progress=_progress, target=target)


def _target(text):
    try:
        fpga, device = parse_target(text, key="--target")
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return fpga.name(device)


def add_target(parser, what="the unit"):
    """Add ``--target FAMILY-DEVICE`` to ``parser``: the FPGA ``what`` is
    built and measured for, instead of the scene's ``hardware.target``
    (``cubispec targets`` lists them; a bad one is one line, exit 2)."""
    parser.add_argument("--target", type=_target, default=None, metavar="FAMILY-DEVICE",
                        help=f"the FPGA {what} is built for, instead of the scene's hardware.target "
                             f"(cubispec targets lists them)")


def output_dir(path, flag="-o"):
    """``path`` as a directory a command may write, checked before any work:
    a :class:`ConfigError` (one line, exit 2) when it, or the nearest of its
    parents that exists, is not a writable directory."""
    p = Path(path)
    for place in (p, *p.parents):
        if not place.exists():
            continue
        if not place.is_dir():
            what = "exists and is not a directory" if place == p else f"cannot be created: {place} is not a directory"
            raise ConfigError(f"{flag} {path}: {what}")
        if not os.access(place, os.W_OK | os.X_OK):
            raise ConfigError(f"{flag} {path}: cannot be created: {place} is not writable")
        break
    return p
