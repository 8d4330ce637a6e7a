"""The registry of evaluation structures: one module per structure.

A structure is the way a material's cubic is evaluated in fixed point
(``docs/fixed-point.md`` has one section each). Each module holds a
:class:`~.base.Structure` (the contract is :mod:`.base`) with everything that
is the structure's own; this registry lists them, in the order the scene
reference, the CLI and the reports show them. ``cfg.structure`` and a scene's
``datapath.structure`` are names of this registry.

Adding a structure is one module here (a :class:`~.base.Structure`
subclass), its line in :data:`REGISTRY`, its section of
``docs/fixed-point.md`` and its tests.
"""

from ..errors import ConfigError
from .base import Structure
from .direct import DIRECT
from .exact import EXACT
from .horner import HORNER
from .segmented import SEGMENTED
from .shifted import SHIFTED

__all__ = ["Structure", "REGISTRY", "NAMES", "SELECTABLE", "SEARCHED", "get", "resolve"]

#: ``{name: Structure}``, every structure, in order.
REGISTRY = {s.name: s for s in (DIRECT, HORNER, SHIFTED, EXACT, SEGMENTED)}

#: The names of every structure a :class:`~cubispec.model.datapath.DatapathConfig` accepts.
NAMES = tuple(REGISTRY)

#: The names a scene may select (``datapath.structure``, ``--structure``).
#: The others are resolved from the materials (:func:`resolve`).
SELECTABLE = tuple(name for name, s in REGISTRY.items() if s.selectable)

#: The selectable names the width search tries (``Structure.searched``).
SEARCHED = tuple(name for name in SELECTABLE if REGISTRY[name].searched)


def get(name):
    """The :class:`~.base.Structure` named ``name``.

    Raises
    ------
    ConfigError
        ``name`` is not a registered structure.
    """
    if not isinstance(name, str) or name not in REGISTRY:
        raise ConfigError(f"structure must be one of {', '.join(NAMES)}, not {name!r}")
    return REGISTRY[name]


def resolve(structure, cubics):
    """The structure a unit of ``cubics`` is evaluated in when a scene
    selects ``structure`` (a :class:`~.base.Structure`): the first structure
    that is not selectable and takes over every one of ``cubics``
    (:meth:`~.base.Structure.takes_over`; ``exact``: every cubic exactly
    ``x`` or ``x^2``), else ``structure``."""
    cubics = list(cubics)
    if cubics:
        for s in REGISTRY.values():
            if not s.selectable and s.takes_over(cubics):
                return s
    return structure
