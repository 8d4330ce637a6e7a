"""The bit-accurate golden model of the unit.

Two paths compute the same output codes from (material index, x code):

* :func:`evaluate` - vectorised numpy int64, for sweeps and exhaustive checks.
  It refuses a configuration whose intermediates could leave int64.
* :func:`evaluate_exact` - Python ints of any width, one vector at a time,
  each rounding by ``divmod`` (:func:`div_round`), independent of the
  shift-and-mask code of the numpy path. The tests prove both against exact
  rationals; this path is the oracle for the numpy path and the RTL.

Both follow ``docs/fixed-point.md`` step by step.
"""

import numpy as np

from .errors import ConfigError
from .fixedpoint import rescale, shift_round

__all__ = ["evaluate", "evaluate_exact", "check_int64"]

INT64_BITS = 63  # magnitude bits available in int64, one kept for rounding carries


def check_int64(cfg):
    """Raise :class:`ConfigError` naming the first step whose exact
    intermediate could exceed int64."""
    for step, bits in cfg.raw_bits().items():
        if bits > INT64_BITS:
            raise ConfigError(f"the numpy golden model cannot hold step {step!r} of {cfg.structure} "
                              f"form in int64 ({bits} bits > {INT64_BITS}); use the exact path")


def _as_arrays(rom, material, x):
    x = np.asarray(x, dtype=np.int64)
    material = np.broadcast_to(np.asarray(material, dtype=np.int64), x.shape)
    if x.size and (x.min() < 0):
        raise ConfigError(f"x codes must be >= 0, not {int(x.min())}")
    if material.size and (material.min() < 0 or material.max() >= len(rom)):
        bad = int(material.min() if material.min() < 0 else material.max())
        raise ConfigError(f"material index must be in 0 .. {len(rom) - 1}, not {bad}")
    return material, x


def evaluate(cfg, rom, material, x):
    """Output codes of the unit, vectorised.

    Parameters
    ----------
    cfg : DatapathConfig
    rom : Rom
        The materials' codes (``model/rom.py``).
    material : int or array of int
        ROM index per input (broadcast against ``x``).
    x : array of int
        Input codes in ``cfg.x``; codes above 1.0 saturate to 1.0.

    Returns
    -------
    numpy.ndarray of int64
    """
    check_int64(cfg)
    if x is not None and np.any(np.asarray(x) > cfg.x.max_code):
        raise ConfigError(f"x codes must be <= {cfg.x.max_code} for {cfg.x!r}, not {int(np.max(x))}")
    material, x = _as_arrays(rom, material, x)
    table = rom.table()  # columns a, b, c, cutoff
    a, b, c, cutoff = (table[material, i] for i in range(4))

    xf = cfg.x.frac_bits
    xs = np.minimum(x, np.int64(cfg.x_sat.one))
    x2 = shift_round(xs * xs, 2 * xf - cfg.x2.frac_bits, cfg.x2.rounding)
    x3 = shift_round(x2 * xs, cfg.x2.frac_bits + xf - cfg.x3.frac_bits, cfg.x3.rounding)

    s = cfg.sum_format.frac_bits
    total = np.zeros_like(xs)
    for coef, factor, name in ((a, x3, "a"), (b, x2, "b"), (c, xs, "c")):
        step = getattr(cfg, "p" + name)
        fmt, _ = cfg.factor(name)
        p = shift_round(coef * factor, getattr(cfg, name).frac_bits + fmt.frac_bits - step.frac_bits,
                        step.rounding)
        total = total + (p << (s - step.frac_bits))

    clamped = np.clip(total, 0, np.int64(1) << s)
    y = shift_round(clamped, s - cfg.out.frac_bits, cfg.out_rounding)
    y = np.minimum(y, np.int64(cfg.out.max_code))
    return np.where(xs < cutoff, np.int64(0), y)


def evaluate_exact(cfg, rom, material, x):
    """The same as :func:`evaluate`, one vector at a time in exact arithmetic.

    ``material`` and ``x`` are ints or sequences of ints; returns an int or a
    list of ints. No width limit.
    """
    if isinstance(x, (int, np.integer)):
        return _exact_one(cfg, rom.codes(int(material)), int(x))
    x = [int(v) for v in x]
    if isinstance(material, (int, np.integer)):
        material = [int(material)] * len(x)
    return [_exact_one(cfg, rom.codes(int(m)), v) for m, v in zip(material, x)]


def _exact_one(cfg, codes, x):
    if not 0 <= x <= cfg.x.max_code:
        raise ConfigError(f"x code must be in 0 .. {cfg.x.max_code} for {cfg.x!r}, not {x}")
    xf, x2f, x3f = cfg.x.frac_bits, cfg.x2.frac_bits, cfg.x3.frac_bits
    xs = min(x, cfg.x_sat.one)
    x2 = rescale(xs * xs, 2 * xf, x2f, cfg.x2.rounding)
    x3 = rescale(x2 * xs, x2f + xf, x3f, cfg.x3.rounding)

    s = cfg.sum_format.frac_bits
    total = 0
    for code, factor, ffrac, name in ((codes.a, x3, x3f, "a"), (codes.b, x2, x2f, "b"), (codes.c, xs, xf, "c")):
        st = getattr(cfg, "p" + name)
        p = rescale(code * factor, getattr(cfg, name).frac_bits + ffrac, st.frac_bits, st.rounding)
        total += p * (1 << (s - st.frac_bits))

    clamped = min(max(total, 0), 1 << s)
    y = min(rescale(clamped, s, cfg.out.frac_bits, cfg.out_rounding), cfg.out.max_code)
    return 0 if xs < codes.cutoff else y
