"""``cubispec widths SCENE``: the cheapest widths and structure for a scene's error budget.

The search is :func:`cubispec.model.widths.search`; this module gives it the
cost of the RTL's own structure (:func:`cubispec.hw.cost.unit_cost`:
18x18 DSP blocks first, then register bits, then ROM bits), prints the
choice, the cost of every structure, the certificate (every input code of
every material, golden model) and the one-bit-drop table that shows it is
minimal. :func:`plan_with_budget` is what the other commands use to plan a
scene that gives a budget instead of widths.
"""

import re

from cubispec.hw.cost import cost_key, unit_cost
from cubispec.model.budget import has_budget

__all__ = ["search_cost", "choose", "plan_with_budget", "formats_of"]


def search_cost(plan):
    """``(key, facts)`` of ``plan``'s unit for the width search."""
    facts = unit_cost(plan.unit)
    return cost_key(facts), facts


def choose(scene, progress=None):
    """:func:`cubispec.model.widths.search` with the RTL's cost."""
    from cubispec.model.widths import search
    return search(scene, search_cost, progress=progress)


def plan_with_budget(scene, progress=None):
    """The :class:`~cubispec.model.scene.Plan` of ``scene``: its own widths,
    or, when it gives a ``[budget]``, the widths and structure the search
    chooses (:class:`~cubispec.model.errors.ConfigError` if infeasible)."""
    from cubispec.model.scene import plan
    if not has_budget(scene.budget):
        return plan(scene)
    return choose(scene, progress=progress).plan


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
