"""``cubispec widths SCENE``: the cheapest widths and structure for a scene's error budget.

The search is :func:`cubispec.model.widths.search`; this module gives it the
cost of the RTL's own structure (:func:`cubispec.hw.cost.unit_cost`:
18x18 DSP blocks first, then register bits, then ROM bits), prints the
choice, the cost of every structure, the certificate (every input code of
every material, golden model) and the one-bit-drop table that shows it is
minimal. The other commands plan a scene that gives a budget with
:func:`cubispec.hw.cost.plan_scene`, the same search.
"""

import re

from cubispec.hw.cost import search_cost
from cubispec.model.widths import search

__all__ = ["choose", "formats_of"]


def choose(scene, progress=None):
    """:func:`cubispec.model.widths.search` with the RTL's cost."""
    return search(scene, search_cost, progress=progress)


_FORMAT = re.compile(r"^[US]Q\d+\.\d+$")


def formats_of(cfg):
    """``{step: format}`` of every step ``cfg.describe()`` lists (those its
    structure has), in its order."""
    out = {}
    for k, v in cfg.describe().items():
        if isinstance(v, dict) and isinstance(v.get("format"), str):
            v = v["format"]
        if isinstance(v, str) and _FORMAT.match(v):
            out[k] = v
    return out
