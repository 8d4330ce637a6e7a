"""``direct``: the paper's form, ``a x^3 + b x^2 + c x``: 5 multiplies, 2 adds.

``docs/fixed-point.md``, "The direct form, step by step": the square and the
cube are rounded (steps ``x2``, ``x3``), each coefficient's product by its
own step (``pa = a x3``, ``pb = b x2``, ``pc = c x``), and their exact sum is
clamped to [0, 1].
"""

from ..fixedpoint import Format, mul_round, rescale, shift_round_into
from .base import (COEFFICIENTS, Structure, adjusted_codes, bounded_product_format, coefficient_fields, column,
                   wrap_format)

__all__ = ["Direct", "DIRECT"]


class Direct(Structure):
    """The direct form (``docs/fixed-point.md``, "The direct form, step by step")."""

    name = "direct"
    docs = "docs/fixed-point.md#the-direct-form-step-by-step"
    formula = "y = clamp(a x^3 + b x^2 + c x) to [0, 1]"
    title = "direct form"
    level_names = ("sq", "mul", "cub")

    # -- derived formats ----------------------------------------------------
    def product_format(self, cfg, name):
        # The factor is in [0, 1], so the product's magnitude is at most the
        # coefficient's.
        return bounded_product_format(cfg, name)

    def factor(self, cfg, name):
        """``a`` the cube, ``b`` the square, ``c`` the input."""
        return {"a": (cfg.x3_format, "x3"), "b": (cfg.x2_format, "x2"), "c": (cfg.x_sat, "x")}[name]

    def sum_format(self, cfg):
        """The sum of the three products, aligned to the finest of them."""
        frac = max(cfg.pa.frac_bits, cfg.pb.frac_bits, cfg.pc.frac_bits)
        int_bits = max(self.product_format(cfg, n).int_bits for n in COEFFICIENTS) + 2
        return Format(True, int_bits, frac)

    def raw_bits(self, cfg):
        xs = cfg.x_sat.width
        bits = {
            "x*x": 2 * xs,
            "x2*x": cfg.x2_format.width + xs,
        }
        for n in COEFFICIENTS:
            fmt, factor = self.factor(cfg, n)
            bits[f"{n}*{factor}"] = getattr(cfg, n).width + fmt.width
        bits["sum"] = self.sum_format(cfg).width
        return bits

    def held_formats(self, cfg):
        return {"x2": cfg.x2_format, "x3": cfg.x3_format, **super().held_formats(cfg)}

    def describe(self, cfg):
        d = {
            "structure": self.name,
            "x": repr(cfg.x), "x_saturates_to_one": True,
            "x2": {"format": repr(cfg.x2_format), "rounding": cfg.x2.rounding.value},
            "x3": {"format": repr(cfg.x3_format), "rounding": cfg.x3.rounding.value},
        }
        for n in COEFFICIENTS:
            d[n] = repr(getattr(cfg, n))
            step = getattr(cfg, "p" + n)
            d["p" + n] = {"format": repr(self.product_format(cfg, n)), "rounding": step.rounding.value}
        return d

    def formats_text(self, cfg):
        return f"x2 {cfg.x2_format!r}, x3 {cfg.x3_format!r}"

    # -- the ROM word ---------------------------------------------------------
    def rom_fields(self, cfg):
        return coefficient_fields(cfg)

    def codes_text(self, cfg, m):
        return f"a={m.a} b={m.b} c={m.c} cutoff={m.cutoff}"

    # -- from float cubics to codes ----------------------------------------------
    def quantize(self, cubic, cfg, name):
        """The cubic's ``a, b, c``, ``c`` adjusted to reach full scale at 1.0."""
        return adjusted_codes(self, cubic, cfg, name)

    # -- golden arithmetic --------------------------------------------------------
    def numpy_sum(self, cfg, rom, material, xs):
        a, b, c = (column(rom, n, material, xs) for n in COEFFICIENTS)
        xf = cfg.x.frac_bits
        xw = cfg.x_sat.width
        x2 = mul_round(xs, xs, (xw, xw), 2 * xf - cfg.x2.frac_bits, cfg.x2.rounding)
        x3 = mul_round(x2, xs, (cfg.x2_format.width, xw), cfg.x2.frac_bits + xf - cfg.x3.frac_bits,
                       cfg.x3.rounding)

        s = self.sum_format(cfg).frac_bits
        total = None
        for coef, factor, name in ((a, x3, "a"), (b, x2, "b"), (c, xs, "c")):
            step = getattr(cfg, "p" + name)
            fmt, _ = self.factor(cfg, name)
            p = mul_round(coef, factor, (getattr(cfg, name).width, fmt.width),
                          getattr(cfg, name).frac_bits + fmt.frac_bits - step.frac_bits, step.rounding)
            p = shift_round_into(p, step.frac_bits - s, step.rounding)  # align: an exact left shift (or none)
            if total is None:
                total = p
            else:
                total += p
        return total

    def exact_sum(self, cfg, codes, xs):
        xf = cfg.x.frac_bits
        x2f, x3f = cfg.x2.frac_bits, cfg.x3.frac_bits
        x2 = rescale(xs * xs, 2 * xf, x2f, cfg.x2.rounding)
        x3 = rescale(x2 * xs, x2f + xf, x3f, cfg.x3.rounding)
        s = self.sum_format(cfg).frac_bits
        total = 0
        for code, factor, ffrac, name in ((codes.a, x3, x3f, "a"), (codes.b, x2, x2f, "b"),
                                          (codes.c, xs, xf, "c")):
            st = getattr(cfg, "p" + name)
            p = rescale(code * factor, getattr(cfg, name).frac_bits + ffrac, st.frac_bits, st.rounding)
            total += p * (1 << (s - st.frac_bits))
        return total

    # -- the circuit -------------------------------------------------------------------
    def datapath(self, p, A, cfg, xs, coef, plan):
        """x*x; x2*x, b*x2, c*x; a*x3; the exact sum."""
        raw = self.raw_bits(cfg)
        xf, x2f = cfg.x.frac_bits, cfg.x2.frac_bits
        modular = A.modular(plan)
        total_fmt = cfg.clamped_format if modular else self.sum_format(cfg)
        fmt_x2, fmt_x3 = cfg.x2_format, cfg.x3_format
        fmt_pa, fmt_pb, fmt_pc = (self.product_format(cfg, n) for n in COEFFICIENTS)
        if modular:   # each product only modulo 2: the sum's low bits
            fmt_pa, fmt_pb, fmt_pc = (wrap_format(f) for f in (fmt_pa, fmt_pb, fmt_pc))
        align = A.align
        x2 = p.mul("x*x", xs, xs, raw["x*x"], 2 * xf, fmt_x2, cfg.x2.rounding)
        x3 = p.mul("x2*x", x2, xs, raw["x2*x"], x2f + xf, fmt_x3, cfg.x3.rounding)
        pb = p.mul("b*x2", coef["b"], x2, raw["b*x2"], cfg.b.frac_bits + x2f, fmt_pb, cfg.pb.rounding)
        pc = p.mul("c*x", coef["c"], xs, raw["c*x"], cfg.c.frac_bits + xf, fmt_pc, cfg.pc.rounding, beside=x2)
        s_bc = p.add(lambda u, v: (align(u, fmt_pb.frac_bits, total_fmt), align(v, fmt_pc.frac_bits, total_fmt)),
                     pb, pc, fmt=total_fmt, name="s_bc")
        pa = p.mul("a*x3", coef["a"], x3, raw["a*x3"], cfg.a.frac_bits + fmt_x3.frac_bits, fmt_pa,
                   cfg.pa.rounding)
        total = p.add(lambda u, v: (align(u, fmt_pa.frac_bits, total_fmt), v), pa, s_bc, fmt=total_fmt, name="total")
        return A.output(p, cfg, total, plan)


DIRECT = Direct()
