"""Argument types for the command line: each bad value is one clear line."""

import argparse
import math

__all__ = ["number", "integer"]


def number(name, lo=None, hi=None, lo_open=False, hi_open=False, unit=""):
    """An argparse type: a finite float within the given bounds."""
    if lo == 0 and lo_open and hi is None:
        expected = "a positive number"
    elif hi is None:
        expected = f"a finite number {'>' if lo_open else '>='} {lo}"
    else:
        expected = f"a finite number in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"
    expected += f" {unit}" if unit else ""

    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, not {text!r}") from None
        ok = math.isfinite(v)
        if lo is not None:
            ok = ok and (v > lo if lo_open else v >= lo)
        if hi is not None:
            ok = ok and (v < hi if hi_open else v <= hi)
        if not ok:
            raise argparse.ArgumentTypeError(f"{name} must be {expected}, not {text!r}")
        return v
    return parse


def integer(name, lo, hi=None):
    """An argparse type: an integer ``>= lo`` (and ``<= hi``)."""
    expected = f"an integer >= {lo}" if hi is None else f"an integer in {lo} .. {hi}"

    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be {expected}, not {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"{name} must be {expected}, not {text!r}")
        return v
    return parse
