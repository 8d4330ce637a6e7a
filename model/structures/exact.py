"""``exact``: ``y = x`` or ``y = x^2`` per material, one rounding, one multiplier at most.

``docs/fixed-point.md``, "The exact forms, step by step". No scene selects
it: a scene whose materials are all exactly ``f = x`` (n = 1) or ``f = x^2``
(n = 2) is evaluated in it (:meth:`Exact.takes_over`, scene key
``exact_forms``). The ROM word holds one ``square`` bit and the cutoff; there
is no sum and no clamp.
"""

import numpy as np

from ..errors import ConfigError
from ..fixedpoint import Format, mul_round, rescale, shift_round
from ..rom import MaterialCodes
from .base import Structure, bounded_product_format, coefficient_codes, column, cutoff_code, cutoff_width

__all__ = ["Exact", "EXACT", "exact_power"]


def exact_power(cubic):
    """1 when ``cubic`` is exactly ``f = x``, 2 when exactly ``f = x^2``, else ``None``."""
    abc = (cubic.a, cubic.b, cubic.c)
    if abc == (0, 0, 1):
        return 1
    if abc == (0, 1, 0):
        return 2
    return None


class Exact(Structure):
    """The exact forms (``docs/fixed-point.md``, "The exact forms, step by step")."""

    name = "exact"
    selectable = False
    docs = "docs/fixed-point.md#the-exact-forms-step-by-step"
    formula = "y = x or y = x^2 (per material)"
    title = "exact forms"
    level_names = ("sq",)
    clamped = False
    prunable = frozenset({"cutoff"})

    def power(self, cfg, m):
        """1 or 2 when the codes of ``m`` are exactly ``x`` or ``x^2``, else ``None``."""
        one_b, one_c = 1 << cfg.b.frac_bits, 1 << cfg.c.frac_bits
        if (m.a, m.b, m.c) == (0, 0, one_c):
            return 1
        if (m.a, m.b, m.c) == (0, one_b, 0):
            return 2
        return None

    # -- derived formats ----------------------------------------------------
    def product_format(self, cfg, name):
        # No products; the rule of a product by a factor in [0, 1], which
        # nothing builds (summary texts print it).
        return bounded_product_format(cfg, name)

    def factor(self, cfg, name):
        raise ValueError("the exact structure multiplies no coefficient")

    def sum_format(self, cfg):
        """``x`` or ``x^2`` before the output rounding, ``UQ1.(2 xf)``."""
        return Format(False, 1, 2 * cfg.x.frac_bits)

    def raw_bits(self, cfg):
        return {"x*x": 2 * cfg.x_sat.width}

    def held_formats(self, cfg):
        # The square is rounded straight to the output code: nothing is held
        # between products.
        return {}

    def describe(self, cfg):
        return {"structure": self.name, "x": repr(cfg.x), "x_saturates_to_one": True,
                "value": "x or x*x (the material's square bit), exact before the output rounding"}

    # -- the ROM word ---------------------------------------------------------
    def rom_fields(self, cfg):
        return {"square": 1, "cutoff": cutoff_width(cfg)}

    def check_material(self, cfg, m):
        super().check_material(cfg, m)
        if self.power(cfg, m) is None:
            raise ConfigError(f"material {m.name!r}: the exact structure holds only f = x "
                              f"(a, b, c = 0, 0, 1) and f = x^2 (0, 1, 0), not codes "
                              f"{m.a}, {m.b}, {m.c}")

    def field_value(self, cfg, m, name):
        if name == "square":
            return int(self.power(cfg, m) == 2)
        return super().field_value(cfg, m, name)

    def codes_text(self, cfg, m):
        return f"y = x^{self.power(cfg, m)} cutoff={m.cutoff}"

    # -- from float cubics to codes ----------------------------------------------
    def quantize(self, cubic, cfg, name):
        """The codes of ``0, 0, 1`` or ``0, 1, 0``; any other cubic is refused."""
        cutoff = cutoff_code(cubic, cfg.x)
        power = exact_power(cubic)
        if power is None:
            raise ConfigError(f"material {name!r}: the exact structure holds only f = x (n = 1) and "
                              f"f = x^2 (n = 2), not n = {cubic.n:g} (a, b, c = {cubic.a:.6g}, "
                              f"{cubic.b:.6g}, {cubic.c:.6g})")
        codes = coefficient_codes({"a": 0, "b": int(power == 2), "c": int(power == 1)}, cfg, name)
        return MaterialCodes(name, cubic.n, codes["a"], codes["b"], codes["c"], cutoff)

    def takes_over(self, cubics):
        """Every cubic is exactly ``x`` or ``x^2``."""
        return all(exact_power(cu) is not None for cu in cubics)

    # -- golden arithmetic --------------------------------------------------------
    def numpy_sum(self, cfg, rom, material, xs):
        return None

    def numpy_y(self, cfg, rom, material, xs):
        """``round(x^2)`` or ``round(x)`` to the output, saturated."""
        xf, of = cfg.x.frac_bits, cfg.out.frac_bits
        square = mul_round(xs, xs, (cfg.x_sat.width,) * 2, 2 * xf - of, cfg.out_rounding)
        linear = shift_round(xs, xf - of, cfg.out_rounding)
        y = np.where(column(rom, "square", material, xs) == 1, square, linear)
        return np.minimum(y, cfg.out.max_code)

    def exact_sum(self, cfg, codes, xs):
        return None

    def exact_y(self, cfg, codes, xs):
        xf, of = cfg.x.frac_bits, cfg.out.frac_bits
        if self.power(cfg, codes) == 2:
            y = rescale(xs * xs, 2 * xf, of, cfg.out_rounding)
        else:
            y = rescale(xs, xf, of, cfg.out_rounding)
        return min(y, cfg.out.max_code)

    # -- pruning ---------------------------------------------------------------------
    def rom_choice(self, values, stored, prune):
        """``"var"`` (both forms, selected by the stored ``square`` bit),
        ``"one"`` (every material squares) or ``"zero"`` (none does: no
        ``x*x``, recorded as pruned)."""
        square = ("var" if "square" in stored or not prune else
                  ("one" if values["square"] == {1} else "zero"))
        return square, ("x*x",) if square == "zero" else ()

    # -- the circuit -------------------------------------------------------------------
    def datapath(self, p, A, cfg, xs, coef, plan):
        """round(x*x) or round(x) to the output, by the material's square bit."""
        xf, of = cfg.x.frac_bits, cfg.out.frac_bits
        fmt_y = Format(False, 1, of)
        square = plan.choice
        if square != "zero":
            y_sq = p.mul("x*x", xs, xs, self.raw_bits(cfg)["x*x"], 2 * xf, fmt_y, cfg.out_rounding)
        if square != "one":
            y_lin = p.op(lambda x: A.round_to(x, xf, fmt_y, cfg.out_rounding), xs, name="y_lin")
        if square == "var":
            return p.op(lambda s, u, v: A.Mux(s, u, v), coef["square"], y_sq, y_lin, name="y")
        return y_sq if square == "one" else y_lin


EXACT = Exact()
