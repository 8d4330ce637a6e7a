"""The FPGA targets: one module per family, found here.

Every module of this package but :data:`SHARED` (``base``, the contract, and
``flow``, the flow every family shares) and those named ``_*`` (a family's
private helpers) is one FPGA family: it defines
``TARGET``, an instance of its :class:`Target` subclass
(``tools/targets/base.py`` says what a target gives). :data:`TARGETS` maps
each family's name to it; the one flagged ``default`` is
:func:`default_target`. A scene names its target as
``[hardware] target = "<family>-<device>"`` (:func:`parse_target`), and a
unit's ``dsp`` is ``"inferred"`` or the family whose vendor multiplier
primitive the timed schedule instantiates (:func:`dsp_modes`,
:func:`vendor_dsp`). The flow that synthesises, places and times a design on
a target is ``tools/targets/flow.py``.

A new family is one new module here (and its tests): nothing else names it.
"""

import importlib
import pkgutil

from cubispec.model.errors import ConfigError
from cubispec.model.unit import INFERRED

from .base import ESTIMATE, RESOURCE_KEYS, Capacity, DspShape, Target, VendorDsp, resource_record

__all__ = ["SHARED", "TARGETS", "Target", "DspShape", "VendorDsp", "Capacity", "ESTIMATE", "RESOURCE_KEYS",
           "resource_record",
           "default_target", "target_names", "parse_target", "dsp_modes", "vendor_dsp"]


#: The modules of this package that are no family.
SHARED = ("base", "flow")


def _families():
    """``TARGET`` of every family module, in the order of the modules' names."""
    found = []
    # The registry names no family, so that a family is one module and nothing
    # else: the modules are imported by the names this package's folder lists.
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name in SHARED or info.name.startswith("_"):
            continue
        target = importlib.import_module(f"{__name__}.{info.name}").TARGET
        if not isinstance(target, Target):
            raise TypeError(f"{__name__}.{info.name}.TARGET must be a Target, not {target!r}")
        found.append(target)
    return found


#: Every target, by family, in the order lists and docs show them.
TARGETS = {t.family: t for t in _families()}


def default_target():
    """The target a scene without ``[hardware] target`` is built for."""
    (target,) = (t for t in TARGETS.values() if t.default)
    return target


def target_names():
    """Every ``"<family>-<device>"`` a scene may name, in registry order."""
    return tuple(t.name(d) for t in TARGETS.values() for d in t.devices)


def parse_target(text=None, key="hardware.target"):
    """``(Target, device)`` of a target string ``"<family>-<device>"`` (case
    and surrounding blanks ignored); ``None``: the default target at its
    default device.

    Raises
    ------
    ConfigError
        Naming ``key``, when ``text`` names no family's device.
    """
    if text is None:
        target = default_target()
        return target, target.default_device
    if isinstance(text, str):
        family, sep, device = text.strip().partition("-")
        target = TARGETS.get(family.lower())
        if sep and target is not None:
            for d in target.devices:
                if d.lower() == device.lower():
                    return target, d
    raise ConfigError(f"{key} must be one of {', '.join(target_names())}, not {text!r}")


def dsp_modes():
    """Every value of a unit's ``dsp``: ``"inferred"``, then each family
    with a vendor-primitive option."""
    return (INFERRED, *(t.family for t in TARGETS.values() if t.vendor_dsp is not None))


def vendor_dsp(dsp):
    """The :class:`VendorDsp` a unit with ``dsp`` instantiates, or ``None``
    for ``"inferred"``.

    Raises
    ------
    ValueError
        When ``dsp`` is none of :func:`dsp_modes` (a unit that reaches the
        hardware with it is a bug of cubispec: scenes are checked at plan time).
    """
    if dsp == INFERRED:
        return None
    target = TARGETS.get(dsp) if isinstance(dsp, str) else None
    if target is None or target.vendor_dsp is None:
        raise ValueError(f"dsp must be one of {', '.join(map(repr, dsp_modes()))}, not {dsp!r}")
    return target.vendor_dsp
