"""The pipelined specular unit: the direct form as an Amaranth component.

``docs/pipeline.md`` describes the stages, the handshake and the reset; the
arithmetic is ``docs/fixed-point.md`` step by step, every width and rounding
taken from the :class:`~cubispec.model.datapath.DatapathConfig`.
"""

from dataclasses import dataclass

from amaranth.hdl import Const, Module, Mux, ResetSignal, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from ..model.datapath import DatapathConfig
from ..model.errors import ConfigError
from ..model.fixedpoint import Format
from ..model.rom import Rom
from .arith import align, clamp, fit, round_to, round_window

__all__ = ["Multiplier", "RegisterStage", "Structure", "SpecularUnit", "structure", "material_width"]


def material_width(rom):
    """Width of the ``i_material`` port for ``rom`` (meaningful when ``len(rom) > 1``)."""
    return max(1, (len(rom) - 1).bit_length())


@dataclass(frozen=True)
class Multiplier:
    """One multiplier of the datapath.

    Attributes
    ----------
    name : str
        The step it computes, as in :meth:`DatapathConfig.raw_bits`
        (``"x*x"``, ``"x2*x"``, ``"a*x3"``, ``"b*x2"``, ``"c*x"``).
    widths : tuple of int
        Operand widths (left, right).
    signed : tuple of bool
        Operand signedness (left, right).
    product_width : int
        Width of the full product.
    constant : bool
        One operand is a constant (a coefficient of a one-material scene):
        synthesis builds shifts and adds instead of a multiplier.
    """

    name: str
    widths: tuple
    signed: tuple
    product_width: int
    constant: bool


@dataclass(frozen=True)
class RegisterStage:
    """One rank of pipeline registers: its name and the width of what it holds
    (``valid`` included; ``rom`` is the ROM read port's data register)."""

    name: str
    holds: tuple  # ((value name, width), ...)

    @property
    def bits(self):
        return sum(w for _, w in self.holds)


class _Builder:
    """Builds the datapath into a :class:`Module`, or (``m=None``) only records
    its structure: the register ranks, the multipliers. Both runs go through the
    same :func:`_build`, so the recorded latency and costs are
    those of the circuit."""

    def __init__(self, m, ce):
        self.m = m
        self.ce = ce
        self.stages = []
        self.multipliers = []

    def wire(self, name, value):
        """``value`` as a named signal: every later use refers to its nets, so
        a value used twice is built once (Amaranth re-lowers a re-used
        expression), and the Verilog names it."""
        if self.m is None or isinstance(value, Const):
            return value
        sig = Signal(value.shape(), name=name)
        self.m.d.comb += sig.eq(value)
        return sig

    def multiply(self, name, left, right, width):
        """``left * right``, checked against the width the configuration gives it."""
        product = left * right
        if len(product) != width:
            raise AssertionError(f"{name}: product of {len(product)} bits, config says {width}")
        self.multipliers.append(Multiplier(
            name, (len(left), len(right)), (left.shape().signed, right.shape().signed), width,
            isinstance(left, Const) or isinstance(right, Const)))
        return self.wire("p_" + name.replace("*", "_"), product)

    def register(self, stage, valid, values, extra=(), into=None):
        """One rank, enabled by ``ce``: ``valid`` (reset to 0) and the values
        (reset-less, or the given signals of ``into``); constants pass through
        unregistered. ``extra`` lists register bits made elsewhere (the ROM
        read port's data register)."""
        into = into or {}
        valid_reg = Signal(name=f"{stage}_valid")
        out, holds, stmts = {}, [("valid", 1)], [valid_reg.eq(valid)]
        for name, value in values.items():
            if isinstance(value, Const):
                out[name] = value
                continue
            reg = into.get(name)
            if reg is None:
                reg = Signal(value.shape(), name=f"{stage}_{name}", reset_less=True)
            stmts.append(reg.eq(value))
            holds.append((name, len(reg)))
            out[name] = reg
        self.stages.append(RegisterStage(stage, tuple(holds) + tuple(extra)))
        if self.m is not None:
            with self.m.If(self.ce):
                self.m.d.sync += stmts
        return valid_reg, out

    def registers(self, stage, count, valid, values):
        """``count`` ranks in a row (none: the values pass combinationally)."""
        for i in range(count):
            valid, values = self.register(f"{stage}{i + 1}", valid, values)
        return valid, values

    def rom_read(self, rom, addr):
        """The ROM word at ``addr``, read synchronously with enable ``ce``."""
        if self.m is None:
            return Signal(rom.word_width)
        self.m.submodules.rom = mem = Memory(shape=rom.word_width, depth=len(rom), init=rom.words())
        rom_port = mem.read_port(domain="sync")
        self.m.d.comb += [rom_port.addr.eq(addr), rom_port.en.eq(self.ce)]
        return rom_port.data


@dataclass(frozen=True)
class Structure:
    """The pipeline of a unit, as built: what :func:`structure` returns and
    :class:`SpecularUnit` exposes.

    Attributes
    ----------
    multiplier_stages : int
    has_rom : bool
    stages : tuple of RegisterStage
        The register ranks from input to output.
    multipliers : tuple of Multiplier
    rom_bits : int
        Bits of coefficient ROM (0 for one material).
    """

    multiplier_stages: int
    has_rom: bool
    stages: tuple
    multipliers: tuple
    rom_bits: int

    @property
    def latency(self):
        """Enabled clock cycles from accepting an input to presenting its
        result: the number of register ranks on the path."""
        return len(self.stages)

    @property
    def register_bits(self):
        """Flip-flops of the pipeline, valid bits and the ROM read register included."""
        return sum(s.bits for s in self.stages)

    def as_dict(self):
        """A JSON-ready summary."""
        return {
            "latency": self.latency,
            "multiplier_stages": self.multiplier_stages,
            "multipliers": [{"name": mul.name, "widths": list(mul.widths), "signed": list(mul.signed),
                             "product_width": mul.product_width, "constant": mul.constant}
                            for mul in self.multipliers],
            "register_bits": self.register_bits,
            "rom_bits": self.rom_bits,
            "stages": [{"name": s.name, "holds": dict(s.holds)} for s in self.stages],
        }


def _check(cfg, rom, multiplier_stages):
    if not isinstance(cfg, DatapathConfig):
        raise ConfigError(f"cfg must be a DatapathConfig, not {cfg!r}")
    if cfg.structure != "direct":
        raise ConfigError(f"the unit builds the direct form, not structure {cfg.structure!r}")
    if not isinstance(rom, Rom):
        raise ConfigError(f"rom must be a Rom, not {rom!r}")
    if rom.cfg != cfg:
        raise ConfigError("rom must be coded in the same DatapathConfig as the unit")
    if (not isinstance(multiplier_stages, int) or isinstance(multiplier_stages, bool)
            or multiplier_stages < 0):
        raise ConfigError(f"multiplier_stages must be an integer >= 0, not {multiplier_stages!r}")


class _Ports:
    """Stand-ins for the component's ports, for a run that only records."""

    def __init__(self, cfg, rom):
        self.i_valid = Signal()
        self.i_x = Signal(cfg.x.width)
        self.i_material = Signal(material_width(rom))
        self.o_y = Signal(cfg.out.width)


def structure(cfg, rom, multiplier_stages=1):
    """The :class:`Structure` (latency, register ranks, multipliers) of the
    unit for ``cfg`` and ``rom``, without making a component.

    Runs the same construction as :meth:`SpecularUnit.elaborate`, recording
    instead of building, so the numbers are those of the circuit.
    """
    _check(cfg, rom, multiplier_stages)
    dry = _Builder(None, Signal())
    _build(dry, cfg, rom, multiplier_stages, _Ports(cfg, rom))
    return Structure(multiplier_stages, len(rom) > 1, tuple(dry.stages), tuple(dry.multipliers),
                     rom.bits)


class SpecularUnit(wiring.Component):
    """The specular unit ``y = clamp(a x^3 + b x^2 + c x)`` (0 below the
    cutoff), fully pipelined, one result per clock.

    Parameters
    ----------
    cfg : DatapathConfig
        Every width and rounding step.
    rom : Rom
        The materials' codes, coded in ``cfg``. With one material there is no
        ROM and no ``i_material`` port: the codes are constants.
    multiplier_stages : int
        Register ranks after each of the three multiplier levels (``x*x``;
        ``x2*x``, ``b*x2``, ``c*x``; ``a*x3``), ``>= 0``. With 0 the whole
        datapath is combinational between the input and output registers.

    Members
    -------
    i_valid : In(1)
    i_ready : Out(1)
        ``(~o_valid | o_ready) & ~rst``: low while the output is stalled and during reset.
    i_x : In(cfg.x.width)
        Input code; codes above 1.0 saturate to 1.0.
    i_material : In(material_width(rom))
        ROM index, only when ``len(rom) > 1``; must be below ``len(rom)``.
    o_valid : Out(1)
        Low during reset.
    o_ready : In(1)
    o_y : Out(cfg.out.width)
        The output code of the golden model for the input accepted
        :attr:`latency` enabled clock cycles earlier; 0 after reset.

    ``docs/pipeline.md`` describes the ranks, the handshake and the reset.
    """

    def __init__(self, cfg, rom, multiplier_stages=1):
        self._structure = structure(cfg, rom, multiplier_stages)
        self._cfg = cfg
        self._rom = rom
        members = {"i_valid": In(1), "i_ready": Out(1), "i_x": In(cfg.x.width)}
        if self.has_rom:
            members["i_material"] = In(material_width(rom))
        members.update({"o_valid": Out(1), "o_ready": In(1), "o_y": Out(cfg.out.width)})
        super().__init__(wiring.Signature(members))

    # -- facts ---------------------------------------------------------------
    @property
    def cfg(self):
        return self._cfg

    @property
    def rom(self):
        return self._rom

    @property
    def structure(self):
        """The :class:`Structure` of this unit."""
        return self._structure

    @property
    def multiplier_stages(self):
        return self._structure.multiplier_stages

    @property
    def has_rom(self):
        """Whether the coefficients come from a ROM (more than one material)."""
        return self._structure.has_rom

    @property
    def stages(self):
        """The register ranks from input to output, as :class:`RegisterStage`."""
        return self._structure.stages

    @property
    def latency(self):
        """Enabled clock cycles from accepting an input to presenting its
        result: the number of register ranks on the path (``2 + 3 *
        multiplier_stages``)."""
        return self._structure.latency

    @property
    def multipliers(self):
        """The multipliers, as :class:`Multiplier`."""
        return self._structure.multipliers

    @property
    def register_bits(self):
        """Flip-flops of the pipeline, valid bits and the ROM read register included."""
        return self._structure.register_bits

    @property
    def rom_bits(self):
        """Bits of coefficient ROM (0 for one material)."""
        return self._structure.rom_bits

    def cost(self):
        """A JSON-ready summary of the structure (:meth:`Structure.as_dict`)."""
        return self._structure.as_dict()

    # -- circuit -------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        ce = Signal()
        out_valid = _build(_Builder(m, ce), self._cfg, self._rom, self.multiplier_stages, self)
        rst = ResetSignal("sync")
        m.d.comb += [
            self.o_valid.eq(out_valid & ~rst),
            ce.eq(~self.o_valid | self.o_ready),
            self.i_ready.eq(ce & ~rst),
        ]
        return m


def _coefficients(b, rom, ports):
    """``a, b, c, cutoff`` as values: fields of the synchronously read ROM
    word, or constants (the same fields of the one word)."""
    signs = {"a": True, "b": True, "c": True, "cutoff": False}
    fields = rom.field_slices()
    if len(rom) > 1:
        word = b.rom_read(rom, ports.i_material)
        return {name: (word[lsb:lsb + width].as_signed() if signs[name]
                       else word[lsb:lsb + width])
                for name, (lsb, width) in fields.items()}
    word, = rom.words()
    out = {}
    for name, (lsb, width) in fields.items():
        code = (word >> lsb) & ((1 << width) - 1)
        if signs[name] and code >> (width - 1):
            code -= 1 << width
        out[name] = Const(code, signed(width) if signs[name] else width)
    return out


def _build(b, cfg, rom, k, ports):
    """The datapath, rank by rank, into the builder ``b``; returns the
    output rank's valid bit. ``ports`` has ``i_valid``, ``i_x``,
    ``i_material`` (used only with a ROM) and ``o_y``.

    Each product is cut to the window of bits its rounding uses
    (:func:`round_window`) before it is registered.
    """
    raw = cfg.raw_bits()
    xf, x2f = cfg.x.frac_bits, cfg.x2.frac_bits
    total_fmt = cfg.sum_format
    sf = total_fmt.frac_bits
    fmt_x2, fmt_x3 = cfg.x2_format, cfg.x3_format
    fmt_pa, fmt_pb, fmt_pc = (cfg.product_format(n) for n in "abc")

    # Rank "in": the input code, and (in parallel) the ROM word.
    extra = (("rom", rom.word_width),) if len(rom) > 1 else ()
    valid, v = b.register("in", ports.i_valid, {"x": ports.i_x}, extra=extra)
    coef = _coefficients(b, rom, ports)

    # Level 1: saturate, decide the cutoff, square.
    w = b.wire
    xs = w("xs", clamp(v["x"], 0, cfg.x_sat.one, cfg.x_sat))
    cutoff = coef["cutoff"]
    keep = Const(1, 1) if isinstance(cutoff, Const) and cutoff.value == 0 else w("keep", xs >= cutoff)
    p_xx, f_xx = round_window(b.multiply("x*x", xs, xs, raw["x*x"]), 2 * xf, fmt_x2,
                              cfg.x2.rounding)
    valid, v = b.registers("sq", k, valid, {
        "xs": xs, "keep": keep, "p_xx": p_xx, "a": coef["a"], "b": coef["b"], "c": coef["c"]})

    # Level 2: round the square; the cube, b*x2 and c*x.
    x2 = w("x2", round_to(v["p_xx"], f_xx, fmt_x2, cfg.x2.rounding))
    p_x3, f_x3 = round_window(b.multiply("x2*x", x2, v["xs"], raw["x2*x"]), x2f + xf, fmt_x3,
                              cfg.x3.rounding)
    p_b, f_b = round_window(b.multiply("b*x2", v["b"], x2, raw["b*x2"]), cfg.b.frac_bits + x2f,
                            fmt_pb, cfg.pb.rounding)
    p_c, f_c = round_window(b.multiply("c*x", v["c"], v["xs"], raw["c*x"]), cfg.c.frac_bits + xf,
                            fmt_pc, cfg.pc.rounding)
    valid, v = b.registers("mul", k, valid, {
        "keep": v["keep"], "p_x3": p_x3, "p_b": p_b, "p_c": p_c, "a": v["a"]})

    # Level 3: round the cube and the products b*x2, c*x; their sum; a*x3.
    x3 = w("x3", round_to(v["p_x3"], f_x3, fmt_x3, cfg.x3.rounding))
    pb = w("pb", round_to(v["p_b"], f_b, fmt_pb, cfg.pb.rounding))
    pc = w("pc", round_to(v["p_c"], f_c, fmt_pc, cfg.pc.rounding))
    s_bc = w("s_bc", fit(align(pb, fmt_pb.frac_bits, total_fmt)
                         + align(pc, fmt_pc.frac_bits, total_fmt), total_fmt))
    p_a, f_a = round_window(b.multiply("a*x3", v["a"], x3, raw["a*x3"]), cfg.a.frac_bits
                            + fmt_x3.frac_bits, fmt_pa, cfg.pa.rounding)
    valid, v = b.registers("cub", k, valid, {"keep": v["keep"], "p_a": p_a, "s_bc": s_bc})

    # Output: round a*x3, the exact sum, clamp, output rounding, saturation, cutoff.
    pa = w("pa", round_to(v["p_a"], f_a, fmt_pa, cfg.pa.rounding))
    total = w("total", fit(align(pa, fmt_pa.frac_bits, total_fmt) + v["s_bc"], total_fmt))
    clamped = w("clamped", clamp(total, 0, 1 << sf, cfg.clamped_format))   # in [0, 1]
    y = w("y_round", round_to(clamped, sf, Format(False, 1, cfg.out.frac_bits), cfg.out_rounding))
    y = w("y_sat", clamp(y, 0, cfg.out.max_code, cfg.out))
    y = Mux(v["keep"], y, 0)
    valid, _ = b.register("out", valid, {"y": y}, into={"y": ports.o_y})
    return valid
