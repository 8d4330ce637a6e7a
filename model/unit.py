"""The identity of one unit: everything that decides its circuit, in one value.

A :class:`UnitSpec` is what a scene's plan gives (:attr:`cubispec.model.scene.Plan.unit`)
and what every consumer takes whole: the component and its Verilog
(``hw/``), the simulations (``sim/``), synthesis, cost and the report. No
command passes the configuration, the ROM, the depth or the pruning switch
separately, so none of them can be lost on the way (a unit synthesised with
``prune = True`` although its scene said ``prune = false`` was such a loss).
"""

import re
from dataclasses import dataclass, replace

from .datapath import DatapathConfig
from .rom import Rom

__all__ = ["TIMED_STAGES", "MAX_USER_BITS", "SCHEDULES", "INFERRED", "is_dsp_name", "dsp_at", "UnitSpec", "require_spec"]

#: ``multiplier_stages`` from which the unit is scheduled by timing
#: (``docs/pipeline.md``, "The timing-driven pipeline") instead of by levels.
TIMED_STAGES = 4

#: The most sideband bits a unit carries (one 64-bit word per value: the
#: simulation harnesses hold them in one machine word).
MAX_USER_BITS = 64

#: The two schedules of the datapath: ``"levels"`` registers
#: ``multiplier_stages`` ranks after each level of multipliers (0 .. 3);
#: ``"timed"`` splits every multiplier into DSP-sized limb products and keeps
#: at most one carry chain per rank (``multiplier_stages`` = 4).
SCHEDULES = ("levels", "timed")

#: How the timed schedule's limb products are written by default: as
#: vendor-neutral ``*`` between fabric registers (synthesis picks the DSP).
#: The other values of ``dsp`` are FPGA families' names: each limb product
#: the family's multiplier primitive, whose own input registers hold
#: the operands, which synthesis never infers. Which families have one is the
#: target registry's to say (``cubispec.tools.targets.dsp_modes``); here a
#: ``dsp`` is only checked to be a name (:func:`is_dsp_name`).
INFERRED = "inferred"

_FAMILY_NAME = re.compile(r"[a-z][a-z0-9_]*")


def is_dsp_name(dsp):
    """Whether ``dsp`` can be a unit's ``dsp``: ``"inferred"`` or a family
    name (lower-case letters, digits and ``_``, a letter first)."""
    return isinstance(dsp, str) and (dsp == INFERRED or _FAMILY_NAME.fullmatch(dsp) is not None)


def dsp_at(dsp, multiplier_stages):
    """The DSP form that a unit asking for ``dsp`` takes at ``multiplier_stages``:
    vendor DSPs only where the schedule is the timed one, inferred products elsewhere."""
    return dsp if multiplier_stages >= TIMED_STAGES else INFERRED


@dataclass(frozen=True)
class UnitSpec:
    """One specular unit, as built: frozen, hashable and comparable.

    Parameters
    ----------
    cfg : DatapathConfig
        Every width and rounding step, and the structure.
    rom : Rom
        The materials' codes, coded in ``cfg``.
    multiplier_stages : int
        The pipeline depth, 0 .. :data:`TIMED_STAGES`; it also selects the
        :attr:`schedule`.
    prune : bool
        Leave out what the configuration and the ROM prove can never change
        an output (``docs/pipeline.md``, "Pruning"); ``False`` is the generic
        unit of the structure. The outputs are the same either way.
    user_bits : int
        Sideband bits (0 .. :data:`MAX_USER_BITS`) that travel from input to
        output beside each value, with its latency and its stalls.
    dsp : str
        How the timed schedule writes its limb products: :data:`INFERRED`
        (portable Verilog) or an FPGA family's name, for its multiplier
        primitives with their input registers (only with the timed schedule,
        see :meth:`at_depth`). The outputs are the same either way; the
        latency may be a rank shorter with a primitive.
    target : str or None
        The FPGA the unit is built for, as a scene's ``[hardware] target``
        (``"<family>-<device>"``); ``None``: the target registry's default
        (``cubispec.tools.targets``). Its family's DSP block shape decides
        the timed schedule's limbs and the DSP cost rule; which targets exist
        is the registry's to say (here ``target`` is only checked to be a
        string).

    The defaults are the scene file's (:data:`cubispec.model.scene.DEFAULTS`).
    """

    cfg: DatapathConfig
    rom: Rom
    multiplier_stages: int = TIMED_STAGES
    prune: bool = True
    user_bits: int = 0
    dsp: str = INFERRED
    target: str | None = None

    def __post_init__(self):
        # Every field comes from a checked scene or flag (model/scene.py,
        # cli/args.py): a bad one here is a bug of the caller, so these are
        # TypeError/ValueError, never the user's ConfigError (exit 2).
        if not isinstance(self.cfg, DatapathConfig):
            raise TypeError(f"cfg must be a DatapathConfig, not {self.cfg!r}")
        if not isinstance(self.rom, Rom):
            raise TypeError(f"rom must be a Rom, not {self.rom!r}")
        if self.rom.cfg != self.cfg:
            raise ValueError("rom must be coded in the same DatapathConfig as the unit")
        k = self.multiplier_stages
        if not isinstance(k, int) or isinstance(k, bool):
            raise TypeError(f"multiplier_stages must be an integer in 0 .. {TIMED_STAGES}, not {k!r}")
        if not 0 <= k <= TIMED_STAGES:
            raise ValueError(f"multiplier_stages must be an integer in 0 .. {TIMED_STAGES}, not {k!r}")
        if not isinstance(self.prune, bool):
            raise TypeError(f"prune must be True or False, not {self.prune!r}")
        u = self.user_bits
        if not isinstance(u, int) or isinstance(u, bool):
            raise TypeError(f"user_bits must be an integer in 0 .. {MAX_USER_BITS}, not {u!r}")
        if not 0 <= u <= MAX_USER_BITS:
            raise ValueError(f"user_bits must be an integer in 0 .. {MAX_USER_BITS}, not {u!r}")
        if not is_dsp_name(self.dsp):
            raise ValueError(f"dsp must be {INFERRED!r} or the name of an FPGA family, not {self.dsp!r}")
        if self.dsp != INFERRED and self.schedule != "timed":
            raise ValueError(f"dsp = {self.dsp!r} needs the timed schedule (multiplier_stages = {TIMED_STAGES}), "
                             f"not multiplier_stages = {k}")
        if self.target is not None and not isinstance(self.target, str):
            raise TypeError(f"target must be a string or None, not {self.target!r}")

    @property
    def schedule(self):
        """``"timed"`` at :data:`TIMED_STAGES`, else ``"levels"`` (:data:`SCHEDULES`)."""
        return "timed" if self.multiplier_stages >= TIMED_STAGES else "levels"

    @property
    def materials(self):
        """How many materials the unit selects between."""
        return len(self.rom)

    def at_depth(self, multiplier_stages):
        """This unit at another depth: the vendor DSPs of :attr:`dsp` where
        that depth's schedule is the timed one, inferred products elsewhere (:func:`dsp_at`)."""
        return self.replace(multiplier_stages=multiplier_stages, dsp=dsp_at(self.dsp, multiplier_stages))

    def replace(self, **changes):
        """A copy with ``changes`` (field names of this class), checked again."""
        return replace(self, **changes)


def require_spec(spec):
    """``spec``, or a :class:`TypeError` when it is not a :class:`UnitSpec`
    (our own code passed something else: a bug, not the user's input)."""
    if not isinstance(spec, UnitSpec):
        raise TypeError(f"a unit must be described by a UnitSpec, not {spec!r}")
    return spec
