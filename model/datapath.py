"""The datapath configuration: every width and rounding rule of the unit.

One :class:`DatapathConfig` drives the golden model (``model/golden.py``) and
the RTL (``hw/``). ``docs/fixed-point.md`` states the semantics step by step;
the derived formats below are the only place intermediate widths are decided.
"""

from dataclasses import dataclass, field, replace

from .errors import ConfigError
from .fixedpoint import Format, Rounding

__all__ = ["Step", "DatapathConfig", "STRUCTURES"]

STRUCTURES = ("direct",)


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
    """Formats and rounding of every step of the direct-form unit.

    Parameters
    ----------
    x : Format
        The input ``x = cos gamma``; unsigned, at least 1 integer bit so that
        1.0 is a code. Codes above 1.0 saturate to 1.0.
    x2, x3 : Step
        ``x2 = round(x * x)``, ``x3 = round(x2 * x)``, both unsigned in [0, 1].
    a, b, c : Format
        Signed coefficient formats.
    pa, pb, pc : Step
        The products ``a * x3``, ``b * x2``, ``c * x``, each rounded.
    out : Format
        Unsigned output. The clamped sum (in [0, 1]) is rounded with
        ``out_rounding`` and saturated to ``out.max_code``.
    coef_rounding : Rounding
        How the float coefficients become codes (``quantize.py``).
    structure : str
        ``"direct"``: the paper's 5 multiplies and 2 adds.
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
        if self.structure not in STRUCTURES:
            raise ConfigError(f"structure must be one of {', '.join(STRUCTURES)}, not {self.structure!r}")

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
        """Format of the rounded product of coefficient ``name`` ('a', 'b', 'c').

        The factor is in [0, 1], so the product's magnitude is at most the
        coefficient's; one more integer bit holds a rounding carry.
        """
        coef = getattr(self, name)
        step = getattr(self, "p" + name)
        return Format(True, coef.int_bits + 1, step.frac_bits)

    def factor(self, name):
        """The power of x each coefficient multiplies: (format, step name)."""
        return {"a": (self.x3_format, "x3"), "b": (self.x2_format, "x2"), "c": (self.x_sat, "x")}[name]

    @property
    def sum_format(self):
        """The exact sum of the three products, aligned to the finest of them."""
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

        Used to refuse int64 evaluation, and by the RTL to size its operators.
        """
        xs = self.x_sat.width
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
        d.update({
            "sum": repr(self.sum_format),
            "clamp": [0, 1],
            "out": repr(self.out), "out_rounding": self.out_rounding.value,
            "full_scale": self.full_scale,
            "coef_rounding": self.coef_rounding.value,
            "cutoff": "output 0 when the saturated input code is below the material's cutoff code",
        })
        return d
