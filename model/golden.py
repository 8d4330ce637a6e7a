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
the registry (:mod:`cubispec.model.structures`): the steps every structure
shares (the input's saturation, the cutoff) are here, the arithmetic between
them is the structure's (``cfg.plugin``: ``numpy_y``/``numpy_sum`` and
``exact_y``/``exact_sum``). :func:`idle_steps` proves, by an
exhaustive scan with these models, which saturating steps can never change an
output of a given ROM (what the RTL may leave out, ``docs/pipeline.md``).
"""

from functools import lru_cache

import numpy as np

from .errors import ConfigError
from .fixedpoint import WIDE_PRODUCT_BITS

__all__ = ["evaluate", "evaluate_exact", "output_codes", "code_blocks", "CODE_BLOCK", "numpy_refusal", "check_int64", "idle_steps", "PRUNABLE",
           "PROOF_MAX_CODES"]

INT64_BITS = 63  # magnitude bits available in int64, one kept for rounding carries
HELD_BITS = 60   # a code between products: a wide product's rounded result keeps below 2^61

#: The steps :func:`idle_steps` can prove idle.
PRUNABLE = ("cutoff", "clamp_z", "clamp_low", "clamp_high")

#: The largest number of (material, input code) pairs :func:`idle_steps` scans
#: in int64, and on Python ints (int64 too narrow). Beyond them it proves
#: nothing that needs a scan (20-bit inputs: 2^19 codes per material).
PROOF_MAX_CODES = (1 << 23, 1 << 20)


def check_int64(cfg):
    """Raise :class:`ConfigError` naming the first step whose exact
    intermediate could exceed int64 (:func:`numpy_refusal`'s message).
    """
    refusal = numpy_refusal(cfg)
    if refusal is not None:
        raise ConfigError(refusal)


@lru_cache(maxsize=1024)
def numpy_refusal(cfg):
    """Why the numpy path refuses ``cfg``, naming the first step whose exact
    intermediate could exceed int64, or ``None`` when it holds it (once per
    configuration: every block of the golden model asks).

    A product step (``"u*v"`` in :meth:`~cubispec.model.structures.base.Structure.raw_bits`)
    is never formed whole when it is wider: every structure rounds its
    products by :func:`~cubispec.model.fixedpoint.mul_round`, which holds
    them up to :data:`~cubispec.model.fixedpoint.WIDE_PRODUCT_BITS` in
    int64 halves."""
    bits_of = dict(cfg.raw_bits())
    # The output step shifts the clamped value (<= 1.0) left when the output
    # keeps more fractional bits than the sum: 1.0 then needs out.frac + 1 bits.
    bits_of["out"] = cfg.out.frac_bits + 2
    # A wide product's rounded result keeps below 2^61 (mul_round): with one,
    # every code held between the products does.
    wide = any("*" in step and bits > INT64_BITS for step, bits in bits_of.items())
    held = {step: fmt.width for step, fmt in cfg.plugin.held_formats(cfg).items()
            if wide and step not in bits_of}
    for step, bits in [*bits_of.items(), *held.items()]:
        limit = WIDE_PRODUCT_BITS if "*" in step else HELD_BITS if step in held else INT64_BITS
        if bits > limit:
            return (f"the numpy golden model cannot hold step {step!r} of {cfg.structure} "
                    f"form in int64 ({bits} bits > {limit}); use the exact path")
    return None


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
    one_material = np.ndim(material) == 0
    material, x = _as_arrays(rom, material, x)
    if one_material:
        # One ROM index for every input: the structures gather a scalar
        # (broadcast) instead of one code per input.
        material = material.reshape(-1)[:1].reshape(()) if material.size else material
    cutoffs = rom.column("cutoff")
    if x.ndim != 1 or x.size <= EVAL_BLOCK:
        return _evaluate_block(cfg, rom, material, x, cutoffs)
    # In blocks: the temporaries of every step of a block stay in the CPU's
    # cache, where a whole-array step would stream each through memory.
    y = np.empty(x.shape, dtype=np.int64)
    for lo in range(0, x.size, EVAL_BLOCK):
        hi = lo + EVAL_BLOCK
        y[lo:hi] = _evaluate_block(cfg, rom, material if one_material else material[lo:hi], x[lo:hi], cutoffs)
    return y


#: Inputs per block of :func:`evaluate` (a few hundred kB per temporary).
EVAL_BLOCK = 1 << 16


def _evaluate_block(cfg, rom, material, x, cutoffs):
    xs = np.minimum(x, cfg.x_sat.one)
    y = np.asarray(_numpy_arith(cfg, rom, material, xs))
    # The cutoff: y is a fresh array of the structure's, written in place.
    if y.shape != xs.shape or y.dtype != np.int64:
        return np.where(xs < cutoffs[material], np.int64(0), y)
    np.copyto(y, 0, where=xs < np.take(cutoffs, material))
    return y


# -- the structure's arithmetic ---------------------------------------------------
# The numpy functions also run on object arrays of Python ints (exact, for
# idle_steps where int64 is too narrow): the structures use only Python-int
# constants, never numpy integer scalars, which would not widen.

def _numpy_arith(cfg, rom, material, xs):
    """Steps before the cutoff: the output code for the saturated inputs ``xs``."""
    return cfg.plugin.numpy_y(cfg, rom, material, xs)


def _numpy_sum(cfg, rom, material, xs):
    """The exact sum (before the clamp), with ``cfg.sum_format.frac_bits`` bits;
    ``None`` for a structure without a clamp."""
    return cfg.plugin.numpy_sum(cfg, rom, material, xs)


# -- exact path -----------------------------------------------------------------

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


def _exact_one(cfg, codes, x):
    if not 0 <= x <= cfg.x.max_code:
        raise ConfigError(f"x code must be in 0 .. {cfg.x.max_code} for {cfg.x!r}, not {x}")
    xs = min(x, cfg.x_sat.one)
    y = cfg.plugin.exact_y(cfg, codes, xs)
    return 0 if xs < codes.cutoff else y


# -- what can never act: the proof behind the RTL's pruning -----------------------

def idle_steps(cfg, rom):
    """The saturating steps that can never change an output of ``rom``.

    A subset of :data:`PRUNABLE`, each proven from the ROM codes:

    ``cutoff``
        Every material's cutoff code is 0, or (scan) for every saturated
        input code below it the arithmetic output is already 0.
    ``clamp_z`` (``shifted``)
        By the structure's own rule
        (:meth:`~cubispec.model.structures.Structure.proven_idle`):
        ``(one - Xs) 2^k <= one`` for every input that reaches the output:
        always when the cutoff is kept (the shift is chosen so, and
        :class:`Rom` checks it); otherwise only when every ``k`` is 0.
    ``clamp_low``, ``clamp_high``
        (scan) the sum never goes below 0, resp. above 1, for any saturated
        input code that reaches the output (those at or above the cutoff, or
        all of them when the cutoff is idle). A structure without a clamp
        (``exact``): both are always idle.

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
    form = cfg.plugin
    idle.update(form.proven_idle(cfg, rom, cut))
    if not form.clamped:
        idle.update(("clamp_low", "clamp_high"))   # no clamp: neither side can act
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
        mat = np.array(i, dtype=np.int64)     # one material: its codes broadcast
        total = _numpy_sum(cfg, rom, mat, xs)
        y = _numpy_arith(cfg, rom, mat, xs)
        out.append((total, y))
    return out
