"""The pipelined specular unit as an Amaranth component, for every structure.

``docs/pipeline.md`` describes the stages, the handshake, the reset and the
pruning; the arithmetic is ``docs/fixed-point.md`` step by step (the
``direct``, ``horner``, ``shifted`` and ``exact`` structures), every width and
rounding taken from the :class:`~cubispec.model.datapath.DatapathConfig`.
"""

from dataclasses import dataclass

from amaranth.hdl import Cat, Const, Module, Mux, ResetSignal, Signal, Value, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from ..model.errors import ConfigError
from ..model.fixedpoint import Format
from ..model.golden import PRUNABLE, idle_steps
from ..model.unit import TIMED_STAGES, UnitSpec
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
        (``direct``: ``"x*x"``, ``"x2*x"``, ``"a*x3"``, ``"b*x2"``, ``"c*x"``;
        ``horner``: ``"a*x"``, ``"ua*x"``, ``"ub*x"``; ``shifted``: ``"a*z"``,
        ``"ua*z"``, ``"ub*z"``; ``exact``: ``"x*x"``).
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

    def rom_read(self, width, words, addr):
        """The ROM word (``width`` bits, ``words`` the image) at ``addr``, read
        synchronously with enable ``ce``."""
        if self.m is None:
            return Signal(width)
        self.m.submodules.rom = mem = Memory(shape=width, depth=len(words), init=words)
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
        More than one material: an ``i_material`` port (and, unless every
        field is a constant, a ROM).
    stages : tuple of RegisterStage
        The register ranks from input to output.
    multipliers : tuple of Multiplier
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
    """

    multiplier_stages: int
    has_rom: bool
    stages: tuple
    multipliers: tuple
    rom_bits: int
    structure: str = "direct"
    pruned: tuple = ()
    rom_fields: tuple = ()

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
            "structure": self.structure,
            "latency": self.latency,
            "multiplier_stages": self.multiplier_stages,
            "multipliers": [{"name": mul.name, "widths": list(mul.widths), "signed": list(mul.signed),
                             "product_width": mul.product_width, "constant": mul.constant}
                            for mul in self.multipliers],
            "register_bits": self.register_bits,
            "rom_bits": self.rom_bits,
            "rom_fields": list(self.rom_fields),
            "pruned": list(self.pruned),
            "stages": [{"name": s.name, "holds": dict(s.holds)} for s in self.stages],
        }


class _Plan:
    """What the unit builds for ``cfg`` and ``rom``: the pruning decisions.

    ``idle``: the steps of :data:`~cubispec.model.golden.PRUNABLE` left out;
    ``constants``: ``{field: code}`` of the fields that are constants;
    ``stored``: the fields the ROM stores (``()`` for one material);
    ``pruned``: the record for :attr:`Structure.pruned`.
    """

    def __init__(self, cfg, rom, prune):
        fields = tuple(rom.field_widths())
        self.idle = idle_steps(cfg, rom) if prune else frozenset()
        if cfg.structure != "shifted":
            self.idle -= {"clamp_z"}
        if cfg.structure == "exact":
            self.idle -= {"clamp_low", "clamp_high"}          # the exact form has no clamp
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
        self.square = None
        if cfg.structure == "exact":
            squares = values["square"]
            self.square = ("var" if "square" in stored or not prune else
                           ("one" if squares == {1} else "zero"))
        pruned = [s for s in PRUNABLE if s in self.idle]
        if self.square == "zero":
            pruned.append("x*x")
        if len(rom) > 1:
            pruned += [f"rom.{f}" for f in fields if f in const and f not in unused]
        self.pruned = tuple(pruned)


def _check(spec):
    if not isinstance(spec, UnitSpec):
        raise ConfigError(f"a unit must be described by a UnitSpec, not {spec!r}")


class _Ports:
    """Stand-ins for the component's ports, for a run that only records."""

    def __init__(self, cfg, rom):
        self.i_valid = Signal()
        self.i_x = Signal(cfg.x.width)
        self.i_material = Signal(material_width(rom))
        self.o_y = Signal(cfg.out.width)


def structure(spec):
    """The :class:`Structure` (latency, register ranks, multipliers, what was
    pruned) of the unit ``spec`` (a :class:`~cubispec.model.unit.UnitSpec`),
    without making a component.

    Runs the same construction as :meth:`SpecularUnit.elaborate`, recording
    instead of building, so the numbers are those of the circuit.
    """
    _check(spec)
    cfg, rom = spec.cfg, spec.rom
    plan = _Plan(cfg, rom, spec.prune)
    dry = _Builder(None, Signal())
    _build(dry, cfg, rom, spec.multiplier_stages, _Ports(cfg, rom), plan)
    width = sum(rom.field_widths()[f] for f in plan.stored)
    return Structure(spec.multiplier_stages, len(rom) > 1, tuple(dry.stages), tuple(dry.multipliers),
                     len(rom) * width if len(rom) > 1 else 0, cfg.structure, plan.pruned, plan.stored)


class SpecularUnit(wiring.Component):
    """The specular unit: the configured structure's ``y`` (clamped to
    [0, 1], 0 below the cutoff), fully pipelined, one result per clock.

    Parameters
    ----------
    spec : UnitSpec
        The unit, whole (:class:`~cubispec.model.unit.UnitSpec`):

        * ``cfg``: every width and rounding step, and the structure
          (``direct``, ``horner``, ``shifted`` or ``exact``);
        * ``rom``: the materials' codes. With one material there is no ROM
          and no ``i_material`` port: the codes are constants;
        * ``multiplier_stages``: with the ``levels`` schedule (0 .. 3), the
          register ranks after each multiplier level; 0 makes the whole
          datapath combinational between the input and output registers.
          At :data:`~cubispec.model.unit.TIMED_STAGES` (4), the ``timed``
          schedule: every multiplier split into DSP-sized limb products
          registered at the DSP, at most one carry chain per rank
          (``docs/pipeline.md``);
        * ``prune``: leave out what the configuration and the ROM prove can
          never change an output (:attr:`Structure.pruned`); the outputs are
          the same either way. ``False`` builds the generic unit of the
          structure.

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

    def __init__(self, spec):
        self._structure = structure(spec)
        self._spec = spec
        cfg, rom = spec.cfg, spec.rom
        members = {"i_valid": In(1), "i_ready": Out(1), "i_x": In(cfg.x.width)}
        if self.has_rom:
            members["i_material"] = In(material_width(rom))
        members.update({"o_valid": Out(1), "o_ready": In(1), "o_y": Out(cfg.out.width)})
        super().__init__(wiring.Signature(members))

    # -- facts ---------------------------------------------------------------
    @property
    def spec(self):
        """The :class:`~cubispec.model.unit.UnitSpec` this unit was built from."""
        return self._spec

    @property
    def cfg(self):
        return self._spec.cfg

    @property
    def rom(self):
        return self._spec.rom

    @property
    def prune(self):
        return self._spec.prune

    @property
    def structure(self):
        """The :class:`Structure` of this unit."""
        return self._structure

    @property
    def pruned(self):
        """What was left out (:attr:`Structure.pruned`)."""
        return self._structure.pruned

    @property
    def multiplier_stages(self):
        return self._structure.multiplier_stages

    @property
    def has_rom(self):
        """Whether the unit selects a material (more than one material)."""
        return self._structure.has_rom

    @property
    def stages(self):
        """The register ranks from input to output, as :class:`RegisterStage`."""
        return self._structure.stages

    @property
    def latency(self):
        """Enabled clock cycles from accepting an input to presenting its
        result: the number of register ranks on the path (``2 + 3 *
        multiplier_stages`` for ``direct``, ``horner`` and ``shifted``;
        ``2 + multiplier_stages`` for ``exact`` with a square, 2 without;
        for the timing-driven pipeline, ``multiplier_stages >= 4``, the count
        of ``docs/pipeline.md``, e.g. 19 for the default scene)."""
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
        plan = _Plan(self.cfg, self.rom, self.prune)
        out_valid = _build(_Builder(m, ce), self.cfg, self.rom, self.multiplier_stages, self, plan)
        rst = ResetSignal("sync")
        m.d.comb += [
            self.o_valid.eq(out_valid & ~rst),
            ce.eq(~self.o_valid | self.o_ready),
            self.i_ready.eq(ce & ~rst),
        ]
        return m


def _coefficients(b, rom, ports, plan):
    """The ROM fields as values: fields of the synchronously read (stored)
    word, or constants. A field that is neither (the cutoff, when pruned)
    is absent."""
    signs = rom.field_signs()
    widths = rom.field_widths()
    out = {}
    if plan.stored:
        slices, words = rom.pack(plan.stored)
        word = b.rom_read(sum(w for _, w in slices.values()), words, ports.i_material)
        for name, (lsb, width) in slices.items():
            bits = word[lsb:lsb + width]
            out[name] = bits.as_signed() if signs[name] else bits
    for name, code in plan.constants.items():
        out[name] = Const(code, signed(widths[name]) if signs[name] else widths[name])
    return out


def _build(b, cfg, rom, k, ports, plan):
    """The datapath: the timing-driven pipeline for ``k >= TIMED_STAGES``
    (:func:`_build_timed`), else the datapath, rank by rank, into the builder ``b``; returns the
    output rank's valid bit. ``ports`` has ``i_valid``, ``i_x``,
    ``i_material`` (used only with a ROM) and ``o_y``.

    Each product is cut to the window of bits its rounding uses
    (:func:`round_window`) before it is registered.
    """
    if k >= TIMED_STAGES:
        return _build_timed(b, cfg, rom, ports, plan)
    # Rank "in": the input code, and (in parallel) the ROM word.
    width = sum(rom.field_widths()[f] for f in plan.stored)
    extra = (("rom", width),) if plan.stored else ()
    valid, v = b.register("in", ports.i_valid, {"x": ports.i_x}, extra=extra)
    coef = _coefficients(b, rom, ports, plan)

    # Level 1 starts with: saturate, decide the cutoff.
    xs = b.wire("xs", clamp(v["x"], 0, cfg.x_sat.one, cfg.x_sat))
    cutoff = coef.get("cutoff")
    if cutoff is None or (isinstance(cutoff, Const) and cutoff.value == 0):
        keep = Const(1, 1)
    else:
        keep = b.wire("keep", xs >= cutoff)

    body = {"direct": _direct, "horner": _horner, "shifted": _horner, "exact": _exact}[cfg.structure]
    valid, keep, y = body(b, cfg, k, valid, xs, keep, coef, plan)
    y = Mux(keep, y, 0)
    valid, _ = b.register("out", valid, {"y": y}, into={"y": ports.o_y})
    return valid


def _modular(plan):
    """Whether both clamp sides are pruned: the sum is then known to be in
    [0, 1] at every input that reaches the output, so only its low bits
    (``cfg.clamped_format``) are computed and registered."""
    return {"clamp_low", "clamp_high"} <= plan.idle


def _wrap_format(fmt):
    """The unsigned format with ``fmt``'s fractional bits and one integer bit:
    where a term of a sum known to be in [0, 1] is kept modulo 2."""
    return Format(False, 1, fmt.frac_bits)


def _output(b, cfg, total, plan):
    """Clamp the exact sum (format ``cfg.sum_format``, or ``cfg.clamped_format``
    when modular) to [0, 1], round to the output, saturate to its largest code."""
    sf = cfg.sum_format.frac_bits
    w = b.wire
    clamped = w("clamped", clamp(total, 0, 1 << sf, cfg.clamped_format,
                                 low="clamp_low" not in plan.idle, high="clamp_high" not in plan.idle))
    y = w("y_round", round_to(clamped, sf, Format(False, 1, cfg.out.frac_bits), cfg.out_rounding))
    return w("y_sat", clamp(y, 0, cfg.out.max_code, cfg.out))


def _direct(b, cfg, k, valid, xs, keep, coef, plan):
    """``direct``: x*x; x2*x, b*x2, c*x; a*x3; the sum."""
    raw = cfg.raw_bits()
    w = b.wire
    xf, x2f = cfg.x.frac_bits, cfg.x2.frac_bits
    modular = _modular(plan)
    total_fmt = cfg.clamped_format if modular else cfg.sum_format
    fmt_x2, fmt_x3 = cfg.x2_format, cfg.x3_format
    fmt_pa, fmt_pb, fmt_pc = (cfg.product_format(n) for n in "abc")
    if modular:   # each product only modulo 2: the sum's low bits
        fmt_pa, fmt_pb, fmt_pc = (_wrap_format(f) for f in (fmt_pa, fmt_pb, fmt_pc))

    # Level 1: square.
    p_xx, f_xx = round_window(b.multiply("x*x", xs, xs, raw["x*x"]), 2 * xf, fmt_x2, cfg.x2.rounding)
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

    # Output: round a*x3, the exact sum, clamp, output rounding, saturation.
    pa = w("pa", round_to(v["p_a"], f_a, fmt_pa, cfg.pa.rounding))
    total = w("total", fit(align(pa, fmt_pa.frac_bits, total_fmt) + v["s_bc"], total_fmt))
    return valid, v["keep"], _output(b, cfg, total, plan)


def _horner(b, cfg, k, valid, xs, keep, coef, plan):
    """``horner`` (t = x) and ``shifted`` (t = z): round(a t) + b, round(. t) + c,
    round(. t) (+ 1 for ``shifted``)."""
    raw = cfg.raw_bits()
    w = b.wire
    f = cfg.horner_formats()
    tf = cfg.x.frac_bits
    modular = _modular(plan)
    if cfg.structure == "shifted":
        tname = "z"
        one = cfg.x_sat.one
        d = w("d", fit(Const(one, cfg.x_sat.width) - xs, cfg.x_sat))       # 1 - x, in [0, 1]
        shift = coef["shift"]
        shifted = d.shift_left(shift.value) if isinstance(shift, Const) else d << shift
        # z <= 1 at every input that reaches the output unless clamp_z is kept.
        z = w("z", clamp(shifted, 0, one, cfg.z_format) if "clamp_z" not in plan.idle
              else fit(shifted, cfg.z_format))
        t = z
    else:
        tname, t = "x", xs

    # Level 1: a * t.
    p, fp = round_window(b.multiply(f"a*{tname}", coef["a"], t, raw[f"a*{tname}"]),
                         cfg.a.frac_bits + tf, f["pa"], cfg.pa.rounding)
    valid, v = b.registers("pa", k, valid, {"keep": keep, "t": t, "p": p, "b": coef["b"], "c": coef["c"]})

    # Level 2: pa, ua = pa + b, ua * t.
    pa = w("pa", round_to(v["p"], fp, f["pa"], cfg.pa.rounding))
    ua = w("ua", fit(align(pa, f["pa"].frac_bits, f["ua"]) + align(v["b"], cfg.b.frac_bits, f["ua"]), f["ua"]))
    p, fp = round_window(b.multiply(f"ua*{tname}", ua, v["t"], raw[f"ua*{tname}"]),
                         f["ua"].frac_bits + tf, f["pb"], cfg.pb.rounding)
    valid, v = b.registers("pb", k, valid, {"keep": v["keep"], "t": v["t"], "p": p, "c": v["c"]})

    # Level 3: pb, ub = pb + c, ub * t.
    pb = w("pb", round_to(v["p"], fp, f["pb"], cfg.pb.rounding))
    ub = w("ub", fit(align(pb, f["pb"].frac_bits, f["ub"]) + align(v["c"], cfg.c.frac_bits, f["ub"]), f["ub"]))
    fmt_pc = _wrap_format(f["pc"]) if modular else f["pc"]
    p, fp = round_window(b.multiply(f"ub*{tname}", ub, v["t"], raw[f"ub*{tname}"]),
                         f["ub"].frac_bits + tf, fmt_pc, cfg.pc.rounding)
    valid, v = b.registers("pc", k, valid, {"keep": v["keep"], "p": p})

    # Output: pc, the sum (pc, or 1 + pc), clamp, output rounding, saturation.
    pc = w("pc", round_to(v["p"], fp, fmt_pc, cfg.pc.rounding))
    total_fmt = cfg.clamped_format if modular else f["sum"]
    if cfg.structure == "shifted":
        total = w("total", fit(align(pc, fmt_pc.frac_bits, total_fmt)
                               + Const(1 << fmt_pc.frac_bits, fmt_pc.frac_bits + 1), total_fmt))
    else:
        total = w("total", fit(pc, total_fmt))
    return valid, v["keep"], _output(b, cfg, total, plan)


def _exact(b, cfg, k, valid, xs, keep, coef, plan):
    """``exact``: round(x*x) or round(x) to the output, by the material's square bit."""
    xf, of = cfg.x.frac_bits, cfg.out.frac_bits
    fmt_y = Format(False, 1, of)
    values = {"keep": keep}
    if plan.square != "zero":
        p, fp = round_window(b.multiply("x*x", xs, xs, cfg.raw_bits()["x*x"]), 2 * xf, fmt_y,
                             cfg.out_rounding)
        values["p"] = p
    if plan.square != "one":
        values["y_lin"] = b.wire("y_lin", round_to(xs, xf, fmt_y, cfg.out_rounding))
    if plan.square == "var":
        values["square"] = coef["square"]
    valid, v = b.registers("sq", k if plan.square != "zero" else 0, valid, values)
    if plan.square != "zero":
        y_sq = b.wire("y_sq", round_to(v["p"], fp, fmt_y, cfg.out_rounding))
    if plan.square == "var":
        y = Mux(v["square"], y_sq, v["y_lin"])
    else:
        y = y_sq if plan.square == "one" else v["y_lin"]
    return valid, v["keep"], b.wire("y_sat", clamp(y, 0, cfg.out.max_code, cfg.out))


# =============================================================================
# The timing-driven pipeline (multiplier_stages >= TIMED_STAGES)
# =============================================================================
#
# Every value carries the rank it is registered at; an operation on values of
# different ranks reads the earlier ones through delay registers (made once
# per value and rank), so the ranks line up by construction. Each rank holds
# at most one carry chain (one adder, one rounding, or the comparators of a
# clamp) or one level of DSP multipliers whose operands come straight from
# registers and whose partial products are registered at the DSP output.

LIMB = 17
"""Bits of an unsigned limb of a multiplier operand (a signed top limb may be
one more): every partial product fits one 18 x 18 signed DSP multiplier."""


LATE_ROM = False
"""Timing-driven pipeline: read each ROM field at the rank of its first use
(``i_material`` delayed instead of the wide coefficients: 1601 instead of 1695
flip-flops after synthesis for the default scene, but 131.2 instead of
133.8 MHz median on ECP5-25k); ``False`` reads the whole word at rank ``in``."""


class _Staged:
    """A value and the rank it is valid at (``None``: a constant, valid everywhere)."""

    __slots__ = ("value", "rank", "name")

    def __init__(self, value, rank, name):
        self.value, self.rank, self.name = value, rank, name


class _Pipe:
    """The ranks of the timing-driven pipeline, built into (or recorded by) a :class:`_Builder`."""

    def __init__(self, b):
        self.b = b
        self.holds = {}     # rank -> [(name, width), ...]
        self.delays = {}    # (id(value), rank) -> (staged source, delayed Value)
        self.uses = None    # recording run: {ROM field: first rank it is read at}
        self.watch = {}     # id(staged ROM field) -> field name

    def reg(self, sv, name=None, into=None, keep=False):
        """``sv`` registered: valid one rank later (a constant stays as it is);
        ``keep``: synthesis must not merge it with an equal register."""
        name = name or sv.name
        if isinstance(sv.value, Const):
            return _Staged(sv.value, None, name)
        rank = sv.rank + 1
        sig = into if into is not None else Signal(sv.value.shape(), name=f"t{rank}_{name}",
                                                   reset_less=True, attrs={"keep": 1} if keep else {})
        if self.b.m is not None:
            with self.b.m.If(self.b.ce):
                self.b.m.d.sync += sig.eq(sv.value)
        names = {n for n, _ in self.holds.setdefault(rank, [])}
        hold, i = name, 1
        while hold in names:
            i += 1
            hold = f"{name}_{i}"
        self.holds[rank].append((hold, len(sig)))
        return _Staged(sig, rank, name)

    def at(self, sv, rank, _inner=False):
        """The value of ``sv`` as seen at ``rank`` (delayed as needed)."""
        if self.uses is not None and id(sv) in self.watch and not _inner:
            name = self.watch[id(sv)]
            self.uses[name] = min(self.uses.get(name, rank), rank)
        if sv.rank is None or sv.rank == rank:
            return sv.value
        if sv.rank > rank:
            raise AssertionError(f"{sv.name} is valid at rank {sv.rank}, read at {rank}")
        key = (id(sv), rank)
        if key not in self.delays:
            prev = _Staged(self.at(sv, rank - 1, True), rank - 1, sv.name)
            self.delays[key] = (sv, self.reg(prev).value)
        return self.delays[key][1]

    def op(self, fn, *svs, name, register=True):
        """``fn`` of the values at the latest of their ranks, registered one rank later
        (``register=False``: wiring only, at that rank)."""
        ranks = [v.rank for v in svs if v.rank is not None]
        rank = max(ranks) if ranks else 0
        out = _Staged(Value.cast(fn(*[self.at(v, rank) for v in svs])), rank, name)
        return self.reg(out) if register else out


def _mod(value, n):
    """The low ``n`` bits of ``value`` (sign- or zero-extended when shorter), unsigned."""
    value = Value.cast(value)
    if len(value) >= n:
        return value[:n]
    ext = value[-1] if value.shape().signed else Const(0, 1)
    return Cat(value, ext.replicate(n - len(value)))


def _limbs(value):
    """``(limb, shift)`` pairs with ``value == sum(limb << shift)``: unsigned
    :data:`LIMB`-bit limbs and a top limb of the value's signedness (up to
    ``LIMB + 1`` bits when signed). A constant is one limb."""
    if isinstance(value, Const):
        return [(value, 0)]
    width, sgn = len(value), value.shape().signed
    out, lo = [], 0
    while width - lo > (LIMB + 1 if sgn else LIMB):
        out.append((value[lo:lo + LIMB], lo))
        lo += LIMB
    top = value[lo:width]
    out.append((top.as_signed() if sgn else top, lo))
    return out


def _window_bounds(width, signed_, frac_bits, fmt, rounding):
    """``(lo, hi)``: the bits of a ``width``-bit product that :func:`round_window` keeps."""
    probe = Signal(signed(width) if signed_ else width)
    window, wf = round_window(probe, frac_bits, fmt, rounding)
    lo = frac_bits - wf
    return lo, lo + len(window)


def _pmul(p, name, left, right, width, frac_bits, fmt, rounding):
    """``round_to(left * right, frac_bits, fmt, rounding)`` in ranks: the limb
    products (one DSP each) registered at the multiplier outputs, summed
    pairwise (one adder per rank), then the rounding in its own rank. Sums
    keep only the bits below the top of the rounding window (:func:`round_window`)."""
    rank = max([v.rank for v in (left, right) if v.rank is not None], default=0)
    lv, rv = p.at(left, rank), p.at(right, rank)
    product = lv * rv
    if len(product) != width:
        raise AssertionError(f"{name}: product of {len(product)} bits, config says {width}")
    sgn = product.shape().signed
    p.b.multipliers.append(Multiplier(
        name, (len(lv), len(rv)), (lv.shape().signed, rv.shape().signed), width,
        isinstance(lv, Const) or isinstance(rv, Const)))
    _, hi = _window_bounds(width, sgn, frac_bits, fmt, rounding)
    tag = name.replace("*", "_")
    terms = []
    for la, sa in _limbs(lv):
        for lb, sb in _limbs(rv):
            shift = sa + sb
            if shift >= hi:
                continue
            # Each DSP reads its own copy of its operand limbs, registered
            # next to it (kept apart by synthesis): no operand register fans
            # out across the DSP column.
            ra, rb = (op if isinstance(op, Const) else
                      p.reg(_Staged(op, rank, f"op_{tag}"), keep=True).value for op in (la, lb))
            terms.append((p.reg(_Staged(_mod(ra * rb, hi - shift), rank + 1, f"pp_{tag}")), shift))
    while len(terms) > 1:
        terms.sort(key=lambda t: t[1])
        nxt = []
        for (v1, s1), (v2, s2) in zip(terms[0::2], terms[1::2]):
            def add(x, y, s1=s1, s2=s2):
                return _mod(x.shift_left(s1 - s2 if s1 > s2 else 0)
                            + y.shift_left(s2 - s1 if s2 > s1 else 0), hi - min(s1, s2))
            nxt.append((p.op(add, v1, v2, name=f"sum_{tag}"), min(s1, s2)))
        if len(terms) % 2:
            nxt.append(terms[-1])
        terms = nxt
    total, shift = terms[0]
    assert shift == 0
    return p.op(lambda v: round_to(v.as_signed() if sgn else v, frac_bits, fmt, rounding), total,
                name=f"r_{tag}")


def _clamp_ranks(p, sv, lo, hi, fmt, *, low=True, high=True, keep=None, into=None, name):
    """:func:`clamp` in two ranks: the comparators, then the selection (and
    0 unless ``keep``). Without comparator and ``keep`` it is wiring only."""
    value = sv.value
    shape = value.shape()
    v_min = -(1 << (shape.width - 1)) if shape.signed else 0
    v_max = (1 << (shape.width - 1)) - 1 if shape.signed else (1 << shape.width) - 1
    gt = p.op(lambda v: v > hi, sv, name=f"{name}_gt") if high and hi < v_max else None
    lt = p.op(lambda v: v < lo, sv, name=f"{name}_lt") if low and lo > v_min else None
    if keep is not None and isinstance(keep.value, Const) and keep.value.value == 1:
        keep = None
    if gt is None and lt is None and keep is None and into is None:
        return p.op(lambda v: fit(v, fmt), sv, name=name, register=False)
    const_shape = signed(fmt.width) if fmt.signed else unsigned(fmt.width)
    args = [sv] + [s for s in (gt, lt, keep) if s is not None]

    def select(v, *flags):
        flags = list(flags)
        result = fit(v, fmt)
        if gt is not None:
            result = Mux(flags.pop(0), Const(hi, const_shape), result)
        if lt is not None:
            result = Mux(flags.pop(0), Const(lo, const_shape), result)
        if keep is not None:
            result = Mux(flags.pop(0), result, Const(0, const_shape))
        return fit(result, fmt)
    out = p.op(select, *args, name=name, register=False)
    return p.reg(out, into=into)


def _timed_coefficients(b, p, rom, ports, plan, first_use):
    """The ROM fields as staged values. A stored field is read where it is
    first used: one synchronous read port per rank of first use, addressed by
    ``i_material`` delayed to the rank before (a few bits carried instead of
    the wide coefficients). Returns the values and ``{rank: read bits}``."""
    signs, widths = rom.field_signs(), rom.field_widths()
    out, extra = {}, {}
    for name, code in plan.constants.items():
        out[name] = _Staged(Const(code, signed(widths[name]) if signs[name] else widths[name]), None, name)
    if not plan.stored:
        return out, extra
    slices, words = rom.pack(plan.stored)
    width = sum(w for _, w in slices.values())
    mem = None
    if b.m is not None:
        b.m.submodules.rom = mem = Memory(shape=width, depth=len(words), init=words)
    groups = {}
    for name in plan.stored:
        groups.setdefault(max(1, first_use.get(name, 1)), []).append(name)
    material = _Staged(ports.i_material, 0, "material")
    for rank, names in sorted(groups.items()):
        addr = p.at(material, rank - 1)
        if mem is None:
            data = Signal(width)
        else:
            port = mem.read_port(domain="sync")
            b.m.d.comb += [port.addr.eq(addr), port.en.eq(b.ce)]
            data = port.data
        for name in names:
            lsb, w = slices[name]
            bits = data[lsb:lsb + w]
            out[name] = _Staged(bits.as_signed() if signs[name] else bits, rank, name)
        extra[rank] = sum(slices[n][1] for n in names)
    return out, extra


def _build_timed(b, cfg, rom, ports, plan, record=None):
    """The timing-driven datapath (``docs/pipeline.md``); returns the output
    rank's valid bit. With :data:`LATE_ROM`, a first run only records (every
    field read at rank ``in``, ``record`` filled with the rank where each ROM
    field is first used) and the second reads each field there."""
    first_use = {}
    if LATE_ROM and record is None:
        _build_timed(_Builder(None, Signal()), cfg, rom, ports, plan, record=first_use)
    p = _Pipe(b)
    # Rank "in": the saturated input code; the ROM word (or its fields where they are used).
    xs = p.reg(_Staged(clamp(ports.i_x, 0, cfg.x_sat.one, cfg.x_sat), 0, "xs"))
    coef, rom_bits = _timed_coefficients(b, p, rom, ports, plan, first_use)
    if record is not None:
        p.uses = record
        p.watch = {id(v): n for n, v in coef.items()}
    cutoff = coef.get("cutoff")
    if cutoff is None or (isinstance(cutoff.value, Const) and cutoff.value.value == 0):
        keep = _Staged(Const(1, 1), None, "keep")
    else:
        keep = p.op(lambda x, c: x >= c, xs, cutoff, name="keep")
    body = {"direct": _direct_timed, "horner": _horner_timed, "shifted": _horner_timed,
            "exact": _exact_timed}[cfg.structure]
    y = body(p, cfg, xs, keep, coef, plan)
    final = _clamp_ranks(p, y, 0, cfg.out.max_code, cfg.out, keep=keep, into=ports.o_y, name="y")
    last = final.rank
    valid = ports.i_valid
    for r in range(1, last + 1):
        stage = "in" if r == 1 else "out" if r == last else f"t{r}"
        reg = Signal(name=f"{stage}_valid")
        if b.m is not None:
            with b.m.If(b.ce):
                b.m.d.sync += reg.eq(valid)
        valid = reg
        extra = (("rom", rom_bits[r]),) if r in rom_bits else ()
        b.stages.append(RegisterStage(stage, (("valid", 1),) + tuple(p.holds.get(r, ())) + extra))
    return valid


def _output_timed(p, cfg, total, plan):
    """Clamp to [0, 1] (comparators, then selection), round to the output; the
    saturation and the cutoff are the last two ranks (:func:`_build_timed`)."""
    sf = cfg.sum_format.frac_bits
    clamped = _clamp_ranks(p, total, 0, 1 << sf, cfg.clamped_format, low="clamp_low" not in plan.idle,
                           high="clamp_high" not in plan.idle, name="clamped")
    return p.op(lambda v: round_to(v, sf, Format(False, 1, cfg.out.frac_bits), cfg.out_rounding), clamped,
                name="y_round")


def _direct_timed(p, cfg, xs, keep, coef, plan):
    raw = cfg.raw_bits()
    xf, x2f = cfg.x.frac_bits, cfg.x2.frac_bits
    modular = _modular(plan)
    total_fmt = cfg.clamped_format if modular else cfg.sum_format
    fmt_x2, fmt_x3 = cfg.x2_format, cfg.x3_format
    fmt_pa, fmt_pb, fmt_pc = (cfg.product_format(n) for n in "abc")
    if modular:
        fmt_pa, fmt_pb, fmt_pc = (_wrap_format(f) for f in (fmt_pa, fmt_pb, fmt_pc))
    x2 = _pmul(p, "x*x", xs, xs, raw["x*x"], 2 * xf, fmt_x2, cfg.x2.rounding)
    x3 = _pmul(p, "x2*x", x2, xs, raw["x2*x"], x2f + xf, fmt_x3, cfg.x3.rounding)
    pb = _pmul(p, "b*x2", coef["b"], x2, raw["b*x2"], cfg.b.frac_bits + x2f, fmt_pb, cfg.pb.rounding)
    pc = _pmul(p, "c*x", coef["c"], xs, raw["c*x"], cfg.c.frac_bits + xf, fmt_pc, cfg.pc.rounding)
    s_bc = p.op(lambda u, v: fit(align(u, fmt_pb.frac_bits, total_fmt) + align(v, fmt_pc.frac_bits, total_fmt),
                                 total_fmt), pb, pc, name="s_bc")
    pa = _pmul(p, "a*x3", coef["a"], x3, raw["a*x3"], cfg.a.frac_bits + fmt_x3.frac_bits, fmt_pa,
               cfg.pa.rounding)
    total = p.op(lambda u, v: fit(align(u, fmt_pa.frac_bits, total_fmt) + v, total_fmt), pa, s_bc, name="total")
    return _output_timed(p, cfg, total, plan)


def _horner_timed(p, cfg, xs, keep, coef, plan):
    raw = cfg.raw_bits()
    f = cfg.horner_formats()
    tf = cfg.x.frac_bits
    modular = _modular(plan)
    if cfg.structure == "shifted":
        tname = "z"
        one = cfg.x_sat.one
        d = p.op(lambda x: fit(Const(one, cfg.x_sat.width) - x, cfg.x_sat), xs, name="d")
        shift = coef["shift"]
        if isinstance(shift.value, Const):
            shifted = p.op(lambda v: v.shift_left(shift.value.value), d, name="shifted", register=False)
        else:
            shifted = p.op(lambda v, s: v << s, d, shift, name="shifted")
        if "clamp_z" not in plan.idle:
            t = _clamp_ranks(p, shifted, 0, one, cfg.z_format, name="z")
            if t.rank == shifted.rank:      # no comparator: wiring
                t = p.reg(t)
        else:
            t = p.op(lambda v: fit(v, cfg.z_format), shifted, name="z", register=False)
    else:
        tname, t = "x", xs
    pa = _pmul(p, f"a*{tname}", coef["a"], t, raw[f"a*{tname}"], cfg.a.frac_bits + tf, f["pa"], cfg.pa.rounding)
    ua = p.op(lambda u, v: fit(align(u, f["pa"].frac_bits, f["ua"]) + align(v, cfg.b.frac_bits, f["ua"]), f["ua"]),
              pa, coef["b"], name="ua")
    pb = _pmul(p, f"ua*{tname}", ua, t, raw[f"ua*{tname}"], f["ua"].frac_bits + tf, f["pb"], cfg.pb.rounding)
    ub = p.op(lambda u, v: fit(align(u, f["pb"].frac_bits, f["ub"]) + align(v, cfg.c.frac_bits, f["ub"]), f["ub"]),
              pb, coef["c"], name="ub")
    fmt_pc = _wrap_format(f["pc"]) if modular else f["pc"]
    pc = _pmul(p, f"ub*{tname}", ub, t, raw[f"ub*{tname}"], f["ub"].frac_bits + tf, fmt_pc, cfg.pc.rounding)
    total_fmt = cfg.clamped_format if modular else f["sum"]
    if cfg.structure == "shifted":
        total = p.op(lambda v: fit(align(v, fmt_pc.frac_bits, total_fmt)
                                   + Const(1 << fmt_pc.frac_bits, fmt_pc.frac_bits + 1), total_fmt),
                     pc, name="total")
    else:
        total = p.op(lambda v: fit(v, total_fmt), pc, name="total", register=False)
    return _output_timed(p, cfg, total, plan)


def _exact_timed(p, cfg, xs, keep, coef, plan):
    xf, of = cfg.x.frac_bits, cfg.out.frac_bits
    fmt_y = Format(False, 1, of)
    if plan.square != "zero":
        y_sq = _pmul(p, "x*x", xs, xs, cfg.raw_bits()["x*x"], 2 * xf, fmt_y, cfg.out_rounding)
    if plan.square != "one":
        y_lin = p.op(lambda x: round_to(x, xf, fmt_y, cfg.out_rounding), xs, name="y_lin")
    if plan.square == "var":
        return p.op(lambda s, u, v: Mux(s, u, v), coef["square"], y_sq, y_lin, name="y")
    return y_sq if plan.square == "one" else y_lin
