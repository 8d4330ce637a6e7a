"""The pipeline of the unit, built once for both its uses.

:func:`build_unit` builds the unit ``spec`` into an Amaranth module connected
to any set of ports (:class:`UnitPorts`: the component's streams, the flat
Verilog ports, the AXI4-Stream ones); :func:`pipeline` runs the same
construction recording instead of building, and returns the :class:`Pipeline`
record (register ranks, multipliers, latency, what was pruned) that the cost
(``hw/cost.py``), the manifest and the reports read. The pruning plan
(:class:`_Plan`) is decided here, once for both. ``docs/pipeline.md``
describes the stages, the handshake, the reset and the pruning; the arithmetic
is ``hw/datapath.py`` and where its registers go is ``hw/schedule.py``. The
component is ``hw/unit.py``.
"""

from dataclasses import dataclass

from amaranth.hdl import ResetSignal, Signal

from ..model.golden import PRUNABLE, idle_steps
from ..model.unit import require_spec
from .datapath import build
from .schedule import schedule_for

__all__ = ["Pipeline", "UnitPorts", "pipeline", "material_width", "build_unit"]


def material_width(rom):
    """Width of the ``i_material`` port for ``rom`` (meaningful when ``len(rom) > 1``)."""
    return max(1, (len(rom) - 1).bit_length())


@dataclass(frozen=True)
class Pipeline:
    """The pipeline of a unit, as built: what :func:`pipeline` returns and
    :class:`~cubispec.hw.unit.SpecularUnit` exposes.

    Attributes
    ----------
    multiplier_stages : int
    user_bits : int
        Sideband bits carried beside each value.
    has_rom : bool
        More than one material: an ``i_material`` port (and, unless every
        field is a constant, a ROM).
    stages : tuple of ~cubispec.hw.schedule.RegisterStage
        The register ranks from input to output.
    multipliers : tuple of ~cubispec.hw.schedule.Multiplier
    rom_bits : int
        Bits of coefficient ROM (0 for one material).
    structure : str
        The evaluation structure (``cfg.structure``).
    pruned : tuple of str
        What this unit leaves out of the generic unit of its structure,
        because the configuration and the ROM prove it can never change an
        output (``docs/pipeline.md``, "Pruning"): ``"cutoff"`` (the
        comparator and its ROM field), ``"clamp_z"``, ``"clamp_low"``,
        ``"clamp_high"``, ``"x*x"`` (``exact``: no material squares), and
        ``"rom.<field>"`` for a ROM field with the same code in every
        material (a constant, not stored). Empty with ``prune=False``.
    rom_fields : tuple of str
        The ROM fields the memory stores (in word order; empty without ROM).
    dsp : str
        How the limb products are written (``spec.dsp``). With a vendor
        primitive the operand registers are inside the DSPs, so :attr:`stages`
        and :attr:`register_bits` leave them out.
    """

    multiplier_stages: int
    user_bits: int
    has_rom: bool
    stages: tuple
    multipliers: tuple
    rom_bits: int
    structure: str = "direct"
    pruned: tuple = ()
    rom_fields: tuple = ()
    dsp: str = "inferred"

    @property
    def latency(self):
        """Enabled clock cycles from accepting an input to presenting its
        result: the number of register ranks on the path."""
        return len(self.stages)

    @property
    def register_bits(self):
        """Fabric flip-flops of the pipeline, valid bits and the ROM read register included."""
        return sum(s.bits for s in self.stages)

    def as_dict(self):
        """A JSON-ready summary."""
        return {
            "structure": self.structure,
            "latency": self.latency,
            "multiplier_stages": self.multiplier_stages,
            "user_bits": self.user_bits,
            "dsp": self.dsp,
            "multipliers": [{"name": mul.name, "widths": list(mul.widths), "signed": list(mul.signed),
                             "product_width": mul.product_width, "constant": mul.constant}
                            for mul in self.multipliers],
            "register_bits": self.register_bits,
            "rom_bits": self.rom_bits,
            "rom_fields": list(self.rom_fields),
            "pruned": list(self.pruned),
            "stages": [{"name": s.name, "holds": dict(s.holds), "inside": dict(s.inside)} for s in self.stages],
        }


class _Plan:
    """What the unit builds for ``cfg`` and ``rom``: the pruning decisions.

    ``idle``: the steps of :data:`~cubispec.model.golden.PRUNABLE` left out;
    ``constants``: ``{field: code}`` of the fields that are constants;
    ``stored``: the fields the ROM stores (``()`` for one material);
    ``choice``: what the structure builds by the codes of its ROM
    (:meth:`~cubispec.model.structures.Structure.rom_choice`; ``exact``:
    which of ``x*x`` and ``x`` it builds);
    ``pruned``: the record for :attr:`Pipeline.pruned`.
    """

    def __init__(self, cfg, rom, prune):
        fields = tuple(rom.field_widths())
        # Only the steps the structure's RTL has can be left out of it (the
        # exact form has no clamp, only the shifted basis saturates z).
        self.idle = (idle_steps(cfg, rom) if prune else frozenset()) & cfg.plugin.prunable
        unused = {"cutoff"} if "cutoff" in self.idle else set()
        values = {f: {rom.field_value(m, f) for m in rom.materials} for f in fields}
        if len(rom) == 1:
            const = set(fields)
        elif prune:
            const = {f for f in fields if len(values[f]) == 1}
        else:
            const = set()
        stored = tuple(f for f in fields if f not in const and f not in unused)
        if len(rom) > 1 and not stored:
            # Every field is a constant (materials with equal codes): keep one
            # stored so that i_material still selects a word.
            keep = next(f for f in fields if f not in unused)
            stored, const = (keep,), const - {keep}
        self.stored = stored
        self.constants = {f: next(iter(values[f])) for f in const if f not in unused}
        self.choice, extra = cfg.plugin.rom_choice(values, stored, prune)
        pruned = [s for s in PRUNABLE if s in self.idle] + list(extra)
        if len(rom) > 1:
            pruned += [f"rom.{f}" for f in fields if f in const and f not in unused]
        self.pruned = tuple(pruned)


class UnitPorts:
    """The values :func:`build_unit` connects the unit to: one object for the
    component's streams, the flat Verilog ports and the AXI4-Stream ones.

    ``i_valid``, ``i_x``, ``i_material`` (``None`` with one material),
    ``i_user`` (``None`` without user bits) and ``o_ready`` are read;
    ``i_ready``, ``o_valid``, ``o_y`` and ``o_user`` are driven (``o_y``
    must be a :class:`Signal`: the output register writes it).
    """

    def __init__(self, *, i_valid, i_ready, i_x, i_material, i_user, o_valid, o_ready, o_y, o_user):
        self.i_valid, self.i_ready, self.i_x, self.i_material, self.i_user = i_valid, i_ready, i_x, i_material, i_user
        self.o_valid, self.o_ready, self.o_y, self.o_user = o_valid, o_ready, o_y, o_user

    @classmethod
    def signals(cls, spec):
        """Fresh signals for every port of ``spec``, named as the native
        Verilog ports (``i_material``/``i_user``/``o_user`` only where the
        unit has them)."""
        def sig(name, width=1):
            return Signal(width, name=name)
        mat = sig("i_material", material_width(spec.rom)) if len(spec.rom) > 1 else None
        user = spec.user_bits
        return cls(i_valid=sig("i_valid"), i_ready=sig("i_ready"), i_x=sig("i_x", spec.cfg.x.width), i_material=mat,
                   i_user=sig("i_user", user) if user else None, o_valid=sig("o_valid"), o_ready=sig("o_ready"),
                   o_y=sig("o_y", spec.cfg.out.width), o_user=sig("o_user", user) if user else None)


def pipeline(spec):
    """The :class:`Pipeline` (latency, register ranks, multipliers, what was
    pruned) of the unit ``spec`` (a :class:`~cubispec.model.unit.UnitSpec`),
    without making a component.

    Runs the same construction as :func:`build_unit`, recording instead of
    building, so the numbers are those of the circuit.
    """
    require_spec(spec)
    cfg, rom = spec.cfg, spec.rom
    plan = _Plan(cfg, rom, spec.prune)
    p = schedule_for(spec, None)
    _, _, stages = build(p, cfg, rom, UnitPorts.signals(spec), plan)
    width = sum(rom.field_widths()[f] for f in plan.stored)
    return Pipeline(spec.multiplier_stages, spec.user_bits, len(rom) > 1, tuple(stages), tuple(p.multipliers),
                     (len(rom) * width if len(rom) > 1 else 0) + getattr(p, "table_bits", 0), cfg.structure,
                     plan.pruned, plan.stored, spec.dsp)


def build_unit(m, spec, ports, primitive=False):
    """The unit ``spec`` into the module ``m``, connected to ``ports`` (a
    :class:`UnitPorts`), clocked and reset by the ``sync`` domain;
    ``primitive``: vendor primitives where ``spec.dsp`` asks for them (for
    Verilog or a vendor platform), else their Amaranth behaviour.

    The handshake (``docs/pipeline.md``): one clock enable rule
    ``ce = ~o_valid | o_ready`` for every register; ``i_ready = ce & ~rst``;
    ``o_valid`` is low during reset. Each rank computes ``ce`` from its own
    copy of the output's valid register (the same value), so the enable
    reaches the registers through one small fan-out per rank.
    """
    plan = _Plan(spec.cfg, spec.rom, spec.prune)
    p = schedule_for(spec, m, primitive)
    out_valid, out_user, _ = build(p, spec.cfg, spec.rom, ports, plan)
    rst = ResetSignal("sync")
    p.drive_enables(ports.o_valid, ports.o_ready, rst)
    m.d.comb += [
        ports.o_valid.eq(out_valid & ~rst),
        ports.i_ready.eq(p.ce_at(1) & ~rst),
    ]
    if out_user is not None:
        m.d.comb += ports.o_user.eq(out_user)
