"""Fixed-point formats and the rounding rules of the datapath.

A code is an integer; its value is ``code / 2**frac_bits``. Every rounding rule
is defined once here, as :func:`round_fraction` (the definition, on exact
rationals) and :func:`shift_round` (the implementation used by the golden
model, on Python ints and numpy int64 arrays alike). The tests prove the second
against the first.
"""

import enum
import re
from dataclasses import dataclass
from fractions import Fraction
from math import floor

import numpy as np

from .errors import ConfigError

__all__ = ["Rounding", "Overflow", "Format", "round_fraction", "shift_round", "shift_round_into", "mul_round",
           "WIDE_PRODUCT_BITS", "div_round", "rescale"]


def _parse_choice(cls, what, value):
    """``value`` as a member of enum ``cls``, by member or by its string."""
    if isinstance(value, cls):
        return value
    try:
        return cls(value)
    except ValueError:
        choices = ", ".join(repr(m.value) for m in cls)
        raise ConfigError(f"{what} must be one of {choices}, not {value!r}") from None


class Rounding(enum.Enum):
    """How a value is brought to fewer fractional bits.

    ``FLOOR``: towards minus infinity (drop the bits).
    ``HALF_UP``: to nearest, ties towards plus infinity.
    ``HALF_EVEN``: to nearest, ties to the even code.
    """

    FLOOR = "floor"
    HALF_UP = "half_up"
    HALF_EVEN = "half_even"

    @classmethod
    def parse(cls, value):
        return _parse_choice(cls, "rounding", value)

    def __repr__(self):
        return self.value


class Overflow(enum.Enum):
    """What happens when a value does not fit a format.

    ``SATURATE``: clip to the nearest representable code.
    ``ERROR``: raise :class:`ConfigError`. There is no wrapping mode.
    """

    SATURATE = "saturate"
    ERROR = "error"

    @classmethod
    def parse(cls, value):
        return _parse_choice(cls, "overflow", value)


_FORMAT_RE = re.compile(r"^(U|S)Q(\d+)\.(\d+)$")


@dataclass(frozen=True)
class Format:
    """A fixed-point format.

    Parameters
    ----------
    signed : bool
        Two's complement when true.
    int_bits : int
        Integer bits (>= 0), *including* the sign bit when signed.
    frac_bits : int
        Fractional bits (>= 0).

    The width is ``int_bits + frac_bits``; ``repr`` is ``UQ1.15`` or ``SQ10.18``.
    """

    signed: bool
    int_bits: int
    frac_bits: int

    def __post_init__(self):
        if not isinstance(self.signed, bool):
            raise ConfigError(f"signed must be True or False, not {self.signed!r}")
        if not isinstance(self.int_bits, int) or isinstance(self.int_bits, bool) or self.int_bits < 0:
            raise ConfigError(f"int_bits must be an integer >= 0, not {self.int_bits!r}")
        if not isinstance(self.frac_bits, int) or isinstance(self.frac_bits, bool) or self.frac_bits < 0:
            raise ConfigError(f"frac_bits must be an integer >= 0, not {self.frac_bits!r}")
        if self.width < 1 + bool(self.signed):
            raise ConfigError(f"format {self!r} has no value bits")

    @classmethod
    def parse(cls, text):
        """Parse ``"UQ1.15"`` or ``"SQ10.18"``."""
        m = _FORMAT_RE.match(str(text))
        if m is None:
            raise ConfigError(f"format must look like 'UQ1.15' or 'SQ10.18', not {text!r}")
        return cls(m.group(1) == "S", int(m.group(2)), int(m.group(3)))

    @property
    def width(self):
        return self.int_bits + self.frac_bits

    @property
    def min_code(self):
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def max_code(self):
        return (1 << (self.width - 1)) - 1 if self.signed else (1 << self.width) - 1

    @property
    def one(self):
        """The code of 1.0 (which may be above :attr:`max_code`)."""
        return 1 << self.frac_bits

    def __repr__(self):
        return f"{'S' if self.signed else 'U'}Q{self.int_bits}.{self.frac_bits}"

    __str__ = __repr__

    def value(self, code):
        """The exact value of ``code``, as a :class:`~fractions.Fraction`."""
        return Fraction(int(code), self.one)

    def fits(self, code):
        return self.min_code <= code <= self.max_code

    def quantize(self, value, rounding=Rounding.HALF_EVEN, overflow=Overflow.ERROR, what="value"):
        """The code of ``value`` (a number or Fraction) in this format."""
        overflow = Overflow.parse(overflow)
        try:
            exact = Fraction(value)
        except (ValueError, OverflowError, TypeError):
            raise ConfigError(f"{what} must be a finite number, not {value!r}") from None
        code = round_fraction(exact * self.one, rounding)
        if self.fits(code):
            return code
        if overflow is Overflow.SATURATE:
            return min(max(code, self.min_code), self.max_code)
        raise ConfigError(f"{what} {float(value):.6g} does not fit {self!r} "
                          f"(range {float(self.value(self.min_code)):.6g} .. "
                          f"{float(self.value(self.max_code)):.6g})")

    @staticmethod
    def for_range(lo, hi, frac_bits, signed=True):
        """The narrowest format with ``frac_bits`` that holds codes ``lo .. hi``."""
        int_bits = 1 if signed else 0
        while True:
            try:
                fmt = Format(signed, int_bits, frac_bits)
            except ConfigError:
                int_bits += 1
                continue
            if fmt.fits(lo) and fmt.fits(hi):
                return fmt
            int_bits += 1


def round_fraction(q, rounding):
    """Round the exact rational ``q`` to an integer. The definition of each mode."""
    q = Fraction(q)
    rounding = Rounding.parse(rounding)
    if rounding is Rounding.FLOOR:
        return floor(q)
    if rounding is Rounding.HALF_UP:
        return floor(q + Fraction(1, 2))
    return round(q)  # Python rounds a Fraction half to even


def div_round(num, den, rounding):
    """``num / den`` (Python ints, ``den > 0``) rounded by ``rounding``.

    The exact-integer counterpart of :func:`round_fraction`, by ``divmod``
    (no shifts, no masks, no width limit), for the exact golden path.
    """
    q, r = divmod(num, den)
    if rounding is Rounding.FLOOR:
        return q
    if rounding is Rounding.HALF_UP:
        return q + (2 * r >= den)
    return q + (2 * r > den or (2 * r == den and q % 2 == 1))


def rescale(code, from_frac, to_frac, rounding):
    """An exact-integer code with ``from_frac`` fractional bits, rounded to ``to_frac``."""
    if to_frac >= from_frac:
        return code * (1 << (to_frac - from_frac))
    return div_round(code, 1 << (from_frac - to_frac), rounding)


def shift_round(v, s, rounding):
    """``v / 2**s`` rounded by ``rounding``, for ints or numpy int64 arrays.

    ``s <= 0`` is an exact left shift. Uses only shifts, masks, adds and
    compares, as the hardware does; numpy callers must make sure ``v`` and
    ``v + 2**(s-1)`` fit int64.
    """
    if s == 0:
        return v
    if s < 0:
        return v << -s
    if rounding is Rounding.FLOOR:
        return v >> s
    if rounding is Rounding.HALF_UP:
        return (v + (1 << (s - 1))) >> s
    # HALF_EVEN: round half up, except that an exact tie on an even result
    # keeps the floor.
    q = v >> s
    r = v & ((1 << s) - 1)
    half = 1 << (s - 1)
    up = (r > half) | ((r == half) & ((q & 1) == 1))
    if isinstance(up, np.ndarray):
        return q + up.astype(q.dtype)
    return q + int(up)


def shift_round_into(v, s, rounding):
    """:func:`shift_round` of a numpy array ``v`` that the caller owns and
    no longer needs, computed in ``v``'s own memory (no temporary array per
    step); any other ``v`` goes to :func:`shift_round`."""
    if not isinstance(v, np.ndarray) or v.ndim == 0 or s == 0:
        return shift_round(v, s, rounding)
    if s < 0:
        v <<= -s
        return v
    if rounding is Rounding.FLOOR:
        v >>= s
        return v
    if rounding is Rounding.HALF_UP:
        v += 1 << (s - 1)
        v >>= s
        return v
    return shift_round(v, s, rounding)


#: The widest product of two int64 arrays that :func:`mul_round` rounds
#: exactly in int64: the wider operand is split so that each partial product
#: keeps below 2^62 (a narrower operand of at most half the bits, the worst
#: case, needs ``w + (bits - 62) <= 62``).
WIDE_PRODUCT_BITS = 82


def mul_round(u, v, widths, s, rounding):
    """``u * v / 2**s`` rounded by ``rounding``: the product of a step and its
    rounding, for ints, object arrays of Python ints and numpy int64 arrays.

    ``widths`` bounds the operands, ``|u| < 2**widths[0]`` and ``|v| <
    2**widths[1]`` (a format's width is one). Up to 63 bits the int64
    product is rounded by :func:`shift_round_into`. A wider int64 product, up
    to :data:`WIDE_PRODUCT_BITS`, is never formed: the wider operand is split
    at bit ``h``, ``v = vh 2^h + vl``, into ``P = u vh`` and ``Q = u vl``,
    each below 2^62, and

    * floor: ``(P + (Q >> h)) >> (s - h)``, since the bits of ``Q`` below
      ``h`` cannot carry into bit ``s > h``;
    * half up: the same after ``2^(s-1)`` is added to ``u v``, that is
      ``2^(s-h-1)`` to ``P``;
    * half even: half up, less one where the result is odd and ``u v`` was an
      exact tie (the low ``s`` bits of the sum above all zero).

    The shift must keep the result below 2^61 and drop fewer bits than the
    product has (``bits - 61 <= s < bits``); an int64 call outside these
    bounds is a bug of the caller (:class:`ValueError`).
    """
    bits = widths[0] + widths[1]
    if not (isinstance(u, np.ndarray) and u.dtype == np.int64
            or isinstance(v, np.ndarray) and v.dtype == np.int64) or bits <= 63:
        return shift_round_into(u * v, s, rounding)
    if widths[0] > widths[1]:
        u, v, widths = v, u, widths[::-1]
    h = bits - 62
    t = s - h
    if bits > WIDE_PRODUCT_BITS or not 1 <= t <= 61:
        raise ValueError(f"mul_round: a {bits}-bit product shifted by {s} is outside int64's reach "
                         f"(at most {WIDE_PRODUCT_BITS} bits, shifted by {bits - 61} .. {bits - 1})")
    v = np.asarray(v, dtype=np.int64)
    p = u * (v >> h)
    q = u * (v & ((1 << h) - 1))
    if rounding is not Rounding.FLOOR:
        p += 1 << (t - 1)
    qh = q >> h
    p += qh
    if rounding is Rounding.HALF_EVEN:
        # A tie: the low s bits of u v + 2^(s-1) are zero, that is Q's low h
        # bits and the low t bits of P + (Q >> h).
        tie = ((q - (qh << h)) == 0) & ((p & ((1 << t) - 1)) == 0)
        p >>= t
        p -= tie & (p & 1).astype(bool)
        return p
    p >>= t
    return p
