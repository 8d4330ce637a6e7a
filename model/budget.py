"""Error budgets: the ``[budget]`` section of a scene, parsed and resolved.

A budget bounds three of the zone errors of :func:`cubispec.model.metrics.zone_errors`
(measured at every input code against ``x**n``), for every material:

``epicentre_rel``
    max relative error where ``x**n >= Q``;
``blooming_abs``
    max absolute error where ``G <= x**n < Q``;
``total_abs``
    max absolute error over the whole range ``[0, 1]``.

Each value is ``"none"`` (no bound), a positive number, or a string:

``"3.5 %"``
    a percentage (``epicentre_rel`` only: a relative error);
``"4 ulp"``
    output ulps, ``2**-output_frac`` each (the absolute errors only);
``"fit + 4 ulp"``, ``"fit + 0.5 %"``, ``"fit + 0.001"``, ``"fit"``
    the material's own float fit's error on the same metric (the ideal cubic
    at the same input codes) plus the given amount: the bits of the unit are
    then asked to cost at most that much accuracy.

``docs/widths.md`` describes the search that meets a budget.
"""

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from .errors import ConfigError

__all__ = ["METRICS", "Term", "Budget", "parse_term", "parse_budget", "has_budget", "searched_keys"]

#: The bounded metrics, in the order reports list them.
METRICS = ("epicentre_rel", "blooming_abs", "total_abs")

_NUMBER = r"([0-9]+(?:\.[0-9]*)?(?:[eE][-+]?[0-9]+)?|\.[0-9]+(?:[eE][-+]?[0-9]+)?)"
_AMOUNT = re.compile(rf"^{_NUMBER}\s*(%|ulps?)?$")
_FIT = re.compile(r"^fit\s*(?:\+\s*(.+))?$")


@dataclass(frozen=True)
class Term:
    """One metric's bound: ``(fit error if relative_to_fit else 0) + value * unit``.

    ``unit`` is ``"abs"`` (a plain number), ``"ulp"`` (output ulps) or
    ``"%"`` (hundredths). ``text`` is what the scene said.
    """

    relative_to_fit: bool
    value: float
    unit: str
    text: str

    def threshold(self, ulp, fit_error):
        """The bound for a unit with output ulp ``ulp`` and a material whose
        float fit has error ``fit_error`` on this metric."""
        scale = {"abs": 1.0, "ulp": ulp, "%": 0.01}[self.unit]
        base = fit_error if self.relative_to_fit else 0.0
        if not math.isfinite(base):
            base = 0.0
        return base + self.value * scale

    def __str__(self):
        return self.text


def _amount(key, text, fit):
    m = _AMOUNT.match(text)
    if m is None:
        raise ConfigError(f"must be 'none', a positive number, 'N %', 'N ulp' or 'fit + ...', not {text!r}")
    value = float(m.group(1))
    unit = {None: "abs", "%": "%"}.get(m.group(2), "ulp")
    if not math.isfinite(value) or (value <= 0 and not fit):
        raise ConfigError(f"must be a positive amount, not {text!r}")
    if key == "epicentre_rel" and unit == "ulp":
        raise ConfigError(f"is a relative error: give a fraction (0.035) or a percentage ('3.5 %'), not ulps ({text!r})")
    if key != "epicentre_rel" and unit == "%":
        raise ConfigError(f"is an absolute error: give a number (0.12) or output ulps ('4 ulp'), not a percentage ({text!r})")
    return value, unit


def parse_term(key, value):
    """The :class:`Term` for ``key = value`` of ``[budget]``, ``None`` for
    ``"none"``; :class:`ConfigError` (without the key) for a bad value."""
    if key not in METRICS:
        raise ConfigError(f"unknown budget metric {key!r} (expected one of {', '.join(METRICS)})")
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(f"must be 'none', a positive number or a string like '4 ulp', not {value!r}")
    if isinstance(value, (int, float)):
        if not math.isfinite(value) or value <= 0:
            raise ConfigError(f"must be a finite positive number, not {value!r}")
        return Term(False, float(value), "abs", repr(value))
    text = " ".join(value.strip().split())
    if text.lower() == "none":
        return None
    m = _FIT.match(text)
    if m is not None:
        if m.group(1) is None:
            return Term(True, 0.0, "abs", text)
        amount, unit = _amount(key, m.group(1).strip(), True)
        return Term(True, amount, unit, text)
    amount, unit = _amount(key, text, False)
    return Term(False, amount, unit, text)


class Budget(Mapping):
    """A scene's ``[budget]`` table, parsed: a read-only mapping from each
    bounded metric to its :class:`Term`, in the table's order (metrics given
    as ``"none"`` are not in it). Empty (false) when nothing is bounded.

    :func:`parse_budget` makes one from a table; every parameter named
    ``budget`` holds one.
    """

    def __init__(self, terms=()):
        terms = dict(terms)
        for metric, term in terms.items():
            if metric not in METRICS:
                raise ValueError(f"a budget metric must be one of {', '.join(METRICS)}, not {metric!r}")
            if not isinstance(term, Term):
                raise TypeError(f"a budget term must be a Term, not {term!r}")
        self._terms = terms

    def __getitem__(self, metric):
        return self._terms[metric]

    def __iter__(self):
        return iter(self._terms)

    def __len__(self):
        return len(self._terms)

    def __repr__(self):
        return "Budget({" + ", ".join(f"{k!r}: {str(t)!r}" for k, t in self._terms.items()) + "})"

    def threshold(self, metric, ulp, fit_error=0.0):
        """The bound on ``metric`` (:meth:`Term.threshold`), or ``None`` when
        the budget does not bound it."""
        term = self._terms.get(metric)
        return None if term is None else term.threshold(ulp, fit_error)


def parse_budget(table):
    """The :class:`Budget` of a ``[budget]`` table (``None``: no table, nothing bounded);
    :class:`ConfigError` (without the key) for a bad value."""
    out = {}
    for key, value in (table or {}).items():
        term = parse_term(key, value)
        if term is not None:
            out[key] = term
    return Budget(out)


def has_budget(table):
    """Whether a ``[budget]`` table bounds anything."""
    return bool(parse_budget(table))


def searched_keys(datapath_defaults):
    """The ``[datapath]`` keys a width search chooses: every integer
    ``*_frac`` key (the fractional bits each rounding step keeps)."""
    return tuple(k for k, v in datapath_defaults.items()
                 if k.endswith("_frac") and isinstance(v, int) and not isinstance(v, bool))
