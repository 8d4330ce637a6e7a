"""The unit's datapath, written once for every schedule.

Each structure of ``docs/fixed-point.md`` (``direct``, ``horner``,
``shifted``, ``exact``) is one function of primitives of a
:class:`~cubispec.hw.schedule.Schedule` (multiply-and-round, logic, wiring,
clamp), every width and rounding taken from the
:class:`~cubispec.model.datapath.DatapathConfig`; the schedule alone decides
where the registers go (``docs/pipeline.md``). What pruning leaves out comes
from the unit's pruning plan (``plan``: ``idle`` steps, ``stored`` and
``constants`` ROM fields, the ``square`` of ``exact``).
"""

from amaranth.hdl import Const, Mux, Signal, signed
from amaranth.lib.memory import Memory

from ..model.fixedpoint import Format
from .arith import align, clamp, fit, round_to
from .schedule import Staged, register_name

__all__ = ["build"]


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
    cutoff = coef.get("cutoff")
    if cutoff is None or (isinstance(cutoff.value, Const) and cutoff.value.value == 0):
        keep = Staged(Const(1, 1), None, "keep")
    else:
        keep = p.op(lambda x, c: x >= c, xs, cutoff, name="keep")
    body = {"direct": _direct, "horner": _horner, "shifted": _horner, "exact": _exact}[cfg.structure]
    y = body(p, cfg, xs, coef, plan)
    final = p.clamp(y, 0, cfg.out.max_code, cfg.out, keep=keep, into=ports.o_y, name="y")
    return p.stages(ports.i_valid, final.rank, {1: (("rom", rom_bits),)} if rom_bits else {}, ports.i_user)


def _modular(plan):
    """Whether both clamp sides are pruned: the sum is then known to be in
    [0, 1] at every input that reaches the output, so only its low bits
    (``cfg.clamped_format``) are computed and registered."""
    return {"clamp_low", "clamp_high"} <= plan.idle


def _wrap_format(fmt):
    """The unsigned format with ``fmt``'s fractional bits and one integer bit:
    where a term of a sum known to be in [0, 1] is kept modulo 2."""
    return Format(False, 1, fmt.frac_bits)


def _output(p, cfg, total, plan):
    """Clamp the exact sum (format ``cfg.sum_format``, or ``cfg.clamped_format``
    when modular) to [0, 1] and round it to the output; the saturation and
    the cutoff follow in :func:`build`."""
    sf = cfg.sum_format.frac_bits
    clamped = p.clamp(total, 0, 1 << sf, cfg.clamped_format, low="clamp_low" not in plan.idle,
                      high="clamp_high" not in plan.idle, name="clamped")
    return p.op(lambda v: round_to(v, sf, Format(False, 1, cfg.out.frac_bits), cfg.out_rounding), clamped,
                name="y_round")


def _direct(p, cfg, xs, coef, plan):
    """``direct``: x*x; x2*x, b*x2, c*x; a*x3; the exact sum."""
    raw = cfg.raw_bits()
    xf, x2f = cfg.x.frac_bits, cfg.x2.frac_bits
    modular = _modular(plan)
    total_fmt = cfg.clamped_format if modular else cfg.sum_format
    fmt_x2, fmt_x3 = cfg.x2_format, cfg.x3_format
    fmt_pa, fmt_pb, fmt_pc = (cfg.product_format(n) for n in "abc")
    if modular:   # each product only modulo 2: the sum's low bits
        fmt_pa, fmt_pb, fmt_pc = (_wrap_format(f) for f in (fmt_pa, fmt_pb, fmt_pc))
    x2 = p.mul("x*x", xs, xs, raw["x*x"], 2 * xf, fmt_x2, cfg.x2.rounding)
    x3 = p.mul("x2*x", x2, xs, raw["x2*x"], x2f + xf, fmt_x3, cfg.x3.rounding)
    pb = p.mul("b*x2", coef["b"], x2, raw["b*x2"], cfg.b.frac_bits + x2f, fmt_pb, cfg.pb.rounding)
    pc = p.mul("c*x", coef["c"], xs, raw["c*x"], cfg.c.frac_bits + xf, fmt_pc, cfg.pc.rounding, beside=x2)
    s_bc = p.op(lambda u, v: fit(align(u, fmt_pb.frac_bits, total_fmt) + align(v, fmt_pc.frac_bits, total_fmt),
                                 total_fmt), pb, pc, name="s_bc")
    pa = p.mul("a*x3", coef["a"], x3, raw["a*x3"], cfg.a.frac_bits + fmt_x3.frac_bits, fmt_pa,
               cfg.pa.rounding)
    total = p.op(lambda u, v: fit(align(u, fmt_pa.frac_bits, total_fmt) + v, total_fmt), pa, s_bc, name="total")
    return _output(p, cfg, total, plan)


def _horner(p, cfg, xs, coef, plan):
    """``horner`` (t = x) and ``shifted`` (t = z): round(a t) + b, round(. t) + c,
    round(. t) (+ 1 for ``shifted``)."""
    raw = cfg.raw_bits()
    f = cfg.horner_formats()
    tf = cfg.x.frac_bits
    modular = _modular(plan)
    if cfg.structure == "shifted":
        tname = "z"
        one = cfg.x_sat.one
        d = p.op(lambda x: fit(Const(one, cfg.x_sat.width) - x, cfg.x_sat), xs, name="d")       # 1 - x, in [0, 1]
        shift = coef["shift"]
        if isinstance(shift.value, Const):
            shifted = p.wire(lambda v: v.shift_left(shift.value.value), d, name="shifted")
        else:
            shifted = p.op(lambda v, s: v << s, d, shift, name="shifted")
        # z <= 1 at every input that reaches the output unless clamp_z is kept.
        if "clamp_z" not in plan.idle:
            z = p.clamp(shifted, 0, one, cfg.z_format, name="z")
            t = p.cut(z) if z.rank == shifted.rank else z
        else:
            t = p.wire(lambda v: fit(v, cfg.z_format), shifted, name="z")
    else:
        tname, t = "x", xs
    pa = p.mul(f"a*{tname}", coef["a"], t, raw[f"a*{tname}"], cfg.a.frac_bits + tf, f["pa"], cfg.pa.rounding)
    ua = p.op(lambda u, v: fit(align(u, f["pa"].frac_bits, f["ua"]) + align(v, cfg.b.frac_bits, f["ua"]), f["ua"]),
              pa, coef["b"], name="ua")
    pb = p.mul(f"ua*{tname}", ua, t, raw[f"ua*{tname}"], f["ua"].frac_bits + tf, f["pb"], cfg.pb.rounding)
    ub = p.op(lambda u, v: fit(align(u, f["pb"].frac_bits, f["ub"]) + align(v, cfg.c.frac_bits, f["ub"]), f["ub"]),
              pb, coef["c"], name="ub")
    fmt_pc = _wrap_format(f["pc"]) if modular else f["pc"]
    pc = p.mul(f"ub*{tname}", ub, t, raw[f"ub*{tname}"], f["ub"].frac_bits + tf, fmt_pc, cfg.pc.rounding)
    total_fmt = cfg.clamped_format if modular else f["sum"]
    if cfg.structure == "shifted":
        total = p.op(lambda v: fit(align(v, fmt_pc.frac_bits, total_fmt)
                                   + Const(1 << fmt_pc.frac_bits, fmt_pc.frac_bits + 1), total_fmt),
                     pc, name="total")
    else:
        total = p.wire(lambda v: fit(v, total_fmt), pc, name="total")
    return _output(p, cfg, total, plan)


def _exact(p, cfg, xs, coef, plan):
    """``exact``: round(x*x) or round(x) to the output, by the material's square bit."""
    xf, of = cfg.x.frac_bits, cfg.out.frac_bits
    fmt_y = Format(False, 1, of)
    if plan.square != "zero":
        y_sq = p.mul("x*x", xs, xs, cfg.raw_bits()["x*x"], 2 * xf, fmt_y, cfg.out_rounding)
    if plan.square != "one":
        y_lin = p.op(lambda x: round_to(x, xf, fmt_y, cfg.out_rounding), xs, name="y_lin")
    if plan.square == "var":
        return p.op(lambda s, u, v: Mux(s, u, v), coef["square"], y_sq, y_lin, name="y")
    return y_sq if plan.square == "one" else y_lin
