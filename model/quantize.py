"""From float cubics to ROM codes in a :class:`DatapathConfig`.

``docs/fixed-point.md`` ("From float coefficients to codes") is the rule for
every structure, and each structure's module holds its own part of it
(``cfg.plugin.coefficient_values`` and ``cfg.plugin.quantize``): ``direct``
and ``horner`` code the cubic's ``a, b, c`` and adjust ``c`` to reach full
scale; ``shifted`` codes ``q3, q2, q1`` of the exact change of basis to
``z = (1 - x) 2^k``; ``exact`` codes ``f = x`` or ``f = x^2``. This module is
the entry point: the formats, a ROM, the structure a scene's cubics resolve to.
"""

from . import structures
from .datapath import DatapathConfig
from .errors import ConfigError
from .fixedpoint import Format
from .rom import Rom
from .structures.base import MAX_ADJUST, cutoff_code
from .structures.exact import exact_power
from .structures.shifted import shift_for_cutoff, shifted_basis, shifted_coefficients

__all__ = ["coefficient_formats", "quantize", "build_rom", "cutoff_code", "shift_for_cutoff",
           "shifted_basis", "shifted_coefficients", "exact_power", "resolve_structure", "MAX_ADJUST"]


def resolve_structure(cfg, cubics):
    """``cfg`` with the structure that a unit of ``cubics`` is evaluated in
    (:func:`cubispec.model.structures.resolve`: ``"exact"`` when every cubic
    is exactly ``x`` or ``x^2``, n = 1, 2: ``y = x``, ``y = x*x``, at most one
    multiplier), else ``cfg`` unchanged."""
    form = structures.resolve(cfg.plugin, cubics)
    return cfg if form is cfg.plugin else cfg.replace(structure=form.name)


def coefficient_formats(cubics, frac_bits, rounding, int_bits=None, structure="direct", x=None, segments=1,
                        out=None):
    """Formats for ``a``, ``b``, ``c`` with ``frac_bits`` fractional bits.

    With ``int_bits=None`` each gets the fewest integer bits that hold every
    material's code with two ulps of head-room (one for the full-scale
    adjustment of ``c``). Otherwise ``int_bits`` is used as given and a
    coefficient that does not fit is a :class:`ConfigError`.

    ``structure`` (a name of :mod:`cubispec.model.structures`) says what is
    coded (its ``coefficient_values``): for ``"shifted"`` the ``q3, q2, q1``
    of :func:`shifted_basis`, which depend on the input format ``x``
    (required then; its cutoff codes choose ``k``); for ``"segmented"``
    every segment's coefficients (``segments`` of them per cubic; the input
    ``x`` and the output ``out`` formats required), each coefficient with the
    structure's fractional bits (``coefficient_frac``).
    """
    form = structures.get(structure)
    formats = {}
    values = [v for cu in cubics for v in form.coefficient_samples(cu, x, segments, out)]
    for name in "abc":
        frac = form.coefficient_frac(name, frac_bits, segments)
        if int_bits is not None:
            formats[name] = Format(True, int_bits, frac)
            continue
        probe = Format(True, 64, frac)
        codes = [probe.quantize(v[name], rounding, what=f"coefficient {name}") for v in values]
        formats[name] = Format.for_range(min(codes) - 2, max(codes) + 2, frac)
    return formats


def quantize(cubic, cfg, name):
    """The codes of one material, with ``x = 1.0`` giving exactly full scale.

    Coefficients are rounded by ``cfg.coef_rounding``; the cutoff code is the
    smallest input code whose value is ``>= cubic.cutoff``. The rest is the
    structure's rule (``cfg.plugin.quantize``):

    ``direct``, ``horner``: if the rounded coefficients miss full scale at
    ``x = 1.0``, ``c`` is raised by the fewest ulps that reach it (recorded in
    ``adjust``). ``shifted``: ``z = 0`` at ``x = 1.0`` gives exactly 1, so
    there is never an adjust. ``exact``: the cubic must be exactly ``x`` or
    ``x^2``.
    """
    return cfg.plugin.quantize(cubic, cfg, name)


def build_rom(cfg, named_cubics):
    """A :class:`Rom` of ``[(name, cubic), ...]`` in ``cfg``."""
    if not isinstance(cfg, DatapathConfig):
        raise ConfigError(f"cfg must be a DatapathConfig, not {cfg!r}")
    return Rom(cfg, [quantize(cu, cfg, name) for name, cu in named_cubics])
