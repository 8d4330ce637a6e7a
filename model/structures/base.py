"""The contract of an evaluation structure, and the rules every structure shares.

A :class:`Structure` is one way of evaluating a material's cubic in fixed
point (``docs/fixed-point.md`` has one section per structure). It holds
everything that is the structure's own: its derived formats, its ROM fields,
its quantization rule, its golden arithmetic (numpy and exact), which
saturating steps its RTL may leave out, and its datapath, written against the
primitives of a schedule. A structure is stateless: every method takes the
:class:`~cubispec.model.datapath.DatapathConfig` (``cfg``) it works in, so a
structure never imports the configuration (which names it).

What the structures share is here, written once: the cutoff code, the coding
of a coefficient, the clamp to [0, 1] and the output rounding of a sum, and
the full-scale adjust of ``c``.
"""

from abc import ABC, abstractmethod
from fractions import Fraction
from math import ceil

import numpy as np

from ..errors import ConfigError
from ..fixedpoint import Format, Overflow, rescale, shift_round_into
from ..golden import evaluate_exact
from ..rom import COEFFICIENTS, MaterialCodes, Rom

__all__ = ["Structure", "COEFFICIENTS", "MAX_ADJUST", "cutoff_code", "coefficient_codes", "bounded_product_format",
           "column", "cutoff_width", "coefficient_fields", "clamp_output", "clamp_output_exact", "adjusted_codes", "wrap_format"]

#: The full-scale adjust of ``c`` gives up after this many ulps of the
#: coarsest rounding step (``docs/fixed-point.md``, "From float coefficients
#: to codes").
MAX_ADJUST = 8


def cutoff_width(cfg):
    """Bits of the ROM's cutoff field: the saturated input code (``cfg.x_sat``)."""
    return cfg.x_sat.width


def coefficient_fields(cfg):
    """``{field: width}`` of a ROM word that holds the coefficient codes
    :data:`COEFFICIENTS` in their formats, then the cutoff."""
    return {**{n: getattr(cfg, n).width for n in COEFFICIENTS}, "cutoff": cutoff_width(cfg)}


class Structure(ABC):
    """One evaluation structure: the plug-in the registry
    (:mod:`cubispec.model.structures`) holds under :attr:`name`.

    Subclasses set the class attributes below and implement every abstract
    method; the others have a default that a structure may override. Every
    method takes ``cfg``, a :class:`~cubispec.model.datapath.DatapathConfig`
    whose ``structure`` is :attr:`name`.

    Attributes
    ----------
    name : str
        The value of ``cfg.structure`` (and of a scene's
        ``datapath.structure``).
    selectable : bool
        Whether a scene may select it. ``False``: the structure is resolved
        automatically (:meth:`takes_over`).
    docs : str
        Its section of ``docs/fixed-point.md`` (the fixed-point semantics,
        step by step), as ``path#anchor``.
    formula, title : str
        What the unit computes and the structure's name in prose, for the
        Verilog header (``"y = ... to [0, 1]"``, ``"direct form"``).
    level_names : tuple of str
        The names of its multiplier levels (the ``levels`` schedule names its
        ranks after them: ``sq1 .. sqk``, ``mul1`` ...).
    clamped : bool
        The output is the clamp to [0, 1] of an exact sum
        (:meth:`numpy_sum`); ``False``: there is no sum and no clamp.
    searched : bool
        Whether the width search (``model/widths.py``) tries it
        (:data:`cubispec.model.datapath.STRUCTURES`).
    prunable : frozenset of str
        The steps of :data:`~cubispec.model.golden.PRUNABLE` its RTL has, and
        so may leave out where :func:`~cubispec.model.golden.idle_steps`
        proves them idle.
    """

    name = None
    selectable = True
    searched = True
    docs = None
    formula = None
    title = None
    level_names = ()
    clamped = True
    prunable = frozenset({"cutoff", "clamp_low", "clamp_high"})

    def __repr__(self):
        return f"<Structure {self.name}>"

    # -- derived formats ----------------------------------------------------
    @abstractmethod
    def product_format(self, cfg, name):
        """Format of the rounded product ``p<name>`` (``name`` one of ``'a'``,
        ``'b'``, ``'c'``, already checked)."""

    @abstractmethod
    def factor(self, cfg, name):
        """``(format, step name)`` of the factor that coefficient ``name``'s
        product multiplies."""

    @abstractmethod
    def sum_format(self, cfg):
        """Format of the exact value before the clamp (or, without a clamp,
        before the output rounding)."""

    @abstractmethod
    def raw_bits(self, cfg):
        """``{step: bits}`` of each exact intermediate before it is rounded:
        every multiplier of its RTL by name (``"a*x"`` ...: the datapath
        sizes its products from these, and the numpy path refuses a
        configuration beyond int64 by them), other exact steps that could be
        wide (``"z"``), and ``"sum"`` where there is one."""

    def held_formats(self, cfg):
        """``{step: Format}`` of every code the golden model holds between its
        products (their operands and rounded results), which the numpy path
        must hold in int64 beside :meth:`raw_bits`. Default: the
        coefficients, their rounded products and the sum."""
        held = {n: getattr(cfg, n) for n in COEFFICIENTS}
        held.update({"p" + n: self.product_format(cfg, n) for n in COEFFICIENTS})
        held["sum"] = self.sum_format(cfg)
        return held

    @abstractmethod
    def describe(self, cfg):
        """The structure's part of :meth:`DatapathConfig.describe`: a
        JSON-ready dictionary that starts with ``"structure"``, ``"x"`` and
        ``"x_saturates_to_one"``; the shared keys follow it."""

    def formats_text(self, cfg):
        """The formats of its own intermediate steps in one line (``"x2
        UQ1.30, x3 UQ1.30"``) for ``cubispec info``, ``summary.md`` and
        ``docs/synthesis.md``, or ``""`` when they are those of every
        structure."""
        return ""

    def horner_formats(self, cfg):
        """The formats of the steps of a structure evaluated in Horner steps
        (:class:`~cubispec.model.structures.horner.Horner`)."""
        raise ConfigError(f"horner_formats() is only for a structure evaluated in Horner steps, "
                          f"not {cfg.structure!r}")

    # -- the ROM word ---------------------------------------------------------
    @abstractmethod
    def rom_fields(self, cfg):
        """``{field: width}`` of a ROM word, in word order (LSB first;
        ``docs/fixed-point.md``, "ROM word"). The cutoff field is
        :func:`cutoff_width` wide; :data:`COEFFICIENTS` are signed, the rest
        unsigned (:func:`coefficient_fields` is the word of ``a, b, c`` and the
        cutoff)."""

    def check_material(self, cfg, m):
        """Raise :class:`ConfigError` when the codes ``m`` (a
        :class:`~cubispec.model.rom.MaterialCodes`) break a rule of the
        structure (the coefficient formats and the cutoff range are checked
        by the :class:`~cubispec.model.rom.Rom` for every structure).
        Default: no shift (only the shifted structure has one)."""
        if m.shift != 0:
            raise ConfigError(f"material {m.name!r}: shift {m.shift!r} is only for the shifted structure")

    def field_value(self, cfg, m, name):
        """The code of ROM field ``name`` of the material ``m``. Default: the
        attribute of the same name."""
        return getattr(m, name)

    @abstractmethod
    def codes_text(self, cfg, m):
        """The decoded fields of ``m`` for a line of :meth:`Rom.dump`."""

    # -- from float cubics to codes ----------------------------------------------
    def coefficient_values(self, cubic, x_format):
        """``{"a", "b", "c": value}``: what the structure codes in the
        coefficient fields for ``cubic`` (exact values: floats, ints or
        Fractions), given the input format ``x_format``. Default: the cubic's
        own coefficients."""
        return {n: getattr(cubic, n) for n in COEFFICIENTS}

    def coefficient_samples(self, cubic, x_format, segments=1, out=None):
        """Every ``{"a", "b", "c": value}`` the structure codes for ``cubic``
        (what the coefficient formats must hold), given the input and output
        formats and the segment count. Default: one,
        :meth:`coefficient_values`."""
        return [self.coefficient_values(cubic, x_format)]

    def coefficient_frac(self, name, frac_bits, segments=1):
        """The fractional bits of coefficient ``name`` for a scene's
        ``coef_frac`` of ``frac_bits``. Default: ``frac_bits``."""
        return frac_bits

    def product_frac(self, name, frac_bits, segments=1):
        """The fractional bits of product step ``name`` (``"pa"``, ``"pb"``,
        ``"pc"``) for a scene's ``product_frac`` of ``frac_bits``. Default:
        ``frac_bits``."""
        return frac_bits

    @abstractmethod
    def quantize(self, cubic, cfg, name):
        """The :class:`~cubispec.model.rom.MaterialCodes` of the material
        ``name`` (``docs/fixed-point.md``, "From float coefficients to
        codes"); :class:`ConfigError` when its cubic cannot be coded."""

    def takes_over(self, cubics):
        """For a structure that is not :attr:`selectable`: whether a scene of
        ``cubics`` (a non-empty list) is evaluated in it, whatever it
        selects. Default: never."""
        return False

    # -- golden arithmetic --------------------------------------------------------
    @abstractmethod
    def numpy_sum(self, cfg, rom, material, xs):
        """The exact sum before the clamp, with ``cfg.sum_format.frac_bits``
        fractional bits, for the saturated input codes ``xs`` of the ROM
        indices ``material`` (arrays: int64, or object arrays of Python ints,
        which the code must keep: only Python-int constants, :func:`column`),
        or ``None`` when the structure has no clamp."""

    def numpy_y(self, cfg, rom, material, xs):
        """The output codes before the cutoff. Default: the clamp and the
        output rounding of :meth:`numpy_sum` (:func:`clamp_output`)."""
        return clamp_output(cfg, self.numpy_sum(cfg, rom, material, xs))

    @abstractmethod
    def exact_sum(self, cfg, codes, xs):
        """:meth:`numpy_sum` for one saturated input code ``xs`` of the
        material ``codes``, in Python ints, each rounding by
        :func:`~cubispec.model.fixedpoint.rescale` (independent of the numpy
        path's shift-and-mask code); ``None`` without a clamp."""

    def exact_y(self, cfg, codes, xs):
        """:meth:`numpy_y` for one input code, in Python ints."""
        return clamp_output_exact(cfg, self.exact_sum(cfg, codes, xs))

    # -- pruning ---------------------------------------------------------------------
    def proven_idle(self, cfg, rom, cut):
        """The steps of :attr:`prunable` that the structure proves idle by its
        own rule, without a scan (``cut``: whether the cutoff is kept).
        Default: none."""
        return set()

    def rom_choice(self, values, stored, prune):
        """What the structure's datapath builds by the codes of its ROM:
        ``(choice, pruned)``, ``choice`` handed to :meth:`datapath` as
        ``plan.choice`` and ``pruned`` the names it adds to the unit's
        record of what it left out. ``values``: ``{field: set of codes}``
        over the materials; ``stored``: the fields the memory stores;
        ``prune``: the unit's switch. Default: ``(None, ())``."""
        return None, ()

    # -- the circuit -------------------------------------------------------------------
    @abstractmethod
    def datapath(self, p, A, cfg, xs, coef, plan):
        """The structure's arithmetic into the schedule ``p`` (a
        :class:`~cubispec.hw.schedule.Schedule`); returns the staged output
        code before its saturation and the cutoff (``hw/datapath.py`` does
        those).

        ``model`` builds no circuit, so the hardware layer passes what the
        body needs: ``A`` has Amaranth's ``Const`` and ``Mux``, the rounding
        primitives ``fit``, ``align`` and ``round_to`` of
        :mod:`cubispec.hw.arith`, ``output(p, cfg, total, plan)`` (the clamp
        to [0, 1] and the output rounding of a sum) and ``modular(plan)``
        (whether both clamp sides are pruned). ``xs`` is the saturated input,
        ``coef`` the staged ROM fields by name, ``plan`` the unit's pruning
        plan (``idle``, ``choice``)."""


# -- rules every structure shares -----------------------------------------------------

def cutoff_code(cubic, x_format):
    """The smallest saturated input code whose value is ``>= cubic.cutoff``."""
    return ceil(Fraction(cubic.cutoff) * (1 << x_format.frac_bits))


def coefficient_codes(values, cfg, name):
    """``{"a", "b", "c": code}``: ``values`` rounded to the coefficient
    formats by ``cfg.coef_rounding``; a value that does not fit is a
    :class:`ConfigError` naming the material ``name``."""
    return {coef: getattr(cfg, coef).quantize(values[coef], cfg.coef_rounding, Overflow.ERROR,
                                              what=f"material {name!r}: coefficient {coef}")
            for coef in COEFFICIENTS}


def bounded_product_format(cfg, name):
    """The product of coefficient ``name`` with a factor in [0, 1]: its
    magnitude is at most the coefficient's, one more integer bit holds a
    rounding carry."""
    coef = getattr(cfg, name)
    step = getattr(cfg, "p" + name)
    return Format(True, coef.int_bits + 1, step.frac_bits)


def column(rom, name, material, like):
    """ROM field ``name`` per element of ``material``, with the dtype of the
    array ``like`` (an object array of Python ints stays one)."""
    col = rom.column(name)
    if like.dtype == object:
        return col.astype(object)[material]
    # np.take: a faster gather than fancy indexing (same values).
    return np.take(col, material) if col.dtype == np.int64 else col[material]


def clamp_output(cfg, total):
    """The numpy path's steps after the sum: the clamp to [0, 1], the output
    rounding, the saturation to the largest code."""
    s = cfg.sum_format.frac_bits
    clamped = np.clip(total, 0, 1 << s)        # a fresh array: rounded and saturated in place
    y = shift_round_into(clamped, s - cfg.out.frac_bits, cfg.out_rounding)
    return np.minimum(y, cfg.out.max_code, out=y) if isinstance(y, np.ndarray) and y.ndim else \
        np.minimum(y, cfg.out.max_code)


def clamp_output_exact(cfg, total):
    """:func:`clamp_output` for one exact sum, in Python ints."""
    s = cfg.sum_format.frac_bits
    clamped = min(max(total, 0), 1 << s)
    return min(rescale(clamped, s, cfg.out.frac_bits, cfg.out_rounding), cfg.out.max_code)


def wrap_format(fmt):
    """The unsigned format with ``fmt``'s fractional bits and one integer bit:
    where a term of a sum known to be in [0, 1] is kept modulo 2."""
    return Format(False, 1, fmt.frac_bits)


def adjusted_codes(structure, cubic, cfg, name):
    """The codes of ``cubic`` in ``structure`` (its
    :meth:`~Structure.coefficient_values` rounded) with ``c`` raised by the
    fewest ulps that make ``x = 1.0`` give exactly full scale (recorded in
    ``adjust``): the rule of the structures whose output at 1.0 depends on
    the roundings (``direct``, ``horner``)."""
    one = cfg.x_sat.one
    cutoff = cutoff_code(cubic, cfg.x)
    codes = coefficient_codes(structure.coefficient_values(cubic, cfg.x), cfg, name)
    mat = MaterialCodes(name, cubic.n, codes["a"], codes["b"], codes["c"], cutoff)
    # Rounding three coefficients and three products can miss 1.0 by a few
    # ulps of the coarsest of them; more means the fit itself is not f(1) = 1.
    steps = (cfg.pa.frac_bits, cfg.pb.frac_bits, cfg.pc.frac_bits, cfg.out.frac_bits)
    coarsest = cfg.c.frac_bits - min(cfg.c.frac_bits, *steps)
    limit = MAX_ADJUST << coarsest

    def trial(adjust):
        return MaterialCodes(name, cubic.n, mat.a, mat.b, mat.c + adjust, cutoff, adjust)

    # The output at x = 1.0 never falls as c grows (every step from c to it is
    # monotone), so the fewest ulps that reach full scale are found by a
    # galloping search (0, 1, 3, 7, ... then bisection), among the adjusts
    # whose c still fits its format: as fast as a scan when no adjust is
    # needed, where a scan would take 2^coarsest steps when a product keeps
    # few bits.
    end = max(0, min(limit, cfg.c.max_code - mat.c + 1))

    def reaches(adjust):
        return evaluate_exact(cfg, Rom(cfg, [trial(adjust)]), 0, one) >= cfg.full_scale
    lo, step = 0, 1
    while lo < end and not reaches(lo):
        lo, step = min(end, lo + step), step * 2
    hi, lo = lo, max(0, lo - step // 2 + 1) if lo else 0
    while lo < hi:
        mid = (lo + hi) // 2
        if reaches(mid):
            hi = mid
        else:
            lo = mid + 1
    if lo < end:
        found = trial(lo)
        if evaluate_exact(cfg, Rom(cfg, [found]), 0, one) == cfg.full_scale:
            return found
    raise ConfigError(f"material {name!r}: x = 1.0 does not give full scale within {limit} ulps of c "
                      f"(a + b + c = {cubic.a + cubic.b + cubic.c:.6g}, expected 1)")
