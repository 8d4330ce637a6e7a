"""Fixed-point rounding on Amaranth values.

The hardware counterpart of :func:`cubispec.model.fixedpoint.shift_round`: the
same three rounding modes (:class:`~cubispec.model.fixedpoint.Rounding`), built
from a constant shift, one adder and a slice. Nothing here decides a width or a
rounding mode: callers pass the formats and the :class:`Rounding` of the
:class:`~cubispec.model.datapath.DatapathConfig`, and :func:`fit` only
reinterprets a value in a format that the configuration proves large enough.
"""

from amaranth.hdl import Cat, Const, Mux, Value, signed, unsigned

from ..model.errors import ConfigError
from ..model.fixedpoint import Format, Rounding

__all__ = ["shift_round", "fit", "round_to", "round_window", "align", "clamp"]


def _check_shift(shift):
    if not isinstance(shift, int) or isinstance(shift, bool):
        raise ConfigError(f"shift must be an integer, not {shift!r}")


def shift_round(value, shift, rounding):
    """``value / 2**shift`` rounded by ``rounding``, as an Amaranth value.

    Parameters
    ----------
    value : Value-like
        A signed or unsigned integer code.
    shift : int
        Fractional bits removed. ``shift <= 0`` is an exact left shift.
    rounding : Rounding or str
        ``floor`` drops the bits; ``half_up`` adds half an ulp of the result
        first; ``half_even`` adds half an ulp less one, plus the least
        significant bit kept (so that an exact tie rounds up only from an odd
        result), which is :func:`~cubispec.model.fixedpoint.shift_round`'s
        rule in one adder.

    Returns
    -------
    Value
        Of the natural Amaranth width of the operation (never truncated), with
        the signedness of ``value``; use :func:`fit` to bring it into the
        format the configuration gives it.
    """
    value = Value.cast(value)
    _check_shift(shift)
    rounding = Rounding.parse(rounding)
    if shift <= 0:
        return value.shift_left(-shift)
    if rounding is Rounding.FLOOR:
        return value.shift_right(shift)
    half = 1 << (shift - 1)
    if rounding is Rounding.HALF_UP:
        return (value + Const(half, shift)).shift_right(shift)
    # HALF_EVEN: floor((v + half - 1 + q0) / 2**shift), q0 the LSB of floor(v / 2**shift).
    kept = value.shift_right(shift)
    q0 = kept[0] if len(kept) else Const(0, 1)
    return (value + Const(half - 1, shift) + q0).shift_right(shift)


def fit(value, fmt):
    """``value`` as a code of ``fmt``: its low ``fmt.width`` bits (or all of
    them, sign- or zero-extended), with the signedness of ``fmt``.

    Dropping high bits is exact only when the configuration proves that the
    value fits ``fmt``; every caller in ``hw`` uses a format derived for that
    purpose by :class:`~cubispec.model.datapath.DatapathConfig`.
    """
    value = Value.cast(value)
    if not isinstance(fmt, Format):
        raise ConfigError(f"fmt must be a Format, not {fmt!r}")
    width = fmt.width
    if len(value) >= width:
        bits = value[:width]
    elif value.shape().signed:
        bits = Cat(value, value[-1].replicate(width - len(value)))
    else:
        bits = Cat(value, Const(0, width - len(value)))
    return bits.as_signed() if fmt.signed else bits.as_unsigned()


def round_to(value, frac_bits, fmt, rounding):
    """A code with ``frac_bits`` fractional bits, rounded by ``rounding`` to
    ``fmt.frac_bits`` and fitted to ``fmt``."""
    if not isinstance(fmt, Format):
        raise ConfigError(f"fmt must be a Format, not {fmt!r}")
    return fit(shift_round(value, frac_bits - fmt.frac_bits, rounding), fmt)


def round_window(value, frac_bits, fmt, rounding):
    """The bits of ``value`` that decide :func:`round_to`, and their fractional bits.

    ``round_to(value, frac_bits, fmt, rounding)`` depends only on bits ``lo ..
    hi - 1`` of ``value``: bits above ``shift + fmt.width`` (``shift =
    frac_bits - fmt.frac_bits``) only change bits that :func:`fit` drops (an
    adder's low result bits depend only on its operands' low bits), and bits
    below ``shift`` (``floor``) or ``shift - 1`` (``half_up``) never reach the
    kept part; ``half_even`` needs all low bits (their being all zero makes a
    tie). A pipeline register that holds only this window holds no bit that
    is not used.

    Returns
    -------
    (Value, int)
        The window (signed when ``value`` is) and its fractional bits ``frac_bits - lo``;
        ``round_to(window, frac_bits - lo, fmt, rounding)`` equals ``round_to(value, frac_bits, fmt, rounding)``.
    """
    value = Value.cast(value)
    _check_shift(frac_bits)
    if not isinstance(fmt, Format):
        raise ConfigError(f"fmt must be a Format, not {fmt!r}")
    rounding = Rounding.parse(rounding)
    shift = frac_bits - fmt.frac_bits
    if shift <= 0:
        lo, hi = 0, fmt.width + shift
    elif rounding is Rounding.FLOOR:
        lo, hi = shift, shift + fmt.width
    elif rounding is Rounding.HALF_UP:
        lo, hi = shift - 1, shift + fmt.width
    else:
        lo, hi = 0, shift + fmt.width
    # Keeping more bits than needed is always exact; keep at least one, and
    # the sign when the window reaches the top of a signed value.
    hi = max(1, min(hi, len(value)))
    lo = max(0, min(lo, hi - 1))
    window = value[lo:hi]
    if value.shape().signed:
        window = window.as_signed()
    return window, frac_bits - lo


def align(value, frac_bits, fmt):
    """An exact code with ``frac_bits`` fractional bits, brought to the (at
    least as fine) ``fmt`` by a left shift, fitted to ``fmt``."""
    if not isinstance(fmt, Format):
        raise ConfigError(f"fmt must be a Format, not {fmt!r}")
    if fmt.frac_bits < frac_bits:
        raise ConfigError(f"aligning drops no bits: the target format must have at least "
                          f"{frac_bits} fractional bits, not {fmt!r}")
    return fit(Value.cast(value).shift_left(fmt.frac_bits - frac_bits), fmt)


def clamp(value, lo, hi, fmt, *, low=True, high=True):
    """``min(max(value, lo), hi)`` for integer codes ``lo <= hi``, fitted to ``fmt``
    (which must hold ``lo`` and ``hi``).

    The comparisons see all of ``value``; the selected data is ``value``
    already fitted to ``fmt`` (exact whenever it is selected). A bound that
    the shape of ``value`` already guarantees (``lo <= 0`` for an unsigned
    value, ``hi`` at or above its largest code) builds no comparator.
    ``low=False`` (``high=False``) builds no comparator for that side either:
    for a side the configuration proves can never act
    (:func:`~cubispec.model.golden.idle_steps`); the result is then ``value``
    fitted to ``fmt`` on that side, exact only under that proof.
    """
    value = Value.cast(value)
    if not (isinstance(lo, int) and isinstance(hi, int) and lo <= hi):
        raise ConfigError(f"clamp bounds must be integers lo <= hi, not {lo!r}, {hi!r}")
    if not isinstance(fmt, Format) or not (fmt.fits(lo) and fmt.fits(hi)):
        raise ConfigError(f"fmt must be a Format holding {lo} and {hi}, not {fmt!r}")
    shape = value.shape()
    v_min = -(1 << (shape.width - 1)) if shape.signed else 0
    v_max = (1 << (shape.width - 1)) - 1 if shape.signed else (1 << shape.width) - 1
    const_shape = signed(fmt.width) if fmt.signed else unsigned(fmt.width)
    result = fit(value, fmt)
    if high and hi < v_max:
        result = Mux(value > hi, Const(hi, const_shape), result)
    if low and lo > v_min:
        result = Mux(value < lo, Const(lo, const_shape), result)
    return fit(result, fmt)
