"""The bit-accurate golden model of the unit.

Two paths compute the same output codes from (material index, x code):

* :func:`evaluate` - vectorised numpy int64, for sweeps and exhaustive checks.
  It refuses a configuration whose intermediates could leave int64.
* :func:`evaluate_exact` - Python ints of any width, one vector at a time,
  each rounding by ``divmod`` (:func:`div_round`), independent of the
  shift-and-mask code of the numpy path. The tests prove both against exact
  rationals; this path is the oracle for the numpy path and the RTL.

:func:`output_codes` is the one choice between them that every consumer
uses: numpy where int64 holds the configuration, else the exact path.

Both follow ``docs/fixed-point.md`` step by step, for every structure of
:data:`~cubispec.model.datapath.ALL_STRUCTURES`. :func:`idle_steps` proves, by an
exhaustive scan with these models, which saturating steps can never change an
output of a given ROM (what the RTL may leave out, ``docs/pipeline.md``).
"""

from functools import lru_cache

import numpy as np

from .errors import ConfigError
from .fixedpoint import rescale, shift_round

__all__ = ["evaluate", "evaluate_exact", "output_codes", "code_blocks", "CODE_BLOCK", "numpy_refusal", "check_int64", "idle_steps", "PRUNABLE",
           "PROOF_MAX_CODES"]

INT64_BITS = 63  # magnitude bits available in int64, one kept for rounding carries

#: The steps :func:`idle_steps` can prove idle.
PRUNABLE = ("cutoff", "clamp_z", "clamp_low", "clamp_high")

#: The largest number of (material, input code) pairs :func:`idle_steps` scans
#: in int64, and on Python ints (int64 too narrow). Beyond them it proves
#: nothing that needs a scan (20-bit inputs: 2^19 codes per material).
PROOF_MAX_CODES = (1 << 23, 1 << 20)


def check_int64(cfg):
    """Raise :class:`ConfigError` naming the first step whose exact
    intermediate could exceed int64."""
    bits_of = dict(cfg.raw_bits())
    # The output step shifts the clamped value (<= 1.0) left when the output
    # keeps more fractional bits than the sum: 1.0 then needs out.frac + 1 bits.
    bits_of["out"] = cfg.out.frac_bits + 2
    for step, bits in bits_of.items():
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
    xs = np.minimum(x, cfg.x_sat.one)
    y = _numpy_arith(cfg, rom, material, xs)
    return np.where(xs < rom.column("cutoff")[material], np.int64(0), y)


# -- numpy path -----------------------------------------------------------------

def _numpy_arith(cfg, rom, material, xs):
    """Steps before the cutoff: the output code for the saturated inputs ``xs``."""
    if cfg.structure == "exact":
        return _numpy_exact_form(cfg, rom, material, xs)
    return _numpy_output(cfg, _numpy_sum(cfg, rom, material, xs))


def _numpy_sum(cfg, rom, material, xs):
    """The exact sum (before the clamp), with ``cfg.sum_format.frac_bits`` bits."""
    if cfg.structure == "direct":
        return _numpy_direct(cfg, rom, material, xs)
    return _numpy_horner(cfg, rom, material, xs)


# The numpy functions below also run on object arrays of Python ints (exact,
# for idle_steps where int64 is too narrow): they use only Python-int
# constants, never numpy integer scalars, which would not widen.

def _col(rom, name, material, like):
    """ROM field ``name`` per element, with the dtype of ``like``."""
    col = rom.column(name)
    if like.dtype == object:
        col = col.astype(object)
    return col[material]


def _numpy_output(cfg, total):
    """Clamp to [0, 1], output rounding, saturation to the largest code."""
    s = cfg.sum_format.frac_bits
    clamped = np.clip(total, 0, 1 << s)
    y = shift_round(clamped, s - cfg.out.frac_bits, cfg.out_rounding)
    return np.minimum(y, cfg.out.max_code)


def _numpy_direct(cfg, rom, material, xs):
    a, b, c = (_col(rom, n, material, xs) for n in "abc")
    xf = cfg.x.frac_bits
    x2 = shift_round(xs * xs, 2 * xf - cfg.x2.frac_bits, cfg.x2.rounding)
    x3 = shift_round(x2 * xs, cfg.x2.frac_bits + xf - cfg.x3.frac_bits, cfg.x3.rounding)

    s = cfg.sum_format.frac_bits
    total = None
    for coef, factor, name in ((a, x3, "a"), (b, x2, "b"), (c, xs, "c")):
        step = getattr(cfg, "p" + name)
        fmt, _ = cfg.factor(name)
        p = shift_round(coef * factor, getattr(cfg, name).frac_bits + fmt.frac_bits - step.frac_bits,
                        step.rounding)
        p = shift_round(p, step.frac_bits - s, step.rounding)  # align: an exact left shift (or none)
        total = p if total is None else total + p
    return total


def _numpy_z(cfg, rom, material, xs):
    """The shifted structure's ``Z = min((one - Xs) << k, one)``."""
    one = cfg.x_sat.one
    return np.minimum((one - xs) << _col(rom, "shift", material, xs), one)


def _numpy_horner(cfg, rom, material, xs):
    """``horner`` and ``shifted``: three multiply-round-add steps in ``t``."""
    f = cfg.horner_formats()
    t = xs if cfg.structure == "horner" else _numpy_z(cfg, rom, material, xs)
    tf = cfg.x.frac_bits
    acc, acc_frac = _col(rom, "a", material, xs), cfg.a.frac_bits
    for step_name, coef_name, sum_name in (("pa", "b", "ua"), ("pb", "c", "ub"), ("pc", None, None)):
        step = getattr(cfg, step_name)
        p = shift_round(acc * t, acc_frac + tf - step.frac_bits, step.rounding)
        if coef_name is None:
            acc, acc_frac = p, step.frac_bits
            break
        uf = f[sum_name].frac_bits
        coef_fmt = getattr(cfg, coef_name)
        acc = (p << (uf - step.frac_bits)) + (_col(rom, coef_name, material, xs) << (uf - coef_fmt.frac_bits))
        acc_frac = uf
    if cfg.structure == "shifted":
        acc = acc + (1 << acc_frac)  # s = 1 + pc
    return acc


def _numpy_exact_form(cfg, rom, material, xs):
    """``exact``: ``round(x^2)`` or ``round(x)`` to the output, saturated."""
    xf, of = cfg.x.frac_bits, cfg.out.frac_bits
    square = shift_round(xs * xs, 2 * xf - of, cfg.out_rounding)
    linear = shift_round(xs, xf - of, cfg.out_rounding)
    y = np.where(_col(rom, "square", material, xs) == 1, square, linear)
    return np.minimum(y, cfg.out.max_code)


# -- exact path -----------------------------------------------------------------

def evaluate_exact(cfg, rom, material, x):
    """The same as :func:`evaluate`, one vector at a time in exact arithmetic.

    ``material`` and ``x`` are ints or sequences of ints; returns an int or a
    list of ints. No width limit.
    """
    if isinstance(x, (int, np.integer)):
        return _exact_one(cfg, rom, rom.codes(int(material)), int(x))
    x = [int(v) for v in x]
    if isinstance(material, (int, np.integer)):
        material = [int(material)] * len(x)
    return [_exact_one(cfg, rom, rom.codes(int(m)), v) for m, v in zip(material, x)]


def numpy_refusal(cfg):
    """Why the numpy path refuses ``cfg`` (:func:`check_int64`'s message), or
    ``None`` when it holds it."""
    try:
        check_int64(cfg)
    except ConfigError as e:
        return str(e)
    return None


def output_codes(cfg, rom, material, x):
    """The unit's output codes for input codes ``x`` of ``material``: the
    numpy path where int64 holds ``cfg``, else the exact path.

    Parameters
    ----------
    cfg : DatapathConfig
    rom : Rom
    material : int or array of int
        ROM index per input (broadcast against ``x``).
    x : array of int
        Input codes in ``cfg.x``.

    Returns
    -------
    numpy.ndarray
        The shape of ``x``: int64, or Python ints (``dtype=object``) for an
        output wider than 63 bits. On the exact path only the codes at or
        above their material's cutoff are evaluated: below it the output is
        0 by the datapath's definition (``docs/fixed-point.md``).
    """
    x = np.asarray(x, dtype=np.int64)
    if numpy_refusal(cfg) is None:
        return evaluate(cfg, rom, material, x)
    mats = np.broadcast_to(np.asarray(material, dtype=np.int64), x.shape)
    cutoffs = np.array([m.cutoff for m in rom.materials], dtype=np.int64)
    live = np.minimum(x, cfg.x_sat.one) >= cutoffs[mats]
    y = np.zeros(x.shape, dtype=np.int64 if cfg.out.width <= INT64_BITS else object)
    y[live] = evaluate_exact(cfg, rom, mats[live].tolist(), x[live].tolist())
    return y


#: Input codes per block of :func:`code_blocks`: a few int64 arrays of this
#: many codes per step bound the memory of evaluating every code, whatever the
#: input width. A multiple of :data:`cubispec.model.metrics.SUM_BLOCK`.
CODE_BLOCK = 1 << 18


def code_blocks(cfg, lo=0, hi=None, block=CODE_BLOCK):
    """The input codes ``lo .. hi - 1`` of ``cfg`` (default: every code
    ``0 .. 1.0``) in int64 blocks of at most ``block`` consecutive codes.

    The blocks start at multiples of ``block``, so a range cut at such
    multiples yields the same blocks as the whole.
    """
    hi = cfg.x_sat.one + 1 if hi is None else hi
    if not 0 <= lo <= hi:
        raise ValueError(f"need 0 <= lo <= hi, not lo = {lo!r}, hi = {hi!r}")
    start = lo
    while start < hi:
        stop = min(hi, (start // block + 1) * block)
        yield np.arange(start, stop, dtype=np.int64)
        start = stop


def _exact_one(cfg, rom, codes, x):
    if not 0 <= x <= cfg.x.max_code:
        raise ConfigError(f"x code must be in 0 .. {cfg.x.max_code} for {cfg.x!r}, not {x}")
    xs = min(x, cfg.x_sat.one)
    y = _exact_arith(cfg, rom, codes, xs)
    return 0 if xs < codes.cutoff else y


def _exact_arith(cfg, rom, codes, xs):
    """Steps before the cutoff, for one saturated input code."""
    if cfg.structure == "exact":
        xf, of = cfg.x.frac_bits, cfg.out.frac_bits
        if rom.exact_power(codes) == 2:
            y = rescale(xs * xs, 2 * xf, of, cfg.out_rounding)
        else:
            y = rescale(xs, xf, of, cfg.out_rounding)
        return min(y, cfg.out.max_code)
    return _exact_output(cfg, _exact_sum(cfg, codes, xs))


def _exact_output(cfg, total):
    s = cfg.sum_format.frac_bits
    clamped = min(max(total, 0), 1 << s)
    return min(rescale(clamped, s, cfg.out.frac_bits, cfg.out_rounding), cfg.out.max_code)


def _exact_sum(cfg, codes, xs):
    """The exact sum before the clamp, with ``cfg.sum_format.frac_bits`` bits."""
    xf = cfg.x.frac_bits
    if cfg.structure == "direct":
        x2f, x3f = cfg.x2.frac_bits, cfg.x3.frac_bits
        x2 = rescale(xs * xs, 2 * xf, x2f, cfg.x2.rounding)
        x3 = rescale(x2 * xs, x2f + xf, x3f, cfg.x3.rounding)
        s = cfg.sum_format.frac_bits
        total = 0
        for code, factor, ffrac, name in ((codes.a, x3, x3f, "a"), (codes.b, x2, x2f, "b"),
                                          (codes.c, xs, xf, "c")):
            st = getattr(cfg, "p" + name)
            p = rescale(code * factor, getattr(cfg, name).frac_bits + ffrac, st.frac_bits, st.rounding)
            total += p * (1 << (s - st.frac_bits))
        return total
    # horner, shifted
    one = cfg.x_sat.one
    t = xs if cfg.structure == "horner" else min((one - xs) * (1 << codes.shift), one)
    pa = rescale(codes.a * t, cfg.a.frac_bits + xf, cfg.pa.frac_bits, cfg.pa.rounding)
    f = cfg.horner_formats()
    uaf, ubf = f["ua"].frac_bits, f["ub"].frac_bits
    ua = (pa << (uaf - cfg.pa.frac_bits)) + (codes.b << (uaf - cfg.b.frac_bits))   # exact: uaf is the finer
    pb = rescale(ua * t, uaf + xf, cfg.pb.frac_bits, cfg.pb.rounding)
    ub = (pb << (ubf - cfg.pb.frac_bits)) + (codes.c << (ubf - cfg.c.frac_bits))
    pc = rescale(ub * t, ubf + xf, cfg.pc.frac_bits, cfg.pc.rounding)
    if cfg.structure == "shifted":
        pc += 1 << cfg.pc.frac_bits
    return pc


# -- what can never act: the proof behind the RTL's pruning -----------------------

def idle_steps(cfg, rom):
    """The saturating steps that can never change an output of ``rom``.

    A subset of :data:`PRUNABLE`, each proven from the ROM codes:

    ``cutoff``
        Every material's cutoff code is 0, or (scan) for every saturated
        input code below it the arithmetic output is already 0.
    ``clamp_z`` (``shifted``)
        ``(one - Xs) 2^k <= one`` for every input that reaches the output:
        always when the cutoff is kept (the shift is chosen so, and
        :class:`Rom` checks it); otherwise only when every ``k`` is 0.
    ``clamp_low``, ``clamp_high``
        (scan) the sum never goes below 0, resp. above 1, for any saturated
        input code that reaches the output (those at or above the cutoff, or
        all of them when the cutoff is idle). ``exact`` has no clamp: both
        are always idle.

    The scans evaluate the golden model at every saturated input code
    ``0 .. one`` of every material (codes above ``one`` saturate to it), with
    the numpy path: in int64, or where int64 is too narrow on object arrays
    of Python ints (the same code, exact); they are skipped (nothing that
    needs them is proven) beyond :data:`PROOF_MAX_CODES`. Results are cached
    per ``(cfg, rom)``.

    Returns
    -------
    frozenset of str
    """
    if rom.cfg != cfg:
        raise ConfigError("rom must be coded in the same DatapathConfig")
    return _idle_steps(cfg, rom)


@lru_cache(maxsize=64)
def _idle_steps(cfg, rom):
    cutoffs = [m.cutoff for m in rom.materials]
    idle = set()
    scan = _scan(cfg, rom)   # None, or per material (sum, y) over xs = 0 .. one
    if all(t == 0 for t in cutoffs):
        idle.add("cutoff")
    elif scan is not None and all(not np.any(y[:t]) for (_, y), t in zip(scan, cutoffs)):
        idle.add("cutoff")
    cut = "cutoff" not in idle
    if cfg.structure == "shifted" and (cut or all(m.shift == 0 for m in rom.materials)):
        idle.add("clamp_z")
    if cfg.structure == "exact":
        idle.update(("clamp_low", "clamp_high"))
    elif scan is not None:
        lo_ok = hi_ok = True
        top = 1 << cfg.sum_format.frac_bits
        for (total, _), t in zip(scan, cutoffs):
            reach = total[t:] if cut else total
            lo_ok &= bool(reach.min() >= 0)
            hi_ok &= bool(reach.max() <= top)
        if lo_ok:
            idle.add("clamp_low")
        if hi_ok:
            idle.add("clamp_high")
    return frozenset(idle)


def _scan(cfg, rom):
    """Per material ``(sum, y)`` at every saturated code ``0 .. one``, as arrays
    (object arrays of Python ints where int64 is too narrow), or ``None``
    when the scan would be too long."""
    one = cfg.x_sat.one
    count = (one + 1) * len(rom)
    try:
        check_int64(cfg)
        dtype = np.int64
    except ConfigError:
        dtype = object
    if count > PROOF_MAX_CODES[0 if dtype is np.int64 else 1]:
        return None
    xs = np.arange(one + 1, dtype=np.int64).astype(dtype)
    out = []
    for i in range(len(rom)):
        mat = np.full(xs.shape, i, dtype=np.int64)
        total = _numpy_sum(cfg, rom, mat, xs) if cfg.structure != "exact" else None
        y = _numpy_arith(cfg, rom, mat, xs)
        out.append((total, y))
    return out
