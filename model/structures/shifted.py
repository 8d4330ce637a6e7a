"""``shifted``: ``1 + q1 z + q2 z^2 + q3 z^3`` in ``z = (1 - x) 2^k``.

``docs/fixed-point.md``, "The shifted basis, step by step": the Horner steps
(:class:`~.horner.Horner`) in ``t = z`` and ``s = 1 + pc``; per material the
ROM holds ``q3, q2, q1`` in the coefficient fields and the shift ``k``. The
coefficients are O(1) at any ``n``, and ``z = 0`` at ``x = 1.0`` gives full
scale with no adjust.
"""

from fractions import Fraction

import numpy as np

from ..errors import ConfigError
from ..fixedpoint import Format
from ..golden import evaluate_exact
from ..rom import MaterialCodes, Rom
from .base import coefficient_codes, column, cutoff_code
from .horner import Horner

__all__ = ["Shifted", "SHIFTED", "shift_for_cutoff", "shifted_basis", "shifted_coefficients"]


def shift_for_cutoff(cutoff, frac_bits):
    """The shifted structure's ``k`` for cutoff code ``cutoff`` of an input with
    ``frac_bits`` fractional bits: the largest ``k`` in ``0 .. frac_bits`` with
    ``(2^frac_bits - cutoff) 2^k <= 2^frac_bits``, so that ``z <= 1`` at and
    above the cutoff. Cutoff 0 gives ``k = 0`` (``z = 1 - x``)."""
    one = 1 << frac_bits
    if not 0 <= cutoff <= one:
        raise ConfigError(f"cutoff code must be in 0 .. {one}, not {cutoff!r}")
    k = 0
    while k < frac_bits and (one - cutoff) << (k + 1) <= one:
        k += 1
    return k


def shifted_basis(cubic, x_format):
    """The exact coefficients of ``cubic`` in the shifted basis.

    With ``w = 1 - x``, ``a x^3 + b x^2 + c x = (a + b + c) + p1 w + p2 w^2 +
    p3 w^3``, ``p1 = -(3a + 2b + c)``, ``p2 = 3a + b``, ``p3 = -a`` (exact,
    in Fractions of the float coefficients); with ``z = w 2^k``,
    ``q_j = p_j / 2^(j k)``. The constant ``a + b + c`` (1 up to the float
    fit's rounding) is replaced by exactly 1: the unit's ``f(1) = 1``.

    Returns
    -------
    dict
        ``q1, q2, q3`` (Fractions), ``shift`` (``k``, from the cutoff code by
        :func:`shift_for_cutoff`) and ``cutoff`` (the code).
    """
    cutoff = cutoff_code(cubic, x_format)
    k = shift_for_cutoff(cutoff, x_format.frac_bits)
    q1, q2, q3 = shifted_coefficients(cubic.a, cubic.b, cubic.c, k)
    return {"q1": q1, "q2": q2, "q3": q3, "shift": k, "cutoff": cutoff}


def shifted_coefficients(a, b, c, k):
    """``(q1, q2, q3)``, exact Fractions: ``a x^3 + b x^2 + c x = (a + b + c)
    + q1 z + q2 z^2 + q3 z^3`` with ``z = (1 - x) 2^k``, i.e. ``q1 = -(3a + 2b
    + c) / 2^k``, ``q2 = (3a + b) / 2^2k``, ``q3 = -a / 2^3k`` (``a, b, c``
    converted exactly: floats, ints or Fractions)."""
    a, b, c = (v if isinstance(v, Fraction) else Fraction(v) for v in (a, b, c))
    return (-(3 * a + 2 * b + c) / (1 << k), (3 * a + b) / (1 << (2 * k)), -a / (1 << (3 * k)))


def _coded(q):
    """The values the coefficient fields hold: ``a`` the cube's ``q3``, ``b`` ``q2``, ``c`` ``q1``."""
    return {"a": q["q3"], "b": q["q2"], "c": q["q1"]}


class Shifted(Horner):
    """The shifted basis: the Horner steps in ``t = z = min((1 - x) 2^k, 1)``, plus 1."""

    name = "shifted"
    docs = "docs/fixed-point.md#the-shifted-basis-step-by-step"
    formula = "y = clamp(1 + q1 z + q2 z^2 + q3 z^3), z = (1 - x) 2^k"
    title = "shifted basis"
    t_name = "z"
    plus_one = True
    prunable = Horner.prunable | {"clamp_z"}

    def z_format(self, cfg):
        """``z = min((1 - x) 2^k, 1)``: UQ1.xf (exact)."""
        return Format(False, 1, cfg.x.frac_bits)

    def shift_width(self, cfg):
        """Bits of the per-material shift ``k`` (``0 .. xf``)."""
        return max(1, cfg.x.frac_bits.bit_length())

    # -- the factor t = z -------------------------------------------------------
    def t_format(self, cfg):
        return self.z_format(cfg)

    def t_bits(self, cfg):
        # (1 - x) << k before its saturation
        return {"z": cfg.x_sat.width + cfg.x.frac_bits}

    def numpy_t(self, cfg, rom, material, xs):
        """``Z = min((one - Xs) << k, one)``."""
        one = cfg.x_sat.one
        return np.minimum((one - xs) << column(rom, "shift", material, xs), one)

    def exact_t(self, cfg, codes, xs):
        one = cfg.x_sat.one
        return min((one - xs) * (1 << codes.shift), one)

    def hw_t(self, p, A, cfg, xs, coef, plan):
        fit, Const = A.fit, A.Const
        one = cfg.x_sat.one
        d = p.op(lambda x: fit(Const(one, cfg.x_sat.width) - x, cfg.x_sat), xs, name="d")       # 1 - x, in [0, 1]
        shift = coef["shift"]
        if isinstance(shift.value, Const):
            shifted = p.wire(lambda v: v.shift_left(shift.value.value), d, name="shifted")
        else:
            shifted = p.op(lambda v, s: v << s, d, shift, name="shifted")
        # z <= 1 at every input that reaches the output unless clamp_z is kept.
        if "clamp_z" not in plan.idle:
            z = p.clamp(shifted, 0, one, self.z_format(cfg), name="z")
            return p.cut(z) if z.rank == shifted.rank else z
        return p.wire(lambda v: fit(v, self.z_format(cfg)), shifted, name="z")

    def describe_t(self, cfg):
        return {"z": {"format": repr(self.z_format(cfg)),
                      "value": "min((1 - x) * 2^shift, 1), exact; shift is the material's ROM field"},
                "coefficients": {"a": "q3", "b": "q2", "c": "q1"}}

    # -- the ROM word ---------------------------------------------------------
    def rom_fields(self, cfg):
        return {**super().rom_fields(cfg), "shift": self.shift_width(cfg)}

    def check_material(self, cfg, m):
        one = cfg.x_sat.one
        if not (isinstance(m.shift, int) and 0 <= m.shift <= cfg.x.frac_bits):
            raise ConfigError(f"material {m.name!r}: shift must be an integer in 0 .. "
                              f"{cfg.x.frac_bits}, not {m.shift!r}")
        if (one - m.cutoff) << m.shift > one:
            raise ConfigError(f"material {m.name!r}: shift {m.shift} makes z = (1 - x) 2^k exceed 1 "
                              f"at the cutoff code {m.cutoff}")

    def codes_text(self, cfg, m):
        return f"q3={m.a} q2={m.b} q1={m.c} cutoff={m.cutoff} shift={m.shift}"

    # -- from float cubics to codes ----------------------------------------------
    def coefficient_values(self, cubic, x_format):
        """``q3, q2, q1`` of :func:`shifted_basis`, which depend on the input
        format (its cutoff codes choose ``k``)."""
        if not isinstance(x_format, Format):
            raise ConfigError(f"the shifted structure's coefficient formats need the input format x, "
                              f"not {x_format!r}")
        return _coded(shifted_basis(cubic, x_format))

    def quantize(self, cubic, cfg, name):
        """``q3, q2, q1`` rounded, the shift from the cutoff code; never an adjust."""
        one = cfg.x_sat.one
        cutoff = cutoff_code(cubic, cfg.x)
        q = shifted_basis(cubic, cfg.x)
        codes = coefficient_codes(_coded(q), cfg, name)
        mat = MaterialCodes(name, cubic.n, codes["a"], codes["b"], codes["c"], cutoff, 0, q["shift"])
        if evaluate_exact(cfg, Rom(cfg, [mat]), 0, one) != cfg.full_scale:  # pragma: no cover - by construction
            raise AssertionError(f"material {name!r}: z = 0 must give exactly full scale")
        return mat

    # -- pruning ---------------------------------------------------------------------
    def proven_idle(self, cfg, rom, cut):
        """``clamp_z``: ``(one - Xs) 2^k <= one`` for every input that reaches
        the output: always when the cutoff is kept (the shift is chosen so,
        and :meth:`check_material` checks it); otherwise only when every
        ``k`` is 0."""
        return {"clamp_z"} if cut or all(m.shift == 0 for m in rom.materials) else set()


SHIFTED = Shifted()
