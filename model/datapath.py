"""The datapath configuration: every width and rounding rule of the unit.

One :class:`DatapathConfig` drives the golden model (``model/golden.py``) and
the RTL (``hw/``). ``docs/fixed-point.md`` states the semantics step by step.
The formats every structure shares are derived here; those of each structure
(products, sum, raw bits) by its :class:`~cubispec.model.structures.Structure`
(:attr:`DatapathConfig.plugin`): those are the only places intermediate
widths are decided.
"""

from dataclasses import dataclass, replace

from . import structures
from .errors import ConfigError
from .fixedpoint import Format, Rounding

__all__ = ["Step", "DatapathConfig", "STRUCTURES", "ALL_STRUCTURES", "MAX_SEGMENTS"]

#: The most segments per material of the ``segmented`` structure
#: (``segments``, a power of two).
MAX_SEGMENTS = 1024

#: The evaluation structures the width search tries for any materials, in
#: registry order (:data:`cubispec.model.structures.SEARCHED`):
#: ``direct`` the paper's 5 multiplies; ``horner`` ``((a x + b) x + c) x``;
#: ``shifted`` ``1 + q1 z + q2 z^2 + q3 z^3`` in ``z = (1 - x) 2^k``. A
#: scene may also select ``segmented``
#: (:data:`cubispec.model.structures.SELECTABLE`).
STRUCTURES = structures.SEARCHED

#: Every structure a :class:`DatapathConfig` accepts
#: (:data:`cubispec.model.structures.NAMES`): :data:`STRUCTURES` and
#: ``exact`` (``y = x`` or ``y = x^2`` per material), which only materials
#: with n = 1 or 2 can use; a scene of such materials resolves to it
#: (``quantize.resolve_structure``).
ALL_STRUCTURES = structures.NAMES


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
        A name of the structure registry (:mod:`cubispec.model.structures`,
        whose :class:`~cubispec.model.structures.Structure` is
        :attr:`plugin`): :data:`STRUCTURES` or ``"exact"``. ``"direct"``: the paper's 5 multiplies
        and 2 adds; ``"horner"``: 3 multiplies, 2 adds; ``"shifted"``: a
        shift, 3 multiplies, 3 adds, coefficients O(1) at any ``n``;
        ``"exact"``: ``y = x`` or ``y = x*x`` per material, one multiplier
        at most; ``"segmented"``: a cubic per segment of ``z = (1 - x) 2^k``
        and per material, from a table.
    segments : int
        ``segmented`` only (1 in the others): the segments per material, a
        power of two up to :data:`MAX_SEGMENTS`.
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
    segments: int = 1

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
        structures.get(self.structure)
        S = self.segments
        if not isinstance(S, int) or isinstance(S, bool) or S < 1 or S & (S - 1) or S > MAX_SEGMENTS:
            raise ConfigError(f"segments must be a power of two in 1 .. {MAX_SEGMENTS}, not {S!r}")
        if S != 1 and self.structure != "segmented":
            raise ConfigError(f"segments = {S} is only for the segmented structure, not {self.structure!r}")
        if S.bit_length() - 1 > self.x.frac_bits:
            raise ConfigError(f"segments = {S} needs at least {S.bit_length() - 1} input fractional bits, "
                              f"not {self.x.frac_bits}")

    def replace(self, **changes):
        return replace(self, **changes)

    # -- derived formats: the shared ones here, the structure's by its plugin ----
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

    @property
    def plugin(self):
        """The :class:`~cubispec.model.structures.Structure` named by
        :attr:`structure`: its formats, ROM fields, quantization, golden
        arithmetic and datapath."""
        return structures.get(self.structure)

    def product_format(self, name):
        """Format of the rounded product ``pa``, ``pb`` or ``pc`` (``name`` 'a', 'b', 'c').

        ``direct``: the factor is in [0, 1], so the product's magnitude is at
        most the coefficient's; one more integer bit holds a rounding carry.
        ``horner``, ``shifted``: from :meth:`horner_formats`. ``exact`` has
        no products; it gets the ``direct`` rule (nothing builds it).
        """
        if name not in ("a", "b", "c"):
            raise ConfigError(f"product name must be 'a', 'b' or 'c', not {name!r}")
        return self.plugin.product_format(self, name)

    def factor(self, name):
        """The factor each coefficient's product multiplies: (format, step name).

        ``direct``: ``a`` the cube, ``b`` the square, ``c`` the input.
        ``horner``: the input ``x`` for all three; ``shifted``: ``z``.
        """
        return self.plugin.factor(self, name)

    def horner_formats(self):
        """The formats of the steps of the ``horner`` and ``shifted`` structures.

        Keys ``pa, ua, pb, ub, pc, sum``: ``pa = round(a t)``, ``ua = pa + b``,
        ``pb = round(ua t)``, ``ub = pb + c``, ``pc = round(ub t)``, ``sum = pc``
        (``horner``) or ``1 + pc`` (``shifted``), with ``t`` in [0, 1]
        (:meth:`cubispec.model.structures.horner.Horner.horner_formats`).
        A :class:`ConfigError` for the other structures.
        """
        return self.plugin.horner_formats(self)

    @property
    def sum_format(self):
        """The exact value that is clamped to [0, 1].

        ``direct``: the sum of the three products, aligned to the finest of
        them. ``horner``, ``shifted``: :meth:`horner_formats` ``["sum"]``.
        ``exact``: ``x`` or ``x^2`` before the output rounding, ``UQ1.(2 xf)``.
        """
        return self.plugin.sum_format(self)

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
        return self.plugin.raw_bits(self)

    def describe(self):
        """A JSON-ready dictionary of the whole configuration."""
        d = self.plugin.describe(self)
        d.update({
            "sum": repr(self.sum_format),
            "clamp": [0, 1] if self.plugin.clamped else None,
            "out": repr(self.out), "out_rounding": self.out_rounding.value,
            "full_scale": self.full_scale,
            "coef_rounding": self.coef_rounding.value,
            "cutoff": "output 0 when the saturated input code is below the material's cutoff code",
        })
        return d
