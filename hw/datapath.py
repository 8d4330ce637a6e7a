"""The unit's datapath, written once for every schedule.

The parts every structure shares are here: the input's saturation, the ROM
read (or the constants), the cutoff, the clamp to [0, 1] with the output
rounding of a sum, and the output's saturation. Between them is the
structure's own arithmetic, written once in its module of
:mod:`cubispec.model.structures` (``cfg.plugin.datapath``) as a function of
the primitives of a :class:`~cubispec.hw.schedule.Schedule` (multiply-and-round,
logic, wiring, clamp) and of :data:`PRIMITIVES`, every width and rounding taken
from the :class:`~cubispec.model.datapath.DatapathConfig`; the schedule alone
decides where the registers go (``docs/pipeline.md``). What pruning leaves out
comes from the unit's pruning plan (``plan``: ``idle`` steps, ``stored`` and
``constants`` ROM fields, the structure's ``choice``).
"""

from types import SimpleNamespace

from amaranth.hdl import Cat, Const, Mux, Signal, signed
from amaranth.lib.memory import Memory

from ..model.fixedpoint import Format
from .arith import align, clamp, fit, round_to
from .schedule import Staged, register_name

__all__ = ["build", "PRIMITIVES"]


def _coefficients(p, rom, material, plan):
    """The ROM fields as staged values: the fields of the word read
    synchronously at rank ``in`` (one read port, addressed by ``material``),
    or constants. A field that is neither (the cutoff, when pruned) is
    absent. Returns the values and the read register's bits."""
    signs, widths = rom.field_signs(), rom.field_widths()
    out = {name: Staged(Const(code, signed(widths[name]) if signs[name] else widths[name]), None, name)
           for name, code in plan.constants.items()}
    if not plan.stored:
        return out, 0
    slices, words = rom.pack(plan.stored)
    width = sum(w for _, w in slices.values())
    if p.m is None:
        data = Signal(width)
    else:
        p.m.submodules.rom = mem = Memory(shape=width, depth=len(words), init=words)
        port = mem.read_port(domain="sync")
        # The read register under the name the manifest gives it (rank 1, "rom").
        data = Signal(width, name=register_name(p.reg_prefix(1), "rom"))
        p.m.d.comb += [port.addr.eq(material), port.en.eq(p.ce_at(1)), data.eq(port.data)]
    for name in plan.stored:
        lsb, w = slices[name]
        bits = data[lsb:lsb + w]
        out[name] = Staged(bits.as_signed() if signs[name] else bits, 1, name)
    return out, width


def build(p, cfg, rom, ports, plan):
    """The datapath into the schedule ``p``; returns the output rank's valid
    bit, its user bits (``None`` without) and the
    :class:`~cubispec.hw.schedule.RegisterStage` records. ``ports`` has
    ``i_valid``, ``i_x``, ``i_material`` (used with a ROM), ``i_user``
    (``None`` without user bits) and ``o_y``."""
    # Rank "in": the input code, saturated; the ROM word, read in parallel.
    xs = p.enter(ports.i_x, lambda x: clamp(x, 0, cfg.x_sat.one, cfg.x_sat), name="xs")
    coef, rom_bits = _coefficients(p, rom, ports.i_material if plan.stored else None, plan)
    # A structure that reads a table of its own (segmented) addresses it by
    # the material, which enters with the input (rank 0, before its register).
    plan.rom = rom
    plan.material = None if ports.i_material is None else Staged(ports.i_material, 0, "material")
    cutoff = coef.get("cutoff")
    if cutoff is None or (isinstance(cutoff.value, Const) and cutoff.value.value == 0):
        keep = Staged(Const(1, 1), None, "keep")
    else:
        keep = p.op(lambda x, c: x >= c, xs, cutoff, name="keep")
    y = cfg.plugin.datapath(p, PRIMITIVES, cfg, xs, coef, plan)
    final = p.clamp(y, 0, cfg.out.max_code, cfg.out, keep=keep, into=ports.o_y, name="y")
    return p.stages(ports.i_valid, final.rank, {1: (("rom", rom_bits),)} if rom_bits else {}, ports.i_user)


def _modular(plan):
    """Whether both clamp sides are pruned: the sum is then known to be in
    [0, 1] at every input that reaches the output, so only its low bits
    (``cfg.clamped_format``) are computed and registered."""
    return {"clamp_low", "clamp_high"} <= plan.idle


def _output(p, cfg, total, plan):
    """Clamp the exact sum (format ``cfg.sum_format``, or ``cfg.clamped_format``
    when modular) to [0, 1] and round it to the output; the saturation and
    the cutoff follow in :func:`build`."""
    sf = cfg.sum_format.frac_bits
    clamped = p.clamp(total, 0, 1 << sf, cfg.clamped_format, low="clamp_low" not in plan.idle,
                      high="clamp_high" not in plan.idle, name="clamped")
    return p.op(lambda v: round_to(v, sf, Format(False, 1, cfg.out.frac_bits), cfg.out_rounding), clamped,
                name="y_round")


#: What a structure's datapath (:meth:`cubispec.model.structures.Structure.datapath`)
#: builds with besides the schedule: ``model`` builds no circuit, so the
#: Amaranth values and the rounding primitives come from here.
PRIMITIVES = SimpleNamespace(Const=Const, Mux=Mux, Cat=Cat, fit=fit, align=align, round_to=round_to, output=_output,
                             modular=_modular)
