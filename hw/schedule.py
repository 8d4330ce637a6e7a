"""Where the registers go: the two schedules of the unit's datapath.

The datapath (``hw/datapath.py``) is written once, against the primitives of
a :class:`Schedule`: :meth:`~Schedule.op` (logic with one carry chain: an
adder, a rounding, a comparator), :meth:`~Schedule.wire` (wiring only),
:meth:`~Schedule.mul` (a product rounded to a format), :meth:`~Schedule.clamp`
and :meth:`~Schedule.reg`. A schedule decides which of them end on a register
rank (``docs/pipeline.md``):

* :class:`Levels` (``multiplier_stages`` k = 0 .. 3): ``k`` ranks after each
  multiplier, everything else combinational;
* :class:`Timed` (k = 4): every multiplier split into DSP-sized limb products
  registered at the DSP, their sum one adder per rank, and every carry chain
  in a rank of its own.

Every value carries the rank it is valid at. An operation on values of
different ranks reads the earlier ones through delay registers (made once per
value and rank), so the ranks line up by construction, whatever the schedule.
Rank 1 is the input register (``in``); the rank of the value written into
``o_y`` is the last (``out``); the latency is that rank.
"""

from dataclasses import dataclass

from amaranth.hdl import Cat, Const, Mux, Signal, Value, signed, unsigned
from amaranth.lib.memory import Memory

from ..model import structures
from ..model.errors import ConfigError
from ..model.fixedpoint import Rounding
from ..tools.targets import parse_target, vendor_dsp
from .arith import fit, round_to, round_window

__all__ = ["Multiplier", "RegisterStage", "Staged", "Schedule", "Levels",
           "Timed", "dsp_shape", "schedule_for", "register_name", "enable_copy_name", "is_enable_copy", "csd_digits"]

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


def register_name(stage, hold):
    """The Verilog name of the register of rank ``stage`` that holds ``hold``
    (a name of :attr:`RegisterStage.holds`): how a formal harness finds it.
    The output rank's value registers are the ``o_y``/``o_user`` ports."""
    return f"{stage}_{hold}"


def enable_copy_name(owner=None):
    """The hold name of a rank's copy of the output's valid register (its
    clock enable's source): ``ce_valid``, or ``ce_valid_<owner>`` for the
    enable of an instance's own (:meth:`Schedule.ce_at`)."""
    return "ce_valid" if owner is None else f"ce_valid_{owner}"


def is_enable_copy(hold):
    """Whether the hold name ``hold`` is a copy of :func:`enable_copy_name`."""
    return hold == "ce_valid" or hold.startswith("ce_valid_")


@dataclass(frozen=True)
class RegisterStage:
    """One rank of pipeline registers: its name and the width of what it holds
    (``valid`` included; ``rom`` is the ROM read port's data register);
    ``inside``: the registers of this rank inside vendor primitives, as
    ``(instance.register, width)`` with the register names of their
    simulation models (not fabric flip-flops, so not in :attr:`bits`)."""

    name: str
    holds: tuple  # ((value name, width), ...)
    inside: tuple = ()

    @property
    def bits(self):
        return sum(w for _, w in self.holds)


class Staged:
    """A value and the rank it is valid at (``None``: a constant, valid everywhere)."""

    __slots__ = ("value", "rank", "name")

    def __init__(self, value, rank, name):
        self.value, self.rank, self.name = value, rank, name


def _mod(value, n):
    """The low ``n`` bits of ``value`` (sign- or zero-extended when shorter), unsigned."""
    value = Value.cast(value)
    if len(value) >= n:
        return value[:n]
    ext = value[-1] if value.shape().signed else Const(0, 1)
    return Cat(value, ext.replicate(n - len(value)))


def _limbs(value, limb, signed_limb):
    """``(limb, shift)`` pairs with ``value == sum(limb << shift)``: unsigned
    ``limb``-bit limbs and a top limb of the value's signedness (up to
    ``signed_limb`` bits when signed). A constant is one limb."""
    if isinstance(value, Const):
        return [(value, 0)]
    width, sgn = len(value), value.shape().signed
    out, lo = [], 0
    while width - lo > (signed_limb if sgn else limb):
        out.append((value[lo:lo + limb], lo))
        lo += limb
    top = value[lo:width]
    out.append((top.as_signed() if sgn else top, lo))
    return out


def _add_carry(x, y, c):
    """``x + y + c`` (``x``, ``y`` of one width ``w``, ``c`` one bit) in ``w + 1``
    bits, as one adder: ``(2x + c) + (2y + c) = 2 (x + y + c)``, so that the
    carry-in rides in the adder's lowest bit instead of a second carry chain."""
    return (Cat(c, x) + Cat(c, y))[1:len(x) + 2]


def _window_top(width, signed_, frac_bits, fmt, rounding):
    """The first bit above the bits of a ``width``-bit product that :func:`round_window` keeps."""
    probe = Signal(signed(width) if signed_ else width)
    window, wf = round_window(probe, frac_bits, fmt, rounding)
    return frac_bits - wf + len(window)


class Schedule:
    """The register ranks of one datapath, built into (or, with ``m=None``,
    only recorded in) a module.

    Parameters
    ----------
    m : Module or None
        Where the circuit goes; ``None`` records the ranks and multipliers only
        (the same calls, so the record is the circuit's).
    structure : str
        The datapath's structure (names the ranks).

    Every rank has a clock enable of its own (:meth:`ce_at`), all equal: each
    is made from the rank's own copy of the output's valid register
    (:meth:`stages`, :meth:`drive_enables`), so that no one net fans out to
    every register of the unit. A vendor primitive with
    :attr:`~cubispec.tools.targets.base.VendorDsp.own_enables` gets an
    enable of its own the same way, from a copy of its own.
    """

    def __init__(self, m, structure):
        self.m, self.structure = m, structure
        self.enables = {}      # (rank, owner) -> a clock enable; owner None: the rank's own
        self.copies = {}       # (rank, owner) -> its copy of the output's valid register
        self.holds = {}        # rank -> [(name, width), ...]
        self.delays = {}       # (id(staged), rank) -> (staged, delayed Value)
        self.inside = {}       # rank -> [(instance.register, width), ...] inside primitives
        self.multipliers = []

    # -- what differs between the schedules ---------------------------------
    def reg_prefix(self, rank):
        """The prefix of the names of the registers of ``rank``."""
        raise NotImplementedError

    def stage_name(self, rank, last):
        """The name of ``rank`` (of ``last`` ranks) in :class:`RegisterStage`."""
        raise NotImplementedError

    def op(self, fn, *svs, name):
        """``fn`` of the values: logic with (at most) one carry chain."""
        raise NotImplementedError

    def add(self, fn, *svs, fmt, name):
        """``fit(x + y, fmt)`` with ``(x, y) = fn(*values)``, two codes
        already aligned to ``fmt``: a structure's own sum, which a schedule
        may split where its carry chain is too long for one rank."""
        def total(*vs):
            x, y = fn(*vs)
            return fit(x + y, fmt)
        return self.op(total, *svs, name=name)

    def mul(self, name, left, right, width, frac_bits, fmt, rounding, beside=None):
        """``round_to(left * right, frac_bits, fmt, rounding)``; ``width`` is
        the product's width by the configuration (checked). ``beside``: a
        value the product is computed no earlier than (so that a narrow
        operand waits in the delay registers, not the wide product)."""
        raise NotImplementedError

    def cut(self, sv):
        """A rank boundary after ``sv`` where the schedule wants one (timed: a
        value that would otherwise end in wiring)."""
        return sv

    #: Whether :meth:`table` reads synchronously (a register rank after the
    #: address, which block RAM absorbs) instead of combinationally.
    sync_tables = False
    #: Bits of one block RAM of the target (0: none; :meth:`table`).
    bram_bits = 0

    def table(self, name, addr, words, width):
        """The word of ``words`` (Python ints of ``width`` bits) at the
        staged address ``addr`` (``None``: one word, a constant): a ROM read
        combinationally (:class:`Levels`) or into a register of the next
        rank (:class:`Timed`, then one more register, off the block RAM); its
        bits are counted in :attr:`table_bits`."""
        self.table_bits = getattr(self, "table_bits", 0) + len(words) * width
        if addr is None:
            if len(words) != 1:
                raise AssertionError(f"{name}: {len(words)} words need an address")
            return Staged(Const(words[0], width), None, name)
        rank = addr.rank if addr.rank is not None else 1
        if self.sync_tables:
            rank += 1
            self.holds.setdefault(rank, []).append((name, width))
        if self.m is None:
            sv = Staged(Signal(width, name=name), rank, name)
            return self.reg(sv, name=f"{name}_q") if self.sync_tables else sv
        small = self.sync_tables and len(words) * width * 2 < self.bram_bits
        # Every address reads a defined word: a material index past the last
        # (a bubble's, or an unreachable state's in the formal induction)
        # reads zero, not the undefined value of a read past the end.
        address = self.at(addr, addr.rank)
        words = list(words) + [0] * ((1 << len(address)) - len(words))
        # A combinational read is LUTs anyway; a registered one goes to block
        # RAM unless the table fills less than half of one (then LUTs: faster,
        # and no block spent on it).
        mem = Memory(shape=width, depth=len(words), init=words, attrs={"rom_style": "logic"} if small else None)
        self.m.submodules[name] = mem
        if self.sync_tables:
            port = mem.read_port(domain="sync")
            self.m.d.comb += [port.addr.eq(address), port.en.eq(self.ce_at(rank))]
            data = Signal(width, name=register_name(self.reg_prefix(rank), name))
        else:
            port = mem.read_port(domain="comb")
            self.m.d.comb += port.addr.eq(address)
            data = Signal(width, name=name)
        self.m.d.comb += data.eq(port.data)
        if self.sync_tables:
            # Block RAM's clock-to-output is slow: a fabric register after the
            # read keeps it off the multipliers' path (one rank more).
            return self.reg(Staged(data, rank, name), name=f"{name}_q")
        return Staged(data, rank, name)

    def enter(self, value, fn, name):
        """The input ``value`` (a port) and ``fn`` of it, at rank ``in``: the
        register holds ``value`` and ``fn`` follows it (timed: ``fn`` is
        registered, so that only registers feed what comes next)."""
        raw = self.reg(Staged(value, 0, "x"))
        return self.wire(fn, raw, name=name)

    # -- shared -------------------------------------------------------------
    def ce_at(self, rank, owner=None):
        """The clock enable of the registers of ``rank``; with ``owner`` (an
        instance's name), one of that instance's own, equal to the rank's,
        from a copy of the output's valid register of its own."""
        key = (rank, owner)
        if key not in self.enables:
            self.enables[key] = Signal(name=f"ce_rank{rank}" + ("" if owner is None else f"_{owner}"))
        return self.enables[key]

    def drive_enables(self, o_valid, o_ready, rst):
        """Every clock enable, ``~o_valid | o_ready`` (the handshake's one
        rule), with ``o_valid`` = the enable's copy of the output valid
        register, low during ``rst`` (an instance's own enable: the copy
        alone); the output rank uses the register itself."""
        for (rank, owner), ce in self.enables.items():
            copy = self.copies.get((rank, owner))
            if copy is None:
                valid = o_valid
            elif owner is None:
                valid = copy & ~rst
            else:
                # An instance's own enable leaves rst out: rst clears every copy
                # and valid bit, so it differs only in reset, where the registers
                # it enables hold nothing that is read. With rst in, abc shares
                # one LUT of rst | o_ready among all of them, and that LUT's
                # fan-out was Nexus' critical path (generic: rst, 0.26 ns to it,
                # 1.48 ns on).
                valid = copy
            self.m.d.comb += ce.eq(~valid | o_ready)

    def reg(self, sv, name=None, into=None, keep=False, owner=None):
        """``sv`` registered: valid one rank later (a constant stays as it is);
        ``keep``: synthesis must not merge it with an equal register;
        ``owner``: it loads under that owner's own enable (:meth:`ce_at`)."""
        name = name or sv.name
        if isinstance(sv.value, Const):
            return Staged(sv.value, None, name)
        rank = sv.rank + 1
        names = {n for n, _ in self.holds.setdefault(rank, [])}
        hold, i = name, 1
        while hold in names:
            i += 1
            hold = f"{name}_{i}"
        sig = into if into is not None else Signal(sv.value.shape(), name=register_name(self.reg_prefix(rank), hold),
                                                   reset_less=True, attrs={"keep": 1} if keep else {})
        ce = self.ce_at(rank, owner)     # recorded with m or without: the record is the circuit's
        if self.m is not None:
            with self.m.If(ce):
                self.m.d.sync += sig.eq(sv.value)
        self.holds[rank].append((hold, len(sig)))
        return Staged(sig, rank, name)

    def at(self, sv, rank):
        """The value of ``sv`` as seen at ``rank`` (delayed as needed)."""
        if sv.rank is None or sv.rank == rank:
            return sv.value
        if sv.rank > rank:
            raise AssertionError(f"{sv.name} is valid at rank {sv.rank}, read at {rank}")
        key = (id(sv), rank)
        if key not in self.delays:
            prev = Staged(self.at(sv, rank - 1), rank - 1, sv.name)
            self.delays[key] = (sv, self.reg(prev).value)
        return self.delays[key][1]

    def _rank(self, svs):
        return max((v.rank for v in svs if v.rank is not None), default=1)

    def _named(self, value, name):
        """``value``, as the schedule names combinational values (timed: not at all)."""
        return value

    def wire(self, fn, *svs, name):
        """``fn`` of the values at the latest of their ranks, combinationally."""
        rank = self._rank(svs)
        value = Value.cast(fn(*[self.at(v, rank) for v in svs]))
        return Staged(self._named(value, name), rank, name)

    def product(self, name, left, right, width, beside=None):
        """``left * right`` at the latest of their ranks (and no earlier than
        ``beside``), recorded as a :class:`Multiplier` and checked against the
        configuration's ``width``: ``(rank, lv, rv, product)``."""
        rank = self._rank((left, right) + ((beside,) if beside is not None else ()))
        lv, rv = self.at(left, rank), self.at(right, rank)
        product = lv * rv
        if len(product) != width:
            raise AssertionError(f"{name}: product of {len(product)} bits, config says {width}")
        self.multipliers.append(Multiplier(
            name, (len(lv), len(rv)), (lv.shape().signed, rv.shape().signed), width,
            isinstance(lv, Const) or isinstance(rv, Const)))
        return rank, lv, rv, product

    def clamp(self, sv, lo, hi, fmt, *, low=True, high=True, keep=None, into=None, name):
        """``sv`` clamped to ``[lo, hi]`` in ``fmt`` (each side only where
        asked and reachable), and 0 unless ``keep``; registered into ``into``
        when given. The comparators are :meth:`op`, the selection wiring."""
        shape = sv.value.shape()
        v_min = -(1 << (shape.width - 1)) if shape.signed else 0
        v_max = (1 << (shape.width - 1)) - 1 if shape.signed else (1 << shape.width) - 1
        gt = self.op(lambda v: v > hi, sv, name=f"{name}_gt") if high and hi < v_max else None
        lt = self.op(lambda v: v < lo, sv, name=f"{name}_lt") if low and lo > v_min else None
        if keep is not None and isinstance(keep.value, Const) and keep.value.value == 1:
            keep = None
        if gt is None and lt is None and keep is None and into is None:
            return self.wire(lambda v: fit(v, fmt), sv, name=name)
        const_shape = signed(fmt.width) if fmt.signed else unsigned(fmt.width)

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
        out = self.wire(select, *[s for s in (sv, gt, lt, keep) if s is not None], name=name)
        return self._settle(out, into)

    def _settle(self, sv, into):
        """The end of a clamp: into its register when it has one."""
        return self.reg(sv, into=into) if into is not None else sv

    def stages(self, valid, last, extra, user=None):
        """The valid bit of every rank up to ``last`` (``valid`` enters rank 1)
        and the :class:`RegisterStage` records; ``extra``: ``{rank: ((name,
        width), ...)}`` of registers made elsewhere; ``user``: sideband bits
        that ride with the valid bit through every rank (or ``None``).
        Every rank but the last also holds ``ce_valid``, its copy of the last
        rank's valid bit, and ``ce_valid_<owner>`` for each enable of an
        owner's own (:meth:`ce_at`, :meth:`drive_enables`).
        Returns the last valid bit, the last user bits and the records."""
        regs, users = [], []
        for r in range(1, last + 1):
            stage = self.stage_name(r, last)
            regs.append(Signal(name=register_name(stage, "valid")))
            # The sideband needs no reset: the valid bit beside it is cleared.
            users.append(None if user is None else
                         Signal(len(user), name=register_name(stage, "user"), reset_less=True))
        copies = {}     # rank -> [(hold, copy, the enable it feeds)]
        for r in range(1, last):
            for owner in [None, *(o for rr, o in self.enables if rr == r and o is not None)]:
                hold = enable_copy_name(owner)
                self.copies[r, owner] = Signal(name=register_name(self.stage_name(r, last), hold), attrs={"keep": 1})
                copies.setdefault(r, []).append((hold, self.copies[r, owner], self.ce_at(r, owner)))
        records, ins = [], [valid] + regs[:-1]
        for r in range(1, last + 1):
            holds = [("valid", 1)] + ([("user", len(user))] if user is not None else [])
            holds += [(hold, 1) for hold, _, _ in copies.get(r, ())]
            if self.m is not None:
                with self.m.If(self.ce_at(r)):
                    self.m.d.sync += regs[r - 1].eq(ins[r - 1])
                    if user is not None:
                        self.m.d.sync += users[r - 1].eq(user if r == 1 else users[r - 2])
                for _, copy, ce in copies.get(r, ()):
                    # Each copy loads under the enable it feeds: no two copies
                    # are alike, so synthesis cannot merge them (Yosys' opt_merge
                    # merges equal flip-flops whatever their keep attribute).
                    with self.m.If(ce):
                        self.m.d.sync += copy.eq(ins[last - 1])
            records.append(RegisterStage(self.stage_name(r, last), tuple(holds) + tuple(self.holds.get(r, ()))
                                         + tuple(extra.get(r, ())), tuple(self.inside.get(r, ()))))
        return regs[-1], users[-1], records


class Levels(Schedule):
    """``k`` register ranks after each multiplier level, the rest
    combinational: ``2 + k * levels`` ranks in all."""

    def __init__(self, m, structure, k):
        super().__init__(m, structure)
        self.k = k

    def _level(self, rank):
        """``(level name, index)`` of a rank between ``in`` and ``out``."""
        j = rank - 2
        # The structure names its multiplier levels (``sq1 .. sqk``, ``mul1`` ...).
        return structures.get(self.structure).level_names[j // self.k], j % self.k + 1

    def reg_prefix(self, rank):
        if rank == 1:
            return "in"
        if self.k == 0:         # no level ranks: only the output register follows "in"
            return "out"
        level, i = self._level(rank)
        return f"{level}{i}"

    def stage_name(self, rank, last):
        return "in" if rank == 1 else "out" if rank == last else self.reg_prefix(rank)

    def _named(self, value, name):
        # A named signal: every later use refers to its nets (Amaranth would
        # re-lower a re-used expression), and the Verilog names it.
        if self.m is None or isinstance(value, Const):
            return value
        sig = Signal(value.shape(), name=name)
        self.m.d.comb += sig.eq(value)
        return sig

    def op(self, fn, *svs, name):
        return self.wire(fn, *svs, name=name)

    def mul(self, name, left, right, width, frac_bits, fmt, rounding, beside=None):
        rank, _, _, product = self.product(name, left, right, width, beside)
        tag = name.replace("*", "_")
        # Only the bits the rounding uses cross the registers.
        window, wf = round_window(self._named(product, f"p_{tag}"), frac_bits, fmt, rounding)
        sv = Staged(window, rank, f"p_{tag}")
        for _ in range(self.k):
            sv = self.reg(sv)
        return self.wire(lambda v: round_to(v, wf, fmt, rounding), sv, name=f"r_{tag}")


class Timed(Schedule):
    """Timing-driven ranks: limb-split DSP products, one carry chain per rank.

    Every partial product fits one DSP block of the unit's target
    (``shape``, a :class:`~cubispec.tools.targets.base.DspShape`). ``dsp``:
    ``"inferred"`` registers each DSP's operands in fabric flip-flops beside
    a ``*``, with limbs of :attr:`~cubispec.tools.targets.base.DspShape.limb_bits`
    unsigned (17 for an 18 x 18 signed block) and a signed top limb of
    :attr:`~cubispec.tools.targets.base.DspShape.signed_limb_bits`; a
    family's name makes each limb product that family's primitive whose
    input registers hold them, and whose product register, where it has one
    (:attr:`~cubispec.tools.targets.base.VendorDsp.output_register`), is the
    term's ``pp_*`` register
    (:meth:`~cubispec.tools.targets.base.VendorDsp.product`; the vendor
    primitive when ``primitive``, else its Amaranth behaviour), with its
    limbs, unsigned or signed alike
    (:attr:`~cubispec.tools.targets.base.VendorDsp.limb_bits`; the
    primitive's signedness inputs say which): fewer limb products where an
    operand has that many bits per limb, and so sometimes a shorter adder
    tree. A ``dsp`` no family provides is a :class:`ValueError`.
    """

    def __init__(self, m, structure, shape, dsp="inferred", primitive=False, bram_bits=0):
        super().__init__(m, structure)
        self.bram_bits = bram_bits
        self.dsp, self.primitive = dsp, primitive
        self.vendor = vendor_dsp(dsp)
        if self.vendor is None:
            self.sides = (shape.side_limbs(0), shape.side_limbs(1))
        else:
            self.sides = ((self.vendor.limb_bits,) * 2,) * 2
        self.carry = shape.carry_bits
        self.dsp_count = 0

    sync_tables = True

    def reg_prefix(self, rank):
        return "in" if rank == 1 else f"t{rank}"

    def stage_name(self, rank, last):
        return "out" if rank == last else self.reg_prefix(rank)

    def op(self, fn, *svs, name):
        return self.reg(self.wire(fn, *svs, name=name))

    def cut(self, sv):
        return self.reg(sv)

    def enter(self, value, fn, name):
        # With own enables, so has the input register: Yosys folds fn (the
        # clamp of x) into its flip-flops' synchronous clear, which it gates
        # with the enable, so there the enable is a LUT level deeper than
        # anywhere (Nexus generic: o_ready, two LUTs of rank 1's enable, the
        # clear's LUT, 3.95 ns; with its own enable, 3.71, the block's).
        own = self.vendor is not None and self.vendor.own_enables
        return self.reg(Staged(Value.cast(fn(value)), 0, name), owner=f"in_{name}" if own else None)

    def _settle(self, sv, into):
        return self.reg(sv, into=into)

    def mul(self, name, left, right, width, frac_bits, fmt, rounding, beside=None):
        # The limb products (one DSP each) registered at the multiplier
        # outputs, summed pairwise (one adder per rank), then the rounding in
        # its own rank. Sums keep only the bits below the top of the rounding
        # window. A constant operand (a one-material scene's coefficient)
        # builds no DSP: its product is the sum of the other operand shifted
        # by the constant's signed digits, in the same adder tree, one adder
        # per rank (synthesis would otherwise chain those adders in one rank).
        rank, lv, rv, product = self.product(name, left, right, width, beside)
        sgn = product.shape().signed
        hi = _window_top(width, sgn, frac_bits, fmt, rounding)
        tag = name.replace("*", "_")
        if isinstance(lv, Const) and not isinstance(rv, Const):
            lv, rv = rv, lv
        side_a, side_b = self.sides
        if side_a != side_b and not isinstance(rv, Const):
            # An asymmetric block: the orientation with fewer limb products.
            if len(_limbs(rv, *side_a)) * len(_limbs(lv, *side_b)) < \
                    len(_limbs(lv, *side_a)) * len(_limbs(rv, *side_b)):
                lv, rv = rv, lv
        terms = []      # (Staged, shift, negated)
        for la, sa in _limbs(lv, *side_a):
            if isinstance(rv, Const) and not isinstance(la, Const) and rv.value != 0:
                ra = self.reg(Staged(la, rank, f"op_{tag}"))
                for digit, at in csd_digits(rv.value):
                    shift = sa + at
                    if shift < hi:
                        terms.append((self.wire(lambda v, n=hi - shift: _mod(v, n), ra, name=f"pp_{tag}"),
                                      shift, digit < 0))
                continue
            for lb, sb in _limbs(rv, *side_b):
                shift = sa + sb
                if shift >= hi:
                    continue
                if self.vendor is not None and not isinstance(la, Const) and not isinstance(lb, Const):
                    self.dsp_count += 1
                    inst = f"dsp{self.dsp_count}_{tag}"
                    out = self.vendor.output_register
                    if self.vendor.own_enables:
                        # One enable of its own for the operand and the product
                        # registers alike: every enable of the unit is equal, and
                        # each more is one more load on o_ready.
                        ce = ce_out = self.ce_at(rank + 1, inst)
                    else:
                        ce, ce_out = self.ce_at(rank + 1), self.ce_at(rank + 2)
                    prod = self.vendor.product(self.m, la, lb, ce, inst, self.primitive,
                                               ce_out=None if out is None else ce_out)
                    self.inside.setdefault(rank + 1, []).extend((f"{inst}.{r}", self.vendor.operand_bits)
                                                                for r in self.vendor.input_registers)
                    if out is not None:
                        # The primitive's product register is this term's pp_* register.
                        self.inside.setdefault(rank + 2, []).append((f"{inst}.{out}", self.vendor.product_bits))
                        terms.append((Staged(_mod(prod, hi - shift), rank + 2, f"pp_{tag}"), shift, False))
                        continue
                else:
                    # Each DSP reads its own copy of its operand limbs, registered
                    # next to it, so that no operand register fans out across the
                    # DSP column. Yosys (0.71) merges equal flip-flops whatever
                    # their keep attribute, so in the netlist the copies of one
                    # limb are one register again (docs/pipeline.md).
                    ra, rb = (op if isinstance(op, Const) else
                              self.reg(Staged(op, rank, f"op_{tag}"), keep=True).value for op in (la, lb))
                    prod = ra * rb
                terms.append((self.reg(Staged(_mod(prod, hi - shift), rank + 1, f"pp_{tag}")), shift, False))
        if not terms:       # a product whose every term lies above the window: its kept bits are 0
            terms.append((Staged(Const(0, hi), None, f"pp_{tag}"), 0, False))
        while len(terms) > 1:
            terms.sort(key=lambda t: (t[1], t[2]))
            nxt = []
            for (v1, s1, n1), (v2, s2, n2) in zip(terms[0::2], terms[1::2]):
                # -a - b is -(a + b): the sign goes on, an adder (or subtracter) per pair
                def ops(x, y, s1=s1, s2=s2, swap=n1 and not n2):
                    x, y = x.shift_left(s1 - s2 if s1 > s2 else 0), y.shift_left(s2 - s1 if s2 > s1 else 0)
                    return (y, x) if swap else (x, y)
                n, sub = hi - min(s1, s2), n1 != n2
                if self.carry is not None and n > self.carry:
                    def split(x, y, ops=ops, sub=sub, n=n):
                        x, y = ops(x, y)
                        return (x, ~_mod(y, n), Const(1, 1)) if sub else (x, y, Const(0, 1))
                    total = self.add_split(split, v1, v2, n=n, name=f"sum_{tag}")
                else:
                    def add(x, y, ops=ops, sub=sub, n=n):
                        x, y = ops(x, y)
                        return _mod(x - y if sub else x + y, n)
                    total = self.op(add, v1, v2, name=f"sum_{tag}")
                nxt.append((total, min(s1, s2), n1 and n2))
            if len(terms) % 2:
                nxt.append(terms[-1])
            terms = nxt
        (total, shift, negated), = terms
        if negated:
            n = hi - shift
            if self.carry is not None and n > self.carry:
                total = self.add_split(lambda v: (Const(0, n), ~_mod(v, n), Const(1, 1)), total, n=n,
                                       name=f"neg_{tag}")
            else:
                total = self.op(lambda v: _mod(-v, n), total, name=f"neg_{tag}")
        if shift:           # a constant's lowest digit above bit 0: the low bits are zeros
            total = self.wire(lambda v: Cat(Const(0, shift), v)[:hi], total, name=f"sh_{tag}")
        return self.round(total, sgn, frac_bits, fmt, rounding, name=f"r_{tag}")

    def add(self, fn, *svs, fmt, name):
        n = fmt.width
        if self.carry is None or n <= self.carry:
            return super().add(fn, *svs, fmt=fmt, name=name)
        total = self.add_split(lambda *vs: (*fn(*vs), Const(0, 1)), *svs, n=n, name=name)
        return self.wire(lambda v: fit(v, fmt), total, name=name)

    def add_split(self, fn, *svs, n, name):
        """``x + y + c`` modulo ``2**n``, with ``(x, y, c) = fn(*values)``
        (``c`` one bit, a constant or not; ``x - y`` is ``(x, ~y, 1)``): one
        adder of at most :attr:`~cubispec.tools.targets.base.DspShape.carry_bits`
        bits per rank, from the low part up, each part's carry registered into
        the next. Each part of the operands waits (in the delay registers) only
        until its rank, each part of the sum from its rank on."""
        step = self.carry

        def operands(*vs):
            x, y, c = fn(*vs)
            return Cat(_mod(x, n), _mod(y, n), c)
        xy = self.wire(operands, *svs, name=f"{name}_xy")
        carry, parts = None, []
        for lo in range(0, n, step):
            top = min(lo + step, n)
            w = top - lo
            if carry is None:       # the first part takes the carry-in with its operands
                pair = self.wire(lambda v, lo=lo, top=top: Cat(v[lo:top], v[n + lo:n + top], v[2 * n]), xy,
                                 name=f"{name}_in")
                part = self.op(lambda v, w=w: _add_carry(v[:w], v[w:2 * w], v[2 * w]), pair, name=f"{name}_part")
            else:
                pair = self.wire(lambda v, lo=lo, top=top: Cat(v[lo:top], v[n + lo:n + top]), xy, name=f"{name}_in")
                part = self.op(lambda v, c, w=w: _add_carry(v[:w], v[w:], c), pair, carry, name=f"{name}_part")
            carry = self.wire(lambda v, w=w: v[w], part, name=f"{name}_c")
            parts.append(self.wire(lambda v, w=w: v[:w], part, name=f"{name}_lo"))
        return self.wire(lambda *ps: Cat(*ps), *parts, name=name)

    def round(self, sv, sgn, frac_bits, fmt, rounding, name):
        """:func:`~cubispec.hw.arith.round_to` of ``sv`` (read as signed when
        ``sgn``) in its own rank; its adder split by :meth:`add_split` where
        it is longer than the carry limit."""
        shift = frac_bits - fmt.frac_bits
        rounding = Rounding.parse(rounding)
        # round_to's one adder, v + half (half_up) or v + half - 1 + the kept LSB (half_even), over
        # the value extended so that no sum overflows n bits.
        n = max(len(sv.value), shift) + 1
        if self.carry is None or n <= self.carry or shift <= 0 or rounding is Rounding.FLOOR:
            return self.op(lambda v: round_to(v.as_signed() if sgn else v, frac_bits, fmt, rounding), sv, name=name)
        half = 1 << (shift - 1)

        def operands(v):
            v = v.as_signed() if sgn else v
            if rounding is Rounding.HALF_UP:
                return v, Const(half, n), Const(0, 1)
            kept = v.shift_right(shift)
            return v, Const(half - 1, n), kept[0] if len(kept) else Const(0, 1)
        total = self.add_split(operands, sv, n=n, name=name)
        return self.wire(lambda v: fit((v.as_signed() if sgn else v).shift_right(shift), fmt), total, name=name)


def csd_digits(c):
    """The canonical signed digits of the integer ``c``: ``[(+1 or -1, position)]``
    with ``c == sum(d << p)``, no two positions adjacent (the fewest nonzero
    digits of any signed-digit form)."""
    out, p = [], 0
    while c:
        if c & 1:
            d = 2 - (c & 3)         # +1 when c = 1 mod 4, -1 when c = 3 mod 4
            out.append((d, p))
            c -= d
        c >>= 1
        p += 1
    return out


def dsp_shape(spec):
    """The DSP block shape of the unit ``spec``'s target and device
    (:attr:`~cubispec.model.unit.UnitSpec.target`; ``None``: the default
    target's; :meth:`~cubispec.tools.targets.base.Target.dsp_shape`): what
    its timed schedule's limbs and its DSP cost follow."""
    target, device = _target(spec)
    return target.dsp_shape(device)


def _target(spec):
    """``(Target, device)`` of the unit ``spec``."""
    try:
        return parse_target(spec.target)
    except ConfigError as e:
        # Scenes are checked when planned (hw.cost.plan_scene): a unit that
        # gets here with an unknown target is a bug of its caller.
        raise ValueError(str(e)) from None


def schedule_for(spec, m, primitive=False):
    """The :class:`Schedule` of the unit ``spec`` (``spec.schedule``);
    ``primitive``: vendor primitives where ``spec.dsp`` asks for them (for
    Verilog), else their Amaranth behaviour (for Amaranth's simulator)."""
    if spec.schedule == "timed":
        target, device = _target(spec)
        return Timed(m, spec.cfg.structure, target.dsp_shape(device), spec.dsp, primitive, target.bram_bits)
    return Levels(m, spec.cfg.structure, spec.multiplier_stages)
