"""From float cubics to ROM codes in a :class:`DatapathConfig`."""

from fractions import Fraction
from math import ceil

from .datapath import DatapathConfig
from .errors import ConfigError
from .fixedpoint import Format, Overflow
from .golden import evaluate_exact
from .rom import MaterialCodes, Rom

__all__ = ["coefficient_formats", "quantize", "build_rom"]

MAX_ADJUST = 8


def coefficient_formats(cubics, frac_bits, rounding, int_bits=None):
    """Formats for ``a``, ``b``, ``c`` with ``frac_bits`` fractional bits.

    With ``int_bits=None`` each gets the fewest integer bits that hold every
    material's code, plus one ulp of head-room for the full-scale adjustment
    of ``c``. Otherwise ``int_bits`` is used as given and a coefficient that
    does not fit is a :class:`ConfigError`.
    """
    formats = {}
    for name in "abc":
        if int_bits is not None:
            formats[name] = Format(True, int_bits, frac_bits)
            continue
        probe = Format(True, 64, frac_bits)
        codes = [probe.quantize(getattr(cu, name), rounding, what=f"coefficient {name}") for cu in cubics]
        formats[name] = Format.for_range(min(codes) - 2, max(codes) + 2, frac_bits)
    return formats


def quantize(cubic, cfg, name):
    """The codes of one material, with ``x = 1.0`` giving exactly full scale.

    Coefficients are rounded by ``cfg.coef_rounding``; the cutoff code is the
    smallest input code whose value is ``>= cubic.cutoff``. If the rounded
    coefficients miss full scale at ``x = 1.0``, ``c`` is raised by the
    fewest ulps that reach it (recorded in ``adjust``).
    """
    codes = {}
    for coef in "abc":
        codes[coef] = getattr(cfg, coef).quantize(getattr(cubic, coef), cfg.coef_rounding, Overflow.ERROR,
                                                  what=f"material {name!r}: coefficient {coef}")
    cutoff = ceil(Fraction(cubic.cutoff) * cfg.x_sat.one)
    mat = MaterialCodes(name, cubic.n, codes["a"], codes["b"], codes["c"], cutoff)
    one = cfg.x_sat.one
    # Rounding three coefficients and three products can miss 1.0 by a few
    # ulps of the coarsest of them; more means the fit itself is not f(1) = 1.
    coarsest = cfg.c.frac_bits - min(cfg.c.frac_bits, cfg.pc.frac_bits, cfg.out.frac_bits)
    for adjust in range(MAX_ADJUST << coarsest):
        trial = MaterialCodes(name, cubic.n, mat.a, mat.b, mat.c + adjust, cutoff, adjust)
        if not cfg.c.fits(trial.c):
            break
        if evaluate_exact(cfg, Rom(cfg, [trial]), 0, one) == cfg.full_scale:
            return trial
    raise ConfigError(f"material {name!r}: x = 1.0 does not give full scale within {MAX_ADJUST} ulps of c "
                      f"(a + b + c = {cubic.a + cubic.b + cubic.c:.6g}, expected 1)")


def build_rom(cfg, named_cubics):
    """A :class:`Rom` of ``[(name, cubic), ...]`` in ``cfg``."""
    if not isinstance(cfg, DatapathConfig):
        raise ConfigError(f"cfg must be a DatapathConfig, not {cfg!r}")
    return Rom(cfg, [quantize(cu, cfg, name) for name, cu in named_cubics])
