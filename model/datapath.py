"""The datapath configuration: every width and rounding rule of the unit.

One :class:`DatapathConfig` drives the golden model (``model/golden.py``) and
the RTL (``hw/``). ``docs/fixed-point.md`` states the semantics step by step;
the derived formats below are the only place intermediate widths are decided.
"""

from dataclasses import dataclass, replace
from fractions import Fraction
from functools import lru_cache
from math import ceil, floor

from .errors import ConfigError
from .fixedpoint import Format, Rounding

__all__ = ["Step", "DatapathConfig", "STRUCTURES", "ALL_STRUCTURES", "HORNER_STRUCTURES"]

#: The evaluation structures a scene may select for any materials
#: (``docs/fixed-point.md`` has one section each): ``direct`` the paper's 5
#: multiplies; ``horner`` ``((a x + b) x + c) x``; ``shifted``
#: ``1 + q1 z + q2 z^2 + q3 z^3`` in ``z = (1 - x) 2^k``.
STRUCTURES = ("direct", "horner", "shifted")

#: Every structure a :class:`DatapathConfig` accepts: :data:`STRUCTURES` and
#: ``exact`` (``y = x`` or ``y = x^2`` per material), which only materials
#: with n = 1 or 2 can use; a scene of such materials resolves to it
#: (``quantize.resolve_structure``).
ALL_STRUCTURES = STRUCTURES + ("exact",)

#: The structures evaluated as three multiply-round-add steps in a factor ``t``
#: (``t = x`` for ``horner``, ``t = z`` for ``shifted``).
HORNER_STRUCTURES = ("horner", "shifted")


@dataclass(frozen=True)
class Step:
    """A rounding step: keep ``frac_bits`` fractional bits, rounded by ``rounding``."""

    frac_bits: int
    rounding: Rounding = Rounding.HALF_UP

    def __post_init__(self):
        if not isinstance(self.frac_bits, int) or isinstance(self.frac_bits, bool) or self.frac_bits < 0:
            raise ConfigError(f"frac_bits must be an integer >= 0, not {self.frac_bits!r}")
        object.__setattr__(self, "rounding", Rounding.parse(self.rounding))

    def __repr__(self):
        return f"{self.frac_bits}/{self.rounding.value}"


@dataclass(frozen=True)
class DatapathConfig:
    """Formats and rounding of every step of the unit.

    The fields are shared by the structures; what each one means in each
    structure is in ``docs/fixed-point.md``. In short:

    Parameters
    ----------
    x : Format
        The input ``x = cos gamma``; unsigned, at least 1 integer bit so that
        1.0 is a code. Codes above 1.0 saturate to 1.0.
    x2, x3 : Step
        ``x2 = round(x * x)``, ``x3 = round(x2 * x)``, both unsigned in [0, 1]
        (``direct`` only).
    a, b, c : Format
        Signed coefficient formats. ``shifted``: they hold ``q3, q2, q1``
        (the coefficients of ``z^3, z^2, z``).
    pa, pb, pc : Step
        The three rounded products. ``direct``: ``a * x3``, ``b * x2``,
        ``c * x``. ``horner``: ``pa = a * x``, ``pb = (pa + b) * x``,
        ``pc = (pb + c) * x``. ``shifted``: the same with ``z`` for ``x``
        (``a, b, c`` holding ``q3, q2, q1``). ``exact``: unused.
    out : Format
        Unsigned output. The clamped sum (in [0, 1]) is rounded with
        ``out_rounding`` and saturated to ``out.max_code``.
    coef_rounding : Rounding
        How the float coefficients become codes (``quantize.py``).
    structure : str
        One of :data:`STRUCTURES`. ``"direct"``: the paper's 5 multiplies
        and 2 adds; ``"horner"``: 3 multiplies, 2 adds; ``"shifted"``: a
        shift, 3 multiplies, 3 adds, coefficients O(1) at any ``n``;
        ``"exact"``: ``y = x`` or ``y = x*x`` per material, one multiplier
        at most.
    """

    x: Format = Format(False, 1, 15)
    x2: Step = Step(30)
    x3: Step = Step(30)
    a: Format = Format(True, 20, 12)
    b: Format = Format(True, 20, 12)
    c: Format = Format(True, 20, 12)
    pa: Step = Step(20)
    pb: Step = Step(20)
    pc: Step = Step(20)
    out: Format = Format(False, 0, 16)
    out_rounding: Rounding = Rounding.HALF_UP
    coef_rounding: Rounding = Rounding.HALF_EVEN
    structure: str = "direct"

    def __post_init__(self):
        for name in ("x", "a", "b", "c", "out"):
            if not isinstance(getattr(self, name), Format):
                raise ConfigError(f"{name} must be a Format, not {getattr(self, name)!r}")
        for name in ("x2", "x3", "pa", "pb", "pc"):
            if not isinstance(getattr(self, name), Step):
                raise ConfigError(f"{name} must be a Step, not {getattr(self, name)!r}")
        if self.x.signed or self.x.int_bits < 1:
            raise ConfigError(f"input format must be unsigned with an integer bit so that 1.0 "
                              f"is a code (like UQ1.15), not {self.x!r}")
        if self.out.signed or self.out.int_bits > 1:
            raise ConfigError(f"output format must be UQ0.n or UQ1.n, not {self.out!r}")
        for name in ("a", "b", "c"):
            if not getattr(self, name).signed:
                raise ConfigError(f"coefficient format {name} must be signed, not {getattr(self, name)!r}")
        object.__setattr__(self, "out_rounding", Rounding.parse(self.out_rounding))
        object.__setattr__(self, "coef_rounding", Rounding.parse(self.coef_rounding))
        if self.structure not in ALL_STRUCTURES:
            raise ConfigError(f"structure must be one of {', '.join(ALL_STRUCTURES)}, not {self.structure!r}")

    def replace(self, **changes):
        return replace(self, **changes)

    # -- derived formats: the one place intermediate widths are decided ----
    @property
    def x_sat(self):
        """The input after saturation to 1.0: UQ1.f."""
        return Format(False, 1, self.x.frac_bits)

    @property
    def x2_format(self):
        return Format(False, 1, self.x2.frac_bits)

    @property
    def x3_format(self):
        return Format(False, 1, self.x3.frac_bits)

    def product_format(self, name):
        """Format of the rounded product ``pa``, ``pb`` or ``pc`` (``name`` 'a', 'b', 'c').

        ``direct``: the factor is in [0, 1], so the product's magnitude is at
        most the coefficient's; one more integer bit holds a rounding carry.
        ``horner``, ``shifted``: from :meth:`horner_formats`. ``exact`` has
        no products; it gets the ``direct`` rule (nothing uses it).
        """
        if name not in ("a", "b", "c"):
            raise ConfigError(f"product name must be 'a', 'b' or 'c', not {name!r}")
        if self.structure in HORNER_STRUCTURES:
            return self.horner_formats()["p" + name]
        coef = getattr(self, name)
        step = getattr(self, "p" + name)
        return Format(True, coef.int_bits + 1, step.frac_bits)

    def factor(self, name):
        """The factor each coefficient's product multiplies: (format, step name).

        ``direct``: ``a`` the cube, ``b`` the square, ``c`` the input.
        ``horner``: the input ``x`` for all three; ``shifted``: ``z``.
        """
        if self.structure == "horner":
            return self.x_sat, "x"
        if self.structure == "shifted":
            return self.z_format, "z"
        return {"a": (self.x3_format, "x3"), "b": (self.x2_format, "x2"), "c": (self.x_sat, "x")}[name]

    @property
    def z_format(self):
        """``z = min((1 - x) 2^k, 1)`` of the shifted structure: UQ1.xf (exact)."""
        return Format(False, 1, self.x.frac_bits)

    @property
    def shift_width(self):
        """Bits of the shifted structure's per-material shift ``k`` (``0 .. xf``)."""
        return max(1, self.x.frac_bits.bit_length())

    def horner_formats(self):
        """The formats of the steps of the ``horner`` and ``shifted`` structures.

        Keys ``pa, ua, pb, ub, pc, sum``: ``pa = round(a t)``, ``ua = pa + b``,
        ``pb = round(ua t)``, ``ub = pb + c``, ``pc = round(ub t)``, ``sum = pc``
        (``horner``) or ``1 + pc`` (``shifted``), with ``t`` in [0, 1].

        Each is the narrowest signed format with the step's fractional bits
        that holds the step's value interval, tracked from the coefficient
        formats' ranges (``docs/fixed-point.md``, "Derived widths of the
        Horner structures"): a product of ``[lo, hi]`` with a factor in
        [0, 1] lies in ``[min(lo, 0), max(hi, 0)]``, rounded outwards to the
        step's grid; an exact sum adds the intervals.
        """
        if self.structure not in HORNER_STRUCTURES:
            raise ConfigError(f"horner_formats() is for structures {', '.join(HORNER_STRUCTURES)}, "
                              f"not {self.structure!r}")
        return dict(_horner_formats(self))

    @property
    def sum_format(self):
        """The exact value that is clamped to [0, 1].

        ``direct``: the sum of the three products, aligned to the finest of
        them. ``horner``, ``shifted``: :meth:`horner_formats` ``["sum"]``.
        ``exact``: ``x`` or ``x^2`` before the output rounding, ``UQ1.(2 xf)``.
        """
        if self.structure in HORNER_STRUCTURES:
            return self.horner_formats()["sum"]
        if self.structure == "exact":
            return Format(False, 1, 2 * self.x.frac_bits)
        frac = max(self.pa.frac_bits, self.pb.frac_bits, self.pc.frac_bits)
        int_bits = max(self.product_format(n).int_bits for n in "abc") + 2
        return Format(True, int_bits, frac)

    @property
    def clamped_format(self):
        """The sum after the clamp to [0, 1]."""
        return Format(False, 1, self.sum_format.frac_bits)

    @property
    def full_scale(self):
        """The output code for 1.0: 1.0 itself, or the largest code for UQ0.n."""
        return min(self.out.one, self.out.max_code)

    def raw_bits(self):
        """Bits (including sign) of each exact intermediate before it is rounded.

        Keys are the step names (the multipliers of the RTL, plus ``"sum"``
        and, for ``shifted``, ``"z"``: ``(1 - x) << k`` before its
        saturation). Used to refuse int64 evaluation, and by the RTL to size
        its operators.
        """
        xs = self.x_sat.width
        if self.structure == "exact":
            return {"x*x": 2 * xs}
        if self.structure in HORNER_STRUCTURES:
            f = self.horner_formats()
            t, tw = self.factor("a")[1], self.factor("a")[0].width
            bits = {"z": xs + self.x.frac_bits} if self.structure == "shifted" else {}
            bits[f"a*{t}"] = self.a.width + tw
            bits[f"ua*{t}"] = f["ua"].width + tw
            bits[f"ub*{t}"] = f["ub"].width + tw
            bits["sum"] = f["sum"].width
            return bits
        bits = {
            "x*x": 2 * xs,
            "x2*x": self.x2_format.width + xs,
        }
        for n in "abc":
            fmt, factor = self.factor(n)
            bits[f"{n}*{factor}"] = getattr(self, n).width + fmt.width
        bits["sum"] = self.sum_format.width
        return bits

    def describe(self):
        """A JSON-ready dictionary of the whole configuration."""
        if self.structure == "direct":
            d = {
                "structure": self.structure,
                "x": repr(self.x), "x_saturates_to_one": True,
                "x2": {"format": repr(self.x2_format), "rounding": self.x2.rounding.value},
                "x3": {"format": repr(self.x3_format), "rounding": self.x3.rounding.value},
            }
            for n in "abc":
                d[n] = repr(getattr(self, n))
                step = getattr(self, "p" + n)
                d["p" + n] = {"format": repr(self.product_format(n)), "rounding": step.rounding.value}
        elif self.structure in HORNER_STRUCTURES:
            f = self.horner_formats()
            t = "x" if self.structure == "horner" else "z"
            d = {"structure": self.structure, "x": repr(self.x), "x_saturates_to_one": True}
            if self.structure == "shifted":
                d["z"] = {"format": repr(self.z_format),
                          "value": "min((1 - x) * 2^shift, 1), exact; shift is the material's ROM field"}
                d["coefficients"] = {"a": "q3", "b": "q2", "c": "q1"}
            for n, acc in (("a", None), ("b", "ua"), ("c", "ub")):
                d[n] = repr(getattr(self, n))
                step = getattr(self, "p" + n)
                operand = n if acc is None else acc
                d["p" + n] = {"format": repr(f["p" + n]), "rounding": step.rounding.value,
                              "value": f"{operand} * {t}"}
                if acc is not None:
                    d[acc] = {"format": repr(f[acc]), "value": f"p{chr(ord(n) - 1)} + {n}, exact"}
            d["sum_value"] = "pc" if self.structure == "horner" else "1 + pc"
        else:
            d = {"structure": self.structure, "x": repr(self.x), "x_saturates_to_one": True,
                 "value": "x or x*x (the material's square bit), exact before the output rounding"}
        d.update({
            "sum": repr(self.sum_format),
            "clamp": [0, 1] if self.structure != "exact" else None,
            "out": repr(self.out), "out_rounding": self.out_rounding.value,
            "full_scale": self.full_scale,
            "coef_rounding": self.coef_rounding.value,
            "cutoff": "output 0 when the saturated input code is below the material's cutoff code",
        })
        return d


def _grid(lo, hi, frac):
    """The interval ``[lo, hi]`` (Fractions) rounded outwards to ``frac`` bits, as codes."""
    return floor(lo * (1 << frac)), ceil(hi * (1 << frac))


@lru_cache(maxsize=256)
def _horner_formats(cfg):
    """The interval derivation of :meth:`DatapathConfig.horner_formats`."""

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
    if cfg.structure == "shifted":
        out["sum"], _ = add(iv, cfg.pc.frac_bits, (Fraction(1), Fraction(1)), 0)
    else:
        out["sum"] = out["pc"]
    return out
