"""Numerical stability of the fit and of the fixed-point direct form, case by case.

``cubispec stability [SCENE] [--json] [--budget B]`` (:func:`add_parser`) and
the stability section of ``cubispec report`` (:func:`stability`).

The cases (:func:`default_cases`): ``n`` on a log grid from 1 to 1e5 (mostly
non-integer), ``n = 1``, ``n = 2``, ``n = 1 + 1e-9``, the paper's ``n = 45``;
``Q`` and ``G`` near their limits (``Q = 0.99``, ``G = 1e-6``, ``Q`` just above
``G``) at ``n = 45`` and ``n = 1e4``; and every material of the scene. For each
case :func:`analyse_case` measures

* the float64 coefficients of each variant against a 50-digit mpmath solution
  of the same conditions, and the 2-norm condition number of the fit's 3x3
  system;
* the coefficient magnitudes in the direct form ``a x^3 + b x^2 + c x`` and in
  the shifted basis ``1 + q1 z + q2 z^2 + q3 z^3``, ``z = (1 - x) 2^k``,
  ``k = floor(log2(1 / (1 - l)))``, by an exact (rational) change of basis;
* the input-quantization floor: one input code step ``h = 2^-w`` changes the
  output by up to ``max over codes of x^n - (x - h)^n``, which is reached at
  the top code, ``1 - (1 - h)^n`` (``x^n - (x-h)^n`` grows with ``x``); and the
  input fraction bits needed to bring it under the budget;
* the widths the direct form needs for the budget, estimated from
  ``paper/SUMMARY.md``'s rules and checked with the golden model
  (:func:`cubispec.model.golden.output_codes`) from that estimate by the width
  search's :func:`cubispec.model.widths.fewest_bits`, and whether the scene's
  own widths still meet it;
* edge input codes (0, the cutoff code and its neighbours, 1.0, the largest
  code): the numpy golden path against the exact path, output in range.

The study's budget is one number, the *allowance*: a whole-range absolute
error *on top of the float fit's error*. The fixed-point unit's outputs may
differ from the float unit's by at most the allowance on every input code,
and the input floor must be under it too. It is given, or read from the
scene's ``[budget] total_abs`` (:func:`scene_budget`), or
:data:`DEFAULT_ALLOWANCE`. Every case either meets it or exceeds it, with the
causes named in numbers and the width that would meet it (the verdict words:
:mod:`cubispec.model.verdicts`); a case whose fit cannot be made is refused.
"""

import math
from dataclasses import dataclass, replace
from fractions import Fraction

import mpmath as mp
import numpy as np

from cubispec.model.budget import Budget
from cubispec.model.codes import edge_codes
from cubispec.model.datapath import STRUCTURES
from cubispec.model.errors import ConfigError
from cubispec.model.fit import DEFAULT_G, DEFAULT_Q, exact_coefficients, fit, zone_bounds
from cubispec.model.fixedpoint import Format
from cubispec.model.golden import evaluate, evaluate_exact, numpy_refusal, output_codes
from cubispec.model.metrics import dense_grid, zone_errors
from cubispec.model.quantize import build_rom, cutoff_code, shift_for_cutoff, shifted_coefficients
from cubispec.model.scene import DEFAULTS, MAX_BITS, Scene, datapath_config, output_format
from cubispec.model.verdicts import EXCEEDS, MEETS, REFUSED, floor_cause
from cubispec.model.widths import fewest_bits
from cubispec.tools.output import quiet

__all__ = ["DEFAULT_ALLOWANCE", "MP_DIGITS", "Case", "default_cases", "reference_coefficients", "shifted_magnitudes",
           "power_step", "power_step_on_codes", "input_frac_needed", "direct_estimate", "check_unit",
           "check_edge_codes", "analyse_case", "stability", "planned_widths", "scene_budget"]


DEFAULT_ALLOWANCE = 1e-3
"""Whole-range absolute error allowed on top of the float fit's error."""


MP_DIGITS = 50
"""Decimal digits of the mpmath reference."""


MAX_CODES = 4096
"""Codes at or above the cutoff evaluated per check; more are subsampled evenly
(ends, and the 16 codes next to each end, always included)."""


STRUCTURE_CODES = 1024
"""Codes per check in the comparison of structures (subsampled like :data:`MAX_CODES`)."""


AGREE_CODES = 256
"""Codes on which the numpy golden path is compared with the exact path."""


_FIT_TOL = 0.1   # the float fit's own coefficient error may use this share of the allowance


@dataclass(frozen=True)
class Case:
    """One stability case: a fit of ``n`` with levels ``q``, ``g`` (``None``: defaults)."""

    label: str
    n: float
    variant: str = "interp"
    q: float | None = None
    g: float | None = None
    group: str = "n"


def default_cases(scene=None):
    """The stability cases (see the module docstring), the scene's materials last."""
    cases = [Case(f"n = {n:.6g}", float(n)) for n in 10.0 ** np.linspace(0.0, 5.0, 11)]
    cases += [Case("n = 2 (exact cubic)", 2.0), Case("n = 1 + 1e-9", 1.0 + 1e-9),
              Case("n = 45 (the paper's)", 45.0)]
    for n in (45.0, 1e4):
        cases += [
            Case(f"Q = 0.99, n = {n:g}", n, q=0.99, group="levels"),
            Case(f"G = 1e-6, n = {n:g}", n, g=1e-6, group="levels"),
            Case(f"Q just above G: G = Q (1 - 1e-6), n = {n:g}", n, q=0.5, g=0.5 * (1 - 1e-6),
                 group="levels"),
            Case(f"Q just above G: G = Q (1 - 1e-12), n = {n:g}", n, q=0.5, g=0.5 * (1 - 1e-12),
                 group="levels"),
        ]
    if scene is not None:
        for m in scene.materials:
            cases.append(Case(f"material {m.name} (n = {m.n:g}, {m.variant})", m.n, m.variant, m.q, m.g,
                              group="scene"))
    return cases


def _levels(q, g):
    return (DEFAULT_Q if q is None else float(q)), (DEFAULT_G if g is None else float(g))


def _cond2(rows):
    s = mp.svd_r(mp.matrix(rows), compute_uv=False)
    return float(s[0] / s[len(s) - 1]) if s[len(s) - 1] != 0 else math.inf


def reference_coefficients(n, variant, q=None, g=None):
    """The coefficients the float fit of ``variant`` should have, in ``MP_DIGITS`` digits.

    ``interp`` (and ``tuned``, given its chosen ``q``, ``g``): the solution of
    ``f(1) = 1, f(r) = Q, f(l) = G`` by LU in mpmath; ``minzero``: its closed
    form ``a x (x - m)^2``; ``n`` in {1, 2, 3}: the exact cubic
    (:func:`cubispec.model.fit.exact_coefficients`). ``minimax`` has no
    closed form (``None``).

    Returns
    -------
    dict or None
        ``a, b, c`` (mpf), ``cond`` (2-norm condition number of the variant's
        3x3 system: ``[x^3, x^2, x]`` at the nodes 1, r, l for interp; at 1, m
        and the slope at m for minzero), or ``None`` for minimax.
    """
    if variant == "minimax":
        return None
    q, g = _levels(q, g)
    with mp.workdps(MP_DIGITS):
        N, Q, G = mp.mpf(n), mp.mpf(q), mp.mpf(g)
        r, l = Q ** (1 / N), G ** (1 / N)
        interp_rows = [[1, 1, 1], [r ** 3, r ** 2, r], [l ** 3, l ** 2, l]]
        exact = exact_coefficients(n)
        if exact is not None:
            a, b, c = (mp.mpf(v) for v in exact)
            return {"a": a, "b": b, "c": c, "cond": _cond2(interp_rows), "exact": True}
        if variant in ("interp", "tuned"):
            sol = mp.lu_solve(mp.matrix(interp_rows), mp.matrix([1, Q, G]))
            a, b, c = sol[0], sol[1], sol[2]
            cond = _cond2(interp_rows)
        elif variant == "minzero":
            m = (mp.sqrt(Q) - r ** mp.mpf(1.5)) / (mp.sqrt(Q) - mp.sqrt(r))
            a = 1 / (1 - m) ** 2
            b, c = -2 * a * m, a * m * m
            cond = _cond2([[1, 1, 1], [m ** 3, m ** 2, m], [3 * m ** 2, 2 * m, 1]])
        else:
            raise ValueError(f"variant must be interp, minzero, tuned or minimax, not {variant!r}")
        return {"a": a, "b": b, "c": c, "cond": cond, "exact": False}


def _mpf_fraction(v):
    """The exact rational value of an mpmath ``mpf``."""
    man, exp = v.man_exp          # the magnitude's mantissa: the sign is not in it
    man = -abs(int(man)) if v < 0 else abs(int(man))
    return Fraction(man * 2 ** int(exp)) if exp >= 0 else Fraction(man, 2 ** int(-exp))


def _coefficient_errors(cubic, ref):
    """Normwise and componentwise relative errors of the float coefficients."""
    with mp.workdps(MP_DIGITS):
        got = [mp.mpf(cubic.a), mp.mpf(cubic.b), mp.mpf(cubic.c)]
        want = [ref["a"], ref["b"], ref["c"]]
        diff = [abs(x - y) for x, y in zip(got, want)]
        scale = max(abs(y) for y in want)
        comp = []
        for d, y in zip(diff, want):
            comp.append(0.0 if d == 0 else (math.inf if y == 0 else float(d / abs(y))))
        return {
            "reference": [float(y) for y in want],
            "normwise_rel": float(max(diff) / scale),
            "componentwise_rel": max(comp),
            # max over [0, 1] of |da x^3 + db x^2 + dc x| <= |da| + |db| + |dc|
            "function_bound": float(sum(diff)),
        }


def shifted_magnitudes(a, b, c, k):
    """Magnitudes of ``a x^3 + b x^2 + c x`` in the unit's shifted basis
    ``z = (1 - x) 2^k`` (:func:`cubispec.model.quantize.shifted_coefficients`).

    Returns
    -------
    dict
        ``k``, ``q0`` (``= a + b + c``, ``f(1)``), ``q1``, ``q2``, ``q3`` (floats of
        the exact rationals) and ``q0_minus_1``.
    """
    A, B, C = (v if isinstance(v, Fraction) else Fraction(v) for v in (a, b, c))
    q1, q2, q3 = shifted_coefficients(A, B, C, k)
    q0 = A + B + C
    return {"k": k, "q0": float(q0), "q1": float(q1), "q2": float(q2), "q3": float(q3),
            "q0_minus_1": float(q0 - 1)}


def _int_bits(value, frac_bits=12):
    """Integer bits (with sign) of the narrowest signed format holding ``value``."""
    code = round(Fraction(value) * (1 << frac_bits))
    return Format.for_range(code, code, frac_bits).int_bits


def power_step(n, frac_bits, step=1.0):
    """``1 - (1 - step 2^-frac_bits)^n``: the largest change of ``x^n`` over
    ``step`` input codes (not :func:`cubispec.model.widths.input_floor`, the
    least error any unit can have, which is half a step's change per zone).

    ``x^n - (x - h)^n`` increases with ``x`` for ``n >= 1``, so its maximum over
    the codes is at the top code ``x = 1``. ``step = 0.5`` gives the floor of a
    round-to-nearest input (half a step). Computed in ``MP_DIGITS`` digits of
    mpmath, the reference of :func:`cubispec.model.metrics.power_step`'s
    float64 ``expm1``/``log1p``.
    """
    h = step * 2.0 ** -int(frac_bits)
    with mp.workdps(MP_DIGITS):
        return float(1 - (1 - mp.mpf(h)) ** mp.mpf(n))


def power_step_on_codes(n, frac_bits, step=1):
    """``max over codes k >= step of x_k^n - x_(k - step)^n`` by numpy on every code (``frac_bits <= 22``).

    The direct check of :func:`power_step`'s closed form.
    """
    if frac_bits > 22:
        raise ValueError(f"power_step_on_codes enumerates codes: frac_bits must be <= 22, not {frac_bits}")
    x = np.arange(0, (1 << frac_bits) + 1, dtype=float) / (1 << frac_bits)
    y = np.power(x, float(n))
    d = y[step:] - y[:-step]
    k = int(np.argmax(d))
    return float(d[k]), float(x[k + step])


def input_frac_needed(n, allowance, step=1.0):
    """The fewest input fraction bits whose :func:`power_step` is ``<= allowance``."""
    # (1 - h)^n >= 1 - allowance  <=>  h <= -expm1(log1p(-allowance) / n): the estimate
    hmax = -math.expm1(math.log1p(-allowance) / float(n)) / step
    return fewest_bits(lambda w: power_step(n, w, step) <= allowance, max(0, math.ceil(-math.log2(hmax))),
                       lo=0, hi=None)


def direct_estimate(n, allowance):
    """The direct form's widths for ``allowance`` by ``paper/SUMMARY.md``'s rules (for 1e-3, scaled by log2).

    ``x`` needs about ``log2(n) + 9`` fractional bits, ``x2``/``x3`` about
    ``2 log2(n) + 8``, the coefficients about ``log2(0.18 n^2)`` integer bits.
    """
    extra = math.log2(1e-3 / allowance)
    ln = math.log2(float(n))
    return {
        "input_frac": max(1, math.ceil(ln + 9 + extra)),
        "x23_frac": max(1, math.ceil(2 * ln + 8 + extra)),
        "coef_int_rule": math.log2(0.18 * float(n) ** 2),
    }


def _codes_to_check(cutoff, one, max_codes=MAX_CODES):
    """The codes checked: every code from the cutoff to 1.0, subsampled evenly above ``max_codes``."""
    lo = int(cutoff)
    total = one - lo + 1
    if total <= max_codes:
        return np.arange(lo, one + 1, dtype=np.int64), total
    picked = np.unique(np.concatenate([
        np.round(np.linspace(lo, one, max_codes - 32)).astype(np.int64),
        np.arange(lo, lo + 16, dtype=np.int64), np.arange(one - 15, one + 1, dtype=np.int64)]))
    return picked, total


def _golden(cfg, rom, codes):
    """Output codes of material 0 by the golden model's one dispatch
    (:func:`~cubispec.model.golden.output_codes`), the numpy path checked
    against the exact path on a subset of ``codes``.

    Returns ``(y, info)``: ``info`` has ``path`` (numpy / exact), ``int64``
    (None, or the numpy path's refusal) and ``agree`` (numpy == exact on the
    compared codes, or None when numpy refused).
    """
    refused = numpy_refusal(cfg)
    y = output_codes(cfg, rom, 0, codes).astype(np.int64)
    if refused is not None:
        return y, {"path": "exact", "int64": refused, "agree": None, "compared": 0}
    sub = codes if codes.size <= AGREE_CODES else codes[np.unique(
        np.round(np.linspace(0, codes.size - 1, AGREE_CODES)).astype(int))]
    ex = evaluate_exact(cfg, rom, 0, sub.tolist())
    got = y[np.searchsorted(codes, sub)]
    agree = bool(all(int(u) == int(v) for u, v in zip(got, ex)))
    return y, {"path": "numpy", "int64": None, "agree": agree, "compared": int(sub.size)}


def check_edge_codes(cfg, rom, index=0):
    """Check the outputs of material ``index`` at its edge input codes
    (:func:`cubispec.model.codes.edge_codes`).

    Returns
    -------
    dict
        ``codes`` (list of dicts: ``code``, ``what``, ``exact`` output,
        ``numpy`` output or ``None`` where numpy refuses, ``in_range``),
        ``ok`` (every output in ``0 .. out.max_code``, numpy == exact where it
        runs, 1.0 and above give full scale, 0 gives 0), ``int64`` (refusal or
        None), ``problems`` (list of str).
    """
    one = cfg.x_sat.one
    picks = edge_codes(cfg, rom, index)
    codes = [c for c, _ in picks]
    exact = evaluate_exact(cfg, rom, index, codes)
    # Both paths, not the dispatch: comparing them is what this check is for.
    refused = numpy_refusal(cfg)
    fast = ([None] * len(codes) if refused is not None
            else evaluate(cfg, rom, index, np.array(codes, dtype=np.int64)).tolist())
    rows, problems = [], []
    for (code, what), ye, yn in zip(picks, exact, fast):
        in_range = 0 <= ye <= cfg.out.max_code
        rows.append({"code": code, "what": what, "exact": ye, "numpy": yn, "in_range": in_range})
        if not in_range:
            problems.append(f"code {code} ({what}): output {ye} outside 0 .. {cfg.out.max_code}")
        if yn is not None and yn != ye:
            problems.append(f"code {code} ({what}): numpy {yn} != exact {ye}")
        if code >= one and ye != cfg.full_scale:
            problems.append(f"code {code} ({what}): {ye}, not full scale {cfg.full_scale}")
        if code == 0 and ye != 0:
            problems.append(f"code 0: output {ye}, not 0")
    return {"codes": rows, "ok": not problems, "int64": refused, "problems": problems}


def check_unit(cfg, cubic, allowance, name="case", max_codes=MAX_CODES):
    """Quantize ``cubic`` in ``cfg`` and measure its unit against the float unit and ``x^n``.

    Returns
    -------
    dict
        ``ok`` (False when the configuration is refused: ``error`` says why),
        ``quant_err`` (max over the checked codes of |fixed - float unit|),
        ``total_abs`` (max |fixed - x^n| on the checked codes), ``codes_checked``,
        ``codes_total`` (codes from the cutoff to 1.0; below the cutoff both
        units output 0), ``golden`` (:func:`_golden`'s info), ``edges``
        (:func:`check_edge_codes`), ``meets`` (quant_err <= allowance), ``widths``.
    """
    try:
        rom = build_rom(cfg, [(name, cubic)])
    except ConfigError as e:
        return {"ok": False, "error": str(e), "meets": False}
    one = cfg.x_sat.one
    codes, total = _codes_to_check(rom.codes(0).cutoff, one, max_codes)
    y, info = _golden(cfg, rom, codes)
    x = codes / one
    yv = y / cfg.out.one
    quant = float(np.max(np.abs(yv - cubic.unit(x)))) if codes.size else 0.0
    tot = float(np.max(np.abs(yv - np.power(x, cubic.n)))) if codes.size else 0.0
    edges = check_edge_codes(cfg, rom)
    return {"ok": True, "quant_err": quant, "total_abs": tot, "codes_checked": int(codes.size),
            "codes_total": int(total), "golden": info, "edges": edges,
            "meets": quant <= allowance and info["agree"] is not False and edges["ok"],
            "widths": {"structure": cfg.structure, "x": repr(cfg.x), "x2": repr(cfg.x2_format), "x3": repr(cfg.x3_format),
                       "a": repr(cfg.a), "b": repr(cfg.b), "c": repr(cfg.c), "out": repr(cfg.out),
                       "raw_bits": cfg.raw_bits()}}


def _base_scene(scene):
    if scene is not None:
        return scene
    return Scene("<defaults>", (), dict(DEFAULTS["datapath"]), dict(DEFAULTS["hardware"]))


def planned_widths(plan):
    """``plan``'s scene with ``[datapath]`` holding the widths ``plan`` actually has, and no budget.

    For a scene that gives a ``[budget]`` the widths are the ones the width
    search chose, not the scene's keys; variants of a scene (other widths,
    other structures) start from these.
    """
    cfg = plan.cfg
    dp = dict(plan.scene.datapath)
    dp.update({"input_bits": cfg.x.width, "coef_frac": cfg.a.frac_bits, "x2_frac": cfg.x2.frac_bits,
               "x3_frac": cfg.x3.frac_bits, "product_frac": cfg.pa.frac_bits})
    # The structure key stays the plan's scene's: a plan's configuration is
    # what its scene's [datapath] resolves to (a budget's search puts the
    # structure it chose there), so the same key gives the same structure.
    return replace(plan.scene, datapath=dp, budget=Budget())


def scene_budget(scene):
    """The scene's whole-range allowance on top of the float fit, or ``None``.

    From the scene's :class:`~cubispec.model.budget.Budget` bound on
    ``total_abs``: ``"fit + X"`` gives ``X`` (output ulps converted); a plain
    bound ``T`` is used as the allowance on top of the fit too (the reason
    says so). ``None`` when the scene gives no such bound, or one outside (0, 1).

    Returns
    -------
    (float, str) or None
        The allowance and where it comes from.
    """
    term = scene.budget.get("total_abs")
    if term is None:
        return None
    amount = scene.budget.threshold("total_abs", 1.0 / output_format(scene.datapath).one, 0.0)
    if not 0 < amount < 1:
        return None
    if term.relative_to_fit:
        return amount, f"the scene's [budget] total_abs = {term.text!r}"
    return amount, (f"the scene's [budget] total_abs = {term.text!r}, an absolute bound, used here as the "
                    "allowance on top of the float fit")


def _config(base, cubic, **overrides):
    """The scene's datapath (with ``overrides`` of its ``[datapath]`` keys) sized for ``cubic``."""
    sc = replace(base, datapath={**base.datapath, **overrides})
    return datapath_config(sc, [cubic])


def _x23_widths(base, cubic, allowance, input_bits, start):
    """The fewest x2 = x3 fraction bits of the direct form meeting ``allowance``
    at ``input_bits`` (:func:`~cubispec.model.widths.fewest_bits` from ``start``).

    Returns ``(bits or None, checks)`` with checks ``{bits: check_unit dict}``.
    """
    checks = {}

    def meets(bits):
        try:
            cfg = _config(base, cubic, input_bits=input_bits, x2_frac=bits, x3_frac=bits, structure="direct")
            checks[bits] = check_unit(cfg, cubic, allowance)
        except ConfigError as e:
            checks[bits] = {"ok": False, "error": str(e), "meets": False}
        return checks[bits]["meets"]

    return fewest_bits(meets, start, lo=1, hi=MAX_BITS), checks


def analyse_case(case, scene=None, allowance=DEFAULT_ALLOWANCE, variants=("interp", "minzero", "tuned")):
    """Everything :mod:`cubispec.analysis.stability` measures for one :class:`Case` (module docstring).

    Returns
    -------
    dict
        JSON-ready: ``label, group, n, q, g, variant``, ``fits`` (per variant:
        coefficients, reference, errors, cond), ``direct``, ``shifted``,
        ``input``, ``widths``, ``scene_config``, ``status`` (``"meets"``,
        ``"exceeds"``, or ``"refused"`` when the fit cannot be made:
        :mod:`cubispec.model.verdicts`), ``causes`` (list of str), ``notes``, ``message``.
    """
    base = _base_scene(scene)
    n = float(case.n)
    q, g = _levels(case.q, case.g)
    causes, notes = [], []
    try:
        main_cubic = fit(n, case.variant, q=None if case.variant == "tuned" else case.q,
                         g=None if case.variant == "tuned" else case.g)
    except ConfigError as e:
        return {"label": case.label, "group": case.group, "n": n, "q": q, "g": g, "variant": case.variant,
                "status": REFUSED, "causes": [f"fit: {e}"], "notes": notes, "message": f"{REFUSED}: fit: {e}"}

    # -- the float fits against mpmath
    fits, refs = {}, {}
    names = list(dict.fromkeys([case.variant, *variants]))
    for v in names:
        if v == "tuned" and case.group == "levels":
            continue   # tuned picks its own Q and G: nothing to vary
        cu = main_cubic if v == case.variant else fit(n, v, q=None if v == "tuned" else case.q,
                                                      g=None if v == "tuned" else case.g)
        entry = {"a": cu.a, "b": cu.b, "c": cu.c, "cutoff": cu.cutoff, "q": cu.q, "g": cu.g}
        ref = reference_coefficients(n, v, cu.q if v == "tuned" else q, cu.g if v == "tuned" else g)
        if ref is not None:
            refs[v] = ref
            entry.update(_coefficient_errors(cu, ref))
            entry["cond"] = ref["cond"]
        else:
            entry["cond"] = None
            if v == "minimax":
                entry["note"] = "no closed-form reference (a Remez optimum)"
        fits[v] = entry
    mine = fits[case.variant]
    if mine.get("function_bound") is not None and mine["function_bound"] > _FIT_TOL * allowance:
        causes.append(f"float64 fit inaccurate: the coefficients' error changes f by up to "
                      f"{mine['function_bound']:.3g} (> {_FIT_TOL:g} x budget; condition number "
                      f"{mine['cond']:.3g})")

    # -- the float unit's own error, and float64 evaluation of the direct form
    r, l, _, _ = zone_bounds(n, q, g)
    xs = dense_grid(n, l, main_cubic.cutoff)
    fe = zone_errors(xs, main_cubic.unit(xs), n, r, l)
    zone = xs[xs >= main_cubic.cutoff]
    ld = zone.astype(np.longdouble)
    A, B, C = (np.longdouble(v) for v in (main_cubic.a, main_cubic.b, main_cubic.c))
    eval_err = float(np.max(np.abs(main_cubic(zone) - ((A * ld + B) * ld + C) * ld))) if zone.size else 0.0

    # -- magnitudes in the two bases
    a, b, c = main_cubic.a, main_cubic.b, main_cubic.c
    direct = {"max_abs_coef": max(abs(a), abs(b), abs(c)),
              "int_bits": max(_int_bits(v, base.datapath["coef_frac"]) for v in (a, b, c)),
              "coef_int_rule": math.log2(0.18 * n * n), "float64_eval_err": eval_err}
    x_fmt = Format(False, 1, base.datapath["input_bits"] - 1)
    shift = shift_for_cutoff(cutoff_code(main_cubic, x_fmt), x_fmt.frac_bits)   # the unit's own k
    sh = shifted_magnitudes(a, b, c, shift)
    ref = refs.get(case.variant)
    if ref is not None:
        ref_sh = shifted_magnitudes(*(_mpf_fraction(ref[k]) for k in "abc"), shift)
        sh["reference"] = [ref_sh["q1"], ref_sh["q2"], ref_sh["q3"]]
        sh["max_abs_diff"] = max(abs(sh[k] - ref_sh[k]) for k in ("q1", "q2", "q3"))
    sh["max_abs_q"] = max(abs(sh["q1"]), abs(sh["q2"]), abs(sh["q3"]))
    sh["int_bits"] = max(_int_bits(sh[k], 12) for k in ("q1", "q2", "q3"))

    # -- the input floor
    w_scene = base.datapath["input_bits"] - 1
    need_full = input_frac_needed(n, allowance, 1.0)
    need_half = input_frac_needed(n, allowance, 0.5)
    inp = {"scene_frac": w_scene, "floor": power_step(n, w_scene, 1.0),
           "floor_half_step": power_step(n, w_scene, 0.5),
           "frac_needed": need_full, "frac_needed_round_to_nearest": need_half,
           "rule_log2n_plus_9": math.log2(n) + 9 + math.log2(1e-3 / allowance)}
    if w_scene <= 16:
        inp["floor_on_codes"], inp["floor_at_x"] = power_step_on_codes(n, w_scene)
    if inp["floor"] > allowance:
        # input_bits = 1 integer bit + the fraction bits
        causes.append(floor_cause(n, inp["floor"], allowance, w_scene + 1, need_full + 1, need_half + 1))

    # -- the scene's own widths for this cubic
    try:
        sc = check_unit(_config(base, main_cubic), main_cubic, allowance, case.label)
    except ConfigError as e:
        sc = {"ok": False, "error": str(e), "meets": False}
    if not sc["ok"]:
        causes.append(f"the scene's widths cannot hold this fit: {sc['error']}")
    else:
        if sc["golden"]["int64"]:
            notes.append(f"scene widths: {sc['golden']['int64']} (checked with the exact path)")
        if sc["quant_err"] > allowance:
            causes.append(f"datapath quantization error {sc['quant_err']:.3g} > budget {allowance:g} "
                          f"with the scene's widths (x2 {sc['widths']['x2']}, x3 {sc['widths']['x3']})")
        if sc["golden"]["agree"] is False:
            causes.append("numpy golden path disagrees with the exact path (silent overflow)")
        if not sc["edges"]["ok"]:
            causes.append("edge codes: " + "; ".join(sc["edges"]["problems"]))

    # -- every evaluation structure at the scene's widths, with the scene's input and with
    #    an input wide enough for the floor
    own = sc.get("widths", {}).get("structure") if sc.get("ok") else None
    wide_bits = max(base.datapath["input_bits"], need_full + 1)
    structures = {}
    for name in STRUCTURES:
        entry = {}
        for key, over in (("scene_input", {}), ("wide_input", {"input_bits": wide_bits})):
            if key == "scene_input" and name == own:
                entry[key] = _summary_check(sc)
                continue
            try:
                chk = check_unit(_config(base, main_cubic, structure=name, **over), main_cubic, allowance,
                                 case.label, max_codes=STRUCTURE_CODES)
            except ConfigError as e:
                chk = {"ok": False, "error": str(e), "meets": False}
            entry[key] = _summary_check(chk)
        entry["wide_input_bits"] = wide_bits
        structures[name] = entry

    # -- the widths the direct form needs, estimated and checked
    est = direct_estimate(n, allowance)
    in_bits = max(need_full, 1) + 1
    found, checks = _x23_widths(base, main_cubic, allowance, in_bits, est["x23_frac"])
    widths = {"estimate": est, "input_frac": need_full, "x23_frac": found,
              "checks": {str(k): _brief(v) for k, v in sorted(checks.items())}}
    if found is not None:
        chk = checks[found]
        widths["config"] = chk["widths"]
        widths["golden_path"] = chk["golden"]["path"]
        widths["int64"] = chk["golden"]["int64"]
        widths["quant_err"] = chk["quant_err"]
        if chk["golden"]["int64"]:
            notes.append(f"needed widths: numpy refuses ({chk['golden']['int64']}); checked with the exact path")
    else:
        widths["error"] = f"no x2/x3 width up to {MAX_BITS} bits meets the budget"

    status = MEETS if not causes else EXCEEDS
    message = (f"{MEETS} the budget with the scene's widths" if status == MEETS
               else f"{EXCEEDS}: " + "; ".join(causes))
    return {
        "label": case.label, "group": case.group, "n": n, "q": q, "g": g, "variant": case.variant,
        "budget": allowance, "fits": fits, "float_total_abs": fe.total_abs, "direct": direct,
        "shifted": sh, "input": inp, "scene_config": _summary_check(sc), "structures": structures,
        "widths": widths,
        "status": status, "causes": causes, "notes": notes, "message": message,
    }


def _summary_check(chk):
    if not chk.get("ok"):
        return {"ok": False, "error": chk.get("error"), "meets": False}
    return {"ok": True, "meets": chk["meets"], "quant_err": chk["quant_err"], "total_abs": chk["total_abs"],
            "codes_checked": chk["codes_checked"], "codes_total": chk["codes_total"],
            "golden_path": chk["golden"]["path"], "int64": chk["golden"]["int64"],
            "numpy_agrees_with_exact": chk["golden"]["agree"], "edges_ok": chk["edges"]["ok"],
            "edge_problems": chk["edges"]["problems"], "widths": chk["widths"]}


def _brief(chk):
    s = _summary_check(chk)
    return {k: s[k] for k in (("ok", "meets", "quant_err", "golden_path") if s["ok"] else ("ok", "error", "meets"))}


def stability(scene=None, plan=None, allowance=None, cases=None, progress=None):
    """Run every case and the edge-code checks of the scene's own unit.

    Parameters
    ----------
    scene : Scene, optional
        Its ``[datapath]`` widths are the ones judged (default: ``DEFAULTS``)
        and its materials are cases too.
    plan : Plan, optional
        The scene's plan: its materials' edge codes are checked in its own
        configuration and ROM.
    allowance : float, optional
        Whole-range absolute error on top of the float fit's error, in (0, 1);
        default the scene's (:func:`scene_budget`), else :data:`DEFAULT_ALLOWANCE`.
    cases : list of Case, optional
        Default :func:`default_cases`.
    progress : callable, optional
        Called with one-line messages.

    Returns
    -------
    dict
        ``budget`` (the allowance), ``budget_source``, ``scene``, ``mpmath``
        (its version), ``mp_digits``, ``cases`` (list of
        :func:`analyse_case` dicts), ``edges`` (per material of ``plan``),
        ``breaks`` (a short summary of where each structure stops working).
    """
    source = "given"
    if allowance is None:
        found = scene_budget(scene) if scene is not None else None
        allowance, source = found if found is not None else (DEFAULT_ALLOWANCE, "the default")
    if (isinstance(allowance, bool) or not isinstance(allowance, (int, float)) or not math.isfinite(allowance)
            or not 0 < allowance < 1):
        raise ConfigError(f"budget must be a number in (0, 1), not {allowance!r}")
    progress = progress or quiet
    cases = default_cases(scene) if cases is None else list(cases)
    base = planned_widths(plan) if plan is not None else scene
    out = []
    for i, case in enumerate(cases, 1):
        progress(f"stability {i}/{len(cases)}: {case.label}")
        out.append(analyse_case(case, base, allowance))
    edges = []
    if plan is not None:
        for i, (name, _) in enumerate(plan.cubics):
            e = check_edge_codes(plan.cfg, plan.rom, i)
            edges.append({"material": name, **e})
    return {"budget": allowance, "budget_source": source, "scene": None if scene is None else scene.path,
            "mpmath": mp.__version__, "mp_digits": MP_DIGITS,
            "cases": out, "edges": edges, "breaks": _breaks(out, allowance)}


def _breaks(cases, allowance):
    """Where each structure stops meeting the budget, from the n-grid cases."""
    grid = sorted((c for c in cases if c["group"] == "n" and "input" in c), key=lambda c: c["n"])
    lines = []

    def first(pred):
        for c in grid:
            if pred(c):
                return c["n"]
        return None

    n_floor = first(lambda c: c["input"]["floor"] > allowance)
    n_int64 = first(lambda c: c["scene_config"].get("ok") and c["scene_config"]["int64"])
    n_int64_needed = first(lambda c: c["widths"].get("int64"))
    worst_fit = max((c["fits"][c["variant"]].get("normwise_rel") or 0.0 for c in grid), default=0.0)
    shifted = [c["shifted"]["int_bits"] for c in grid]
    direct = [c["direct"]["int_bits"] for c in grid]
    if grid:
        w = grid[0]["input"]["scene_frac"]
        lines.append(f"input floor: the scene's {w} input fraction bits exceed the budget from n = "
                     f"{n_floor:.4g} on" if n_floor else "input floor: within the budget on the whole grid")
        lines.append(f"numpy int64 golden path: refuses the scene's widths from n = {n_int64:.4g} on"
                     if n_int64 else "numpy int64 golden path: holds the scene's widths on the whole grid")
        lines.append(f"numpy int64 golden path: refuses the widths the budget needs from n = "
                     f"{n_int64_needed:.4g} on" if n_int64_needed else
                     "numpy int64 golden path: holds the widths the budget needs on the whole grid")
        lines.append(f"float64 fit: worst normwise coefficient error {worst_fit:.2g} on the n grid")
        lines.append(f"coefficient integer bits (with sign): direct form {min(direct)} .. {max(direct)}, "
                     f"shifted basis {min(shifted)} .. {max(shifted)}")
    for name in STRUCTURES:
        def fails(c, key, name=name):
            chk = c.get("structures", {}).get(name, {}).get(key, {})
            return not chk.get("ok") or chk["quant_err"] > allowance
        n_scene = first(lambda c: fails(c, "scene_input"))
        n_wide = first(lambda c: fails(c, "wide_input"))
        n_np = first(lambda c, name=name: c.get("structures", {}).get(name, {}).get("wide_input", {}).get("int64"))
        if grid:
            lines.append(f"{name} structure, the scene's other widths: datapath error over the budget "
                         + (f"from n = {n_scene:.4g} on" if n_scene else "nowhere on the grid")
                         + " with the scene's input, "
                         + (f"from n = {n_wide:.4g} on" if n_wide else "nowhere on the grid")
                         + " with the input the floor needs"
                         + (f"; numpy int64 refuses it from n = {n_np:.4g} on" if n_np else
                            "; numpy int64 holds it everywhere"))
    levels = [c for c in cases if c["group"] == "levels" and c["status"] != MEETS
              and any(s.startswith("float64 fit") for s in c["causes"])]
    for c in levels:
        lines.append(f"{c['label']}: {c['causes'][0]}")
    return lines
