"""``horner``: ``((a x + b) x + c) x``, three multiply-round-add steps in a factor ``t``.

``docs/fixed-point.md``, "The Horner form, step by step" and "Derived widths
of the Horner structures". :class:`Horner` writes the three steps once, for
any factor ``t`` in [0, 1] with the input's fractional bits and an optional
``+ 1`` after them; ``horner`` is ``t = x`` and no ``+ 1``, and the shifted
basis (:mod:`.shifted`) is the same steps in ``t = z``, plus 1.
"""

from fractions import Fraction
from functools import lru_cache
from math import ceil, floor

from ..fixedpoint import Format, mul_round, rescale
from .base import Structure, adjusted_codes, coefficient_fields, column, wrap_format

__all__ = ["Horner", "HORNER"]


class Horner(Structure):
    """Three multiply-round-add steps in ``t``: ``pa = round(a t)``, ``ua =
    pa + b``, ``pb = round(ua t)``, ``ub = pb + c``, ``pc = round(ub t)``,
    and the sum ``pc`` (or ``1 + pc``).

    A structure of this family sets :attr:`t_name` and :attr:`plus_one` and
    overrides the ``t`` methods (:meth:`t_format`, :meth:`t_bits`,
    :meth:`numpy_t`, :meth:`exact_t`, :meth:`hw_t`, :meth:`describe_t`).

    Attributes
    ----------
    t_name : str
        The factor's step name (``"x"``): the multipliers are ``a*t``,
        ``ua*t``, ``ub*t``.
    plus_one : bool
        The sum is ``1 + pc`` instead of ``pc``.
    """

    name = "horner"
    docs = "docs/fixed-point.md#the-horner-form-step-by-step"
    formula = "y = clamp(((a x + b) x + c) x) to [0, 1]"
    title = "Horner form"
    level_names = ("pa", "pb", "pc")
    t_name = "x"
    plus_one = False

    # -- the factor t ---------------------------------------------------------
    def t_format(self, cfg):
        """The factor's format (``UQ1.xf``: the saturated input)."""
        return cfg.x_sat

    def t_bits(self, cfg):
        """``{step: bits}`` of the exact steps that make ``t`` (none for ``t = x``)."""
        return {}

    def numpy_t(self, cfg, rom, material, xs):
        return xs

    def exact_t(self, cfg, codes, xs):
        return xs

    def hw_t(self, p, A, cfg, xs, coef, plan):
        """The staged factor, built into ``p``."""
        return xs

    def describe_t(self, cfg):
        """What :meth:`describe` says about ``t`` and the coefficients, after
        the input."""
        return {}

    # -- derived formats ----------------------------------------------------
    def horner_formats(self, cfg):
        """Keys ``pa, ua, pb, ub, pc, sum``: each the narrowest signed format
        with the step's fractional bits that holds the step's value interval,
        tracked from the coefficient formats' ranges (``docs/fixed-point.md``,
        "Derived widths of the Horner structures"): a product of ``[lo, hi]``
        with a factor in [0, 1] lies in ``[min(lo, 0), max(hi, 0)]``, rounded
        outwards to the step's grid; an exact sum adds the intervals."""
        return dict(_formats(cfg, self.plus_one, self.constant_format(cfg)))

    def constant_format(self, cfg):
        """The format of a coefficient the sum adds after ``pc`` (a ROM
        field), or ``None``: the sum is ``pc`` (or ``1 + pc``)."""
        return None

    def product_format(self, cfg, name):
        return self.horner_formats(cfg)["p" + name]

    def factor(self, cfg, name):
        """``t`` for all three coefficients."""
        return self.t_format(cfg), self.t_name

    def sum_format(self, cfg):
        return self.horner_formats(cfg)["sum"]

    def raw_bits(self, cfg):
        f = self.horner_formats(cfg)
        t, tw = self.t_name, self.t_format(cfg).width
        bits = self.t_bits(cfg)
        bits[f"a*{t}"] = cfg.a.width + tw
        bits[f"ua*{t}"] = f["ua"].width + tw
        bits[f"ub*{t}"] = f["ub"].width + tw
        bits["sum"] = f["sum"].width
        return bits

    def held_formats(self, cfg):
        return {"t": self.t_format(cfg), **super().held_formats(cfg), **self.horner_formats(cfg)}

    def describe(self, cfg):
        f = self.horner_formats(cfg)
        t = self.t_name
        d = {"structure": self.name, "x": repr(cfg.x), "x_saturates_to_one": True}
        d.update(self.describe_t(cfg))
        for n, acc in (("a", None), ("b", "ua"), ("c", "ub")):
            d[n] = repr(getattr(cfg, n))
            step = getattr(cfg, "p" + n)
            operand = n if acc is None else acc
            d["p" + n] = {"format": repr(f["p" + n]), "rounding": step.rounding.value,
                          "value": f"{operand} * {t}"}
            if acc is not None:
                d[acc] = {"format": repr(f[acc]), "value": f"p{chr(ord(n) - 1)} + {n}, exact"}
        d["sum_value"] = "1 + pc" if self.plus_one else "pc"
        return d

    # -- the ROM word ---------------------------------------------------------
    def rom_fields(self, cfg):
        return coefficient_fields(cfg)

    def codes_text(self, cfg, m):
        return f"a={m.a} b={m.b} c={m.c} cutoff={m.cutoff}"

    # -- from float cubics to codes ----------------------------------------------
    def quantize(self, cubic, cfg, name):
        """The cubic's ``a, b, c``, ``c`` adjusted to reach full scale at 1.0
        (the check runs the Horner steps)."""
        return adjusted_codes(self, cubic, cfg, name)

    # -- golden arithmetic --------------------------------------------------------
    def numpy_sum(self, cfg, rom, material, xs):
        f = self.horner_formats(cfg)
        t = self.numpy_t(cfg, rom, material, xs)
        tf = cfg.x.frac_bits
        tw = self.t_format(cfg).width
        acc, acc_frac, acc_width = column(rom, "a", material, xs), cfg.a.frac_bits, cfg.a.width
        for step_name, coef_name, sum_name in (("pa", "b", "ua"), ("pb", "c", "ub"), ("pc", None, None)):
            step = getattr(cfg, step_name)
            p = mul_round(acc, t, (acc_width, tw), acc_frac + tf - step.frac_bits, step.rounding)
            if coef_name is None:
                acc, acc_frac = p, step.frac_bits
                break
            uf = f[sum_name].frac_bits
            coef_fmt = getattr(cfg, coef_name)
            acc = (p << (uf - step.frac_bits)) + (column(rom, coef_name, material, xs) << (uf - coef_fmt.frac_bits))
            acc_frac, acc_width = uf, f[sum_name].width
        if self.plus_one:
            acc = acc + (1 << acc_frac)  # s = 1 + pc
        return acc

    def exact_sum(self, cfg, codes, xs):
        xf = cfg.x.frac_bits
        t = self.exact_t(cfg, codes, xs)
        pa = rescale(codes.a * t, cfg.a.frac_bits + xf, cfg.pa.frac_bits, cfg.pa.rounding)
        f = self.horner_formats(cfg)
        uaf, ubf = f["ua"].frac_bits, f["ub"].frac_bits
        ua = (pa << (uaf - cfg.pa.frac_bits)) + (codes.b << (uaf - cfg.b.frac_bits))   # exact: uaf is the finer
        pb = rescale(ua * t, uaf + xf, cfg.pb.frac_bits, cfg.pb.rounding)
        ub = (pb << (ubf - cfg.pb.frac_bits)) + (codes.c << (ubf - cfg.c.frac_bits))
        pc = rescale(ub * t, ubf + xf, cfg.pc.frac_bits, cfg.pc.rounding)
        if self.plus_one:
            pc += 1 << cfg.pc.frac_bits
        return pc

    # -- the circuit -------------------------------------------------------------------
    def datapath(self, p, A, cfg, xs, coef, plan):
        """round(a t) + b, round(. t) + c, round(. t) (+ 1)."""
        raw = self.raw_bits(cfg)
        f = self.horner_formats(cfg)
        tf = cfg.x.frac_bits
        modular = A.modular(plan)
        fit, align = A.fit, A.align
        tname, t = self.t_name, self.hw_t(p, A, cfg, xs, coef, plan)
        pa = p.mul(f"a*{tname}", coef["a"], t, raw[f"a*{tname}"], cfg.a.frac_bits + tf, f["pa"], cfg.pa.rounding)
        ua = p.add(lambda u, v: (align(u, f["pa"].frac_bits, f["ua"]), align(v, cfg.b.frac_bits, f["ua"])),
                   pa, coef["b"], fmt=f["ua"], name="ua")
        pb = p.mul(f"ua*{tname}", ua, t, raw[f"ua*{tname}"], f["ua"].frac_bits + tf, f["pb"], cfg.pb.rounding)
        ub = p.add(lambda u, v: (align(u, f["pb"].frac_bits, f["ub"]), align(v, cfg.c.frac_bits, f["ub"])),
                   pb, coef["c"], fmt=f["ub"], name="ub")
        fmt_pc = wrap_format(f["pc"]) if modular else f["pc"]
        pc = p.mul(f"ub*{tname}", ub, t, raw[f"ub*{tname}"], f["ub"].frac_bits + tf, fmt_pc, cfg.pc.rounding)
        total_fmt = cfg.clamped_format if modular else f["sum"]
        if self.plus_one:
            total = p.add(lambda v: (align(v, fmt_pc.frac_bits, total_fmt),
                                     A.Const(1 << fmt_pc.frac_bits, fmt_pc.frac_bits + 1)),
                          pc, fmt=total_fmt, name="total")
        else:
            total = p.wire(lambda v: fit(v, total_fmt), pc, name="total")
        return A.output(p, cfg, total, plan)


def _grid(lo, hi, frac):
    """The interval ``[lo, hi]`` (Fractions) rounded outwards to ``frac`` bits, as codes."""
    return floor(lo * (1 << frac)), ceil(hi * (1 << frac))


@lru_cache(maxsize=256)
def _formats(cfg, plus_one, constant=None):
    """The interval derivation of :meth:`Horner.horner_formats`."""

    def rng(fmt):
        return Fraction(fmt.min_code, fmt.one), Fraction(fmt.max_code, fmt.one)

    def product(iv, frac):
        lo, hi = _grid(min(iv[0], 0), max(iv[1], 0), frac)
        return Format.for_range(lo, hi, frac), (Fraction(lo, 1 << frac), Fraction(hi, 1 << frac))

    def add(iv1, f1, iv2, f2):
        frac = max(f1, f2)
        iv = (iv1[0] + iv2[0], iv1[1] + iv2[1])
        lo, hi = _grid(iv[0], iv[1], frac)   # exact: both ends are on the finer grid
        return Format.for_range(lo, hi, frac), iv

    out = {}
    out["pa"], iv = product(rng(cfg.a), cfg.pa.frac_bits)
    out["ua"], iv = add(iv, cfg.pa.frac_bits, rng(cfg.b), cfg.b.frac_bits)
    out["pb"], iv = product(iv, cfg.pb.frac_bits)
    out["ub"], iv = add(iv, cfg.pb.frac_bits, rng(cfg.c), cfg.c.frac_bits)
    out["pc"], iv = product(iv, cfg.pc.frac_bits)
    if plus_one:
        out["sum"], _ = add(iv, cfg.pc.frac_bits, (Fraction(1), Fraction(1)), 0)
    elif constant is not None:
        out["sum"], _ = add(iv, cfg.pc.frac_bits, rng(constant), constant.frac_bits)
    else:
        out["sum"] = out["pc"]
    return out


HORNER = Horner()
