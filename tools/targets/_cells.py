"""Counting a family's Yosys cells into native keys: the one rule every
family module but the ECP5's (which predates it) follows."""

import re

__all__ = ["count_cells", "ff_cells"]


def count_cells(cells_by_type, kinds):
    """The native counts of Yosys' ``num_cells_by_type``: each key of
    ``kinds`` (key -> a regular expression matching whole cell type names)
    the sum of its types' counts, the first key that matches taking a type;
    the unmatched types under ``"other"``, by name."""
    out = dict.fromkeys(kinds, 0)
    other = {}
    for cell, n in cells_by_type.items():
        for key, pattern in kinds.items():
            if re.fullmatch(pattern, cell):
                out[key] += int(n)
                break
        else:
            other[cell] = int(n)
    out["other"] = other
    return out


def ff_cells(step):
    """Whether a nextpnr path step is a register's clock-to-out or setup."""
    return step["type"] in ("clk-to-q", "setup")
