"""From float cubics to ROM codes in a :class:`DatapathConfig`.

``docs/fixed-point.md`` ("From float coefficients to codes") is the rule for
every structure: ``direct`` and ``horner`` code the cubic's ``a, b, c``;
``shifted`` codes ``q3, q2, q1`` of the exact change of basis to
``z = (1 - x) 2^k``; ``exact`` codes ``f = x`` or ``f = x^2``.
"""

from fractions import Fraction
from math import ceil

from .datapath import DatapathConfig
from .errors import ConfigError
from .fixedpoint import Format, Overflow
from .golden import evaluate_exact
from .rom import MaterialCodes, Rom

__all__ = ["coefficient_formats", "quantize", "build_rom", "cutoff_code", "shift_for_cutoff",
           "shifted_basis", "shifted_coefficients", "exact_power", "resolve_structure"]

MAX_ADJUST = 8


def cutoff_code(cubic, x_format):
    """The smallest saturated input code whose value is ``>= cubic.cutoff``."""
    return ceil(Fraction(cubic.cutoff) * (1 << x_format.frac_bits))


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


def exact_power(cubic):
    """1 when ``cubic`` is exactly ``f = x``, 2 when exactly ``f = x^2``, else ``None``."""
    abc = (cubic.a, cubic.b, cubic.c)
    if abc == (0, 0, 1):
        return 1
    if abc == (0, 1, 0):
        return 2
    return None


def resolve_structure(cfg, cubics):
    """``cfg`` with structure ``"exact"`` when every cubic is exactly ``x`` or
    ``x^2`` (n = 1, 2: ``y = x``, ``y = x*x``, at most one multiplier), else
    ``cfg`` unchanged."""
    cubics = list(cubics)
    if cubics and all(exact_power(cu) is not None for cu in cubics) and cfg.structure != "exact":
        return cfg.replace(structure="exact")
    return cfg


def _coefficient_values(cubic, structure, x_format):
    """The values coded in ``a, b, c`` for ``structure``."""
    if structure == "shifted":
        q = shifted_basis(cubic, x_format)
        return {"a": q["q3"], "b": q["q2"], "c": q["q1"]}
    return {n: getattr(cubic, n) for n in "abc"}


def coefficient_formats(cubics, frac_bits, rounding, int_bits=None, structure="direct", x=None):
    """Formats for ``a``, ``b``, ``c`` with ``frac_bits`` fractional bits.

    With ``int_bits=None`` each gets the fewest integer bits that hold every
    material's code with two ulps of head-room (one for the full-scale
    adjustment of ``c``). Otherwise ``int_bits`` is used as given and a
    coefficient that does not fit is a :class:`ConfigError`.

    ``structure`` says what is coded: for ``"shifted"`` the ``q3, q2, q1`` of
    :func:`shifted_basis`, which depend on the input format ``x`` (required
    then; its cutoff codes choose ``k``).
    """
    if structure == "shifted" and not isinstance(x, Format):
        raise ConfigError(f"the shifted structure's coefficient formats need the input format x, not {x!r}")
    formats = {}
    values = [_coefficient_values(cu, structure, x) for cu in cubics]
    for name in "abc":
        if int_bits is not None:
            formats[name] = Format(True, int_bits, frac_bits)
            continue
        probe = Format(True, 64, frac_bits)
        codes = [probe.quantize(v[name], rounding, what=f"coefficient {name}") for v in values]
        formats[name] = Format.for_range(min(codes) - 2, max(codes) + 2, frac_bits)
    return formats


def _coefficient_codes(values, cfg, name):
    return {coef: getattr(cfg, coef).quantize(values[coef], cfg.coef_rounding, Overflow.ERROR,
                                              what=f"material {name!r}: coefficient {coef}")
            for coef in "abc"}


def quantize(cubic, cfg, name):
    """The codes of one material, with ``x = 1.0`` giving exactly full scale.

    Coefficients are rounded by ``cfg.coef_rounding``; the cutoff code is the
    smallest input code whose value is ``>= cubic.cutoff``.

    ``direct``, ``horner``: if the rounded coefficients miss full scale at
    ``x = 1.0``, ``c`` is raised by the fewest ulps that reach it (recorded in
    ``adjust``). ``shifted``: ``z = 0`` at ``x = 1.0`` gives exactly 1, so
    there is never an adjust. ``exact``: the cubic must be exactly ``x`` or
    ``x^2``.
    """
    one = cfg.x_sat.one
    cutoff = cutoff_code(cubic, cfg.x)
    if cfg.structure == "exact":
        power = exact_power(cubic)
        if power is None:
            raise ConfigError(f"material {name!r}: the exact structure holds only f = x (n = 1) and "
                              f"f = x^2 (n = 2), not n = {cubic.n:g} (a, b, c = {cubic.a:.6g}, "
                              f"{cubic.b:.6g}, {cubic.c:.6g})")
        codes = _coefficient_codes({"a": 0, "b": int(power == 2), "c": int(power == 1)}, cfg, name)
        return MaterialCodes(name, cubic.n, codes["a"], codes["b"], codes["c"], cutoff)
    if cfg.structure == "shifted":
        q = shifted_basis(cubic, cfg.x)
        codes = _coefficient_codes({"a": q["q3"], "b": q["q2"], "c": q["q1"]}, cfg, name)
        mat = MaterialCodes(name, cubic.n, codes["a"], codes["b"], codes["c"], cutoff, 0, q["shift"])
        if evaluate_exact(cfg, Rom(cfg, [mat]), 0, one) != cfg.full_scale:  # pragma: no cover - by construction
            raise AssertionError(f"material {name!r}: z = 0 must give exactly full scale")
        return mat

    codes = _coefficient_codes({n: getattr(cubic, n) for n in "abc"}, cfg, name)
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


def build_rom(cfg, named_cubics):
    """A :class:`Rom` of ``[(name, cubic), ...]`` in ``cfg``."""
    if not isinstance(cfg, DatapathConfig):
        raise ConfigError(f"cfg must be a DatapathConfig, not {cfg!r}")
    return Rom(cfg, [quantize(cu, cfg, name) for name, cu in named_cubics])
