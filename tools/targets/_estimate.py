"""What every estimate family shares: a :class:`~cubispec.tools.targets.base.Target`
that is not timed (synthesis alone; no open place and route, or none that
times its DSP blocks), so it has no place-and-route tool, constraint files
or critical paths."""

import re

from .base import Target

__all__ = ["Estimate"]


class Estimate(Target):
    """A family the flow synthesises and does not place: every output labels
    its numbers :data:`~cubispec.tools.targets.base.ESTIMATE`."""

    timed = False
    pnr = None
    # Nothing is placed, so nothing is timed.
    dsp_timed = False

    def constraints(self, device, package, pins):
        return {}

    def pnr_args(self, device, package, constraints):
        return []

    def cell_kind(self, step):
        # An estimate has no critical path; a step is named only by its kind.
        return "FF" if step["type"] in ("clk-to-q", "setup") else self.labels["lut"]

    def register_name(self, cell):
        return re.split(r"\$", cell)[0]
