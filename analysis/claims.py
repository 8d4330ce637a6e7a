"""The paper's accuracy claims, re-measured.

``make docs`` (:mod:`cubispec.report.docs`) regenerates ``docs/paper-claims.md``;
``tests/analysis/test_claims.py`` checks that the committed file equals
:func:`render_markdown` of :func:`paper_claims`.
"""

import math
import numbers

import numpy as np

from cubispec.model.baselines import schlick
from cubispec.model.errors import ConfigError
from cubispec.model.fit import DEFAULT_G, DEFAULT_Q, fit
from cubispec.model.metrics import artifacts, dense_grid, zone_errors
from cubispec.tools.versions import stamp

#: The distributions whose versions the page's numbers depend on.
DOC_TOOLS = ("numpy", "mpmath")

__all__ = ["METRICS", "paper_claims", "render_markdown", "main"]

_UNIFORM_POINTS = (1 << 20) + 1
_SCAN_POINTS = (1 << 17) + 1     # coarser uniform grids for the search of "ratio = 17"

METRICS = (
    # key, description, grid, statistic of ZoneErrors ("mse" = rms**2)
    ("max_abs", "max abs error over [0, 1]", "dense", "total_abs"),
    ("mean_abs_x", "mean abs error, uniform in x over [0, 1]", "x", "mean_abs"),
    ("rms_x", "RMS error, uniform in x", "x", "rms"),
    ("mse_x", "MSE, uniform in x", "x", "mse"),
    ("mean_abs_angle", "mean abs error, uniform in the angle over [0, pi/2]", "angle", "mean_abs"),
    ("rms_angle", "RMS error, uniform in the angle", "angle", "rms"),
    ("mse_angle", "MSE, uniform in the angle", "angle", "mse"),
    ("epicentre_abs", "epicentre max abs error", "dense", "epicentre_abs"),
    ("epicentre_rel", "epicentre max relative error", "dense", "epicentre_rel"),
    ("blooming_abs", "blooming max abs error", "dense", "blooming_abs"),
)
"""The metrics under which Schlick's error is divided by the cubic's."""

# n values scanned for the n at which a metric's ratio would be 17
_SCAN = (4.0, 6.0, 10.0, 15.0, 22.0, 33.0, 50.0, 75.0, 110.0, 170.0, 250.0, 400.0, 650.0,
         1000.0, 2200.0, 4600.0, 10000.0)
_BISECT = 7


def _uniform(points):
    x = np.linspace(0.0, 1.0, points)
    ang = np.cos(np.linspace(0.5 * math.pi, 0.0, points))
    ang[0], ang[-1] = 0.0, 1.0
    return {"x": x, "angle": ang}


def _stat(errors, stat):
    return errors.rms ** 2 if stat == "mse" else getattr(errors, stat)


def _measure(n, keys=None, points=_UNIFORM_POINTS):
    """Each metric of the interp cubic and of Schlick at ``n``, and their ratio."""
    cubic = fit(n, "interp")
    wanted = [m for m in METRICS if keys is None or m[0] in keys]
    grids = _uniform(points) if any(m[2] != "dense" for m in wanted) else {}
    errs = {}
    for name in sorted({m[2] for m in wanted}):
        x = dense_grid(n, cubic.l, cubic.cutoff) if name == "dense" else grids[name]
        errs[name] = (zone_errors(x, cubic.unit(x), n, cubic.r, cubic.l),
                      zone_errors(x, np.clip(schlick(x, n), 0.0, 1.0), n, cubic.r, cubic.l))
    out = {}
    for key, _, grid, stat in wanted:
        mine, theirs = (_stat(e, stat) for e in errs[grid])
        out[key] = {"cubic": mine, "schlick": theirs,
                    "ratio": theirs / mine if mine > 0 else math.inf}
    return out, cubic, errs


def _about_17(ratio):
    return 16.5 <= ratio < 17.5


def _crossings():
    """For each metric, the n in [4, 1e4] at which Schlick/cubic = 17 (or None)."""
    scan = [_measure(n, points=_SCAN_POINTS)[0] for n in _SCAN]
    found = {}
    for key, *_ in METRICS:
        ratios = [m[key]["ratio"] for m in scan]
        hits = []
        for i in range(len(_SCAN) - 1):
            lo, hi = math.log(_SCAN[i]), math.log(_SCAN[i + 1])
            flo, fhi = ratios[i] - 17.0, ratios[i + 1] - 17.0
            if flo == 0.0:
                hits.append(_SCAN[i])
                continue
            if flo * fhi >= 0.0:
                continue
            for _ in range(_BISECT):
                mid = 0.5 * (lo + hi)
                fm = _measure(math.exp(mid), {key}, _SCAN_POINTS)[0][key]["ratio"] - 17.0
                if fm * flo > 0.0:
                    lo, flo = mid, fm
                else:
                    hi = mid
            hits.append(math.exp(0.5 * (lo + hi)))
        found[key] = hits
    return found


def _dip(cubic):
    """The bare cubic's local minimum inside [l, r], if any: (x, f(x))."""
    a, b, c = cubic.a, cubic.b, cubic.c
    disc = b * b - 3.0 * a * c
    if a == 0.0 or disc < 0.0:
        return None
    xm = (-b + math.sqrt(disc)) / (3.0 * a)       # the larger root of f': the local minimum
    if cubic.l < xm < cubic.r:
        return xm, float(cubic(xm))
    return None


def paper_claims(n=45):
    """Measure each accuracy claim of the paper for the interp cubic (Q = 0.5, G = 1/18).

    Parameters
    ----------
    n : float, optional
        The exponent the claims are checked at (the paper's example is 45).

    Returns
    -------
    dict
        ``n``, ``q``, ``g``, ``cubic`` (its fields), ``claims`` (a list of
        dicts with ``id``, ``claim``, ``limit``, ``measured``, ``holds``,
        ``verdict``), ``ratios`` (for ``n`` and for 100: each metric of
        :data:`METRICS` with the cubic's and Schlick's value and their
        ratio), ``about_17`` (the metrics whose ratio at ``n`` rounds to
        17), ``schlick_epicentre_rel`` and ``crossings`` (per metric, the
        exponents in [4, 1e4] at which the ratio would be 17).
    """
    if (isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Real)
            or not math.isfinite(float(n)) or n < 1):
        raise ConfigError(f"n must be a finite number >= 1, not {n!r}")
    n = float(n)
    ratios = {}
    for m in dict.fromkeys((n, 100.0)):
        ratios[m] = _measure(m)[0]
    here, cubic, errs = _measure(n, {"epicentre_rel"})
    dense = errs["dense"][0]
    dip = _dip(cubic)
    art = artifacts(cubic)
    x = dense_grid(n, cubic.l, cubic.cutoff)
    zone = x >= cubic.l
    mono_zone = bool(np.all(np.diff(cubic.unit(x[zone])) >= 0))
    near = [k for k, v in ratios[n].items() if _about_17(v["ratio"])]
    claims = [
        {"id": "epicentre_rel", "claim": "epicentre: max relative error <= 3 %",
         "limit": 0.03, "measured": dense.epicentre_rel,
         "holds": dense.epicentre_rel <= 0.03},
        {"id": "epicentre_abs", "claim": "epicentre: max absolute error <= 0.02",
         "limit": 0.02, "measured": dense.epicentre_abs,
         "holds": dense.epicentre_abs <= 0.02},
        {"id": "blooming_abs", "claim": "blooming zone: max absolute error <= 0.1",
         "limit": 0.1, "measured": dense.blooming_abs,
         "holds": dense.blooming_abs <= 0.1},
        {"id": "blooming_monotone", "claim": "blooming zone: the curve decays monotonically to G",
         "limit": cubic.g, "measured": None if dip is None else dip[1],
         "dip_x": None if dip is None else dip[0],
         "holds": mono_zone and "non-monotone" not in art},
        {"id": "seventeen", "claim": "17 times smaller error than Schlick's function",
         "limit": 17.0, "measured": {k: v["ratio"] for k, v in ratios[n].items()},
         "holds": bool(near)},
    ]
    for c in claims:
        c["verdict"] = "holds" if c["holds"] else "does not hold"
    return {
        "n": n,
        "q": DEFAULT_Q,
        "g": DEFAULT_G,
        "cubic": cubic.as_dict(),
        "claims": claims,
        "ratios": ratios,
        "about_17": near,
        "schlick_epicentre_rel": ratios[n]["epicentre_rel"]["schlick"],
        "crossings": _crossings(),
    }


# ---------------------------------------------------------------- rendering

def _g(v, digits=4):
    return f"{v:.{digits}g}"


def _pct(v):
    return f"{100.0 * v:.2f} %"


def _measured(claim):
    cid, v = claim["id"], claim["measured"]
    if cid == "epicentre_rel":
        return _pct(v)
    if cid in ("epicentre_abs", "blooming_abs"):
        return f"{v:.4f}"
    if cid == "blooming_monotone":
        if v is None:
            return "no dip in [l, r]"
        return f"dips to {v:.4f} at x = {claim['dip_x']:.5f}, then rises back to G at l"
    best = min(v.items(), key=lambda kv: abs(kv[1] - 17.0))
    return f"closest ratio {best[1]:.1f}x ({best[0]})"


def _limit(claim):
    cid, v = claim["id"], claim["limit"]
    if cid == "epicentre_rel":
        return "<= " + _pct(v)
    if cid == "blooming_monotone":
        return f"monotone on [l, r], down to G = {v:.4f}"
    if cid == "seventeen":
        return "a ratio of about 17 (16.5 .. 17.5)"
    return f"<= {v:g}"


def render_markdown(claims):
    """The claims dict of :func:`paper_claims` as the Markdown of ``docs/paper-claims.md``."""
    n = claims["n"]
    c = claims["cubic"]
    desc = {k: d for k, d, _, _ in METRICS}
    lines = [
        "# The paper's claims, re-measured",
        "",
        "<!-- Generated by `make docs` (cubispec.analysis.claims); do not edit by hand",
        "     (tests/analysis/test_claims.py compares this file with the code). -->",
        stamp(DOC_TOOLS),
        "",
        f"The paper's example: variant 1 (`interp`) at n = {_g(n)}, Q = {_g(claims['q'])}, "
        f"G = 1/18, i.e. `a = {c['a']:.6g}`, `b = {c['b']:.6g}`, `c = {c['c']:.6g}`, "
        f"epicentre `x >= r = {c['r']:.6f}`, blooming `l = {c['l']:.6f} <= x < r`, "
        f"output 0 below `l`.",
        "",
        "How it is measured: the unit (cubic clamped to [0, 1], 0 below the cutoff) and "
        "Schlick's `x / (n - n x + x)` (clamped, no cutoff) against `x**n` in float64, with "
        "`model.metrics.zone_errors`: the max errors on `dense_grid` (2^16 points on the "
        "zone region, 2^14 below it), the means uniform in x on 2^20 + 1 equally spaced "
        "points of [0, 1], those uniform in the angle on `cos` of 2^20 + 1 equally spaced "
        "angles of [0, pi/2].",
        "",
        "## Verdicts",
        "",
        "| claim | paper's bound | measured | verdict |",
        "|---|---|---|---|",
    ]
    for cl in claims["claims"]:
        lines.append(f"| {cl['claim']} | {_limit(cl)} | {_measured(cl)} | {cl['verdict']} |")
    mono = claims["claims"][3]
    if mono["holds"]:
        why = "The curve is monotone on [l, 1]."
    elif mono["measured"] is not None:
        why = ("The monotonicity claim fails: the cubic's local minimum lies inside the "
               "blooming zone, so as x falls towards `l` the curve first dips below G and then "
               "rises back to G (the artifact the paper's tuning of Q is meant to remove; see "
               "`docs/fitting.md`).")
    else:
        why = "The monotonicity claim fails: the unit is not monotone on [l, 1]."
    lines += [
        "",
        why,
        "",
        "## \"17 times smaller error than Schlick's function\"",
        "",
        "The paper does not say under which metric. Schlick's error divided by the cubic's:",
        "",
    ]
    ns = list(claims["ratios"])
    head = "| metric | " + " | ".join(f"cubic, n = {_g(m)} | Schlick | ratio" for m in ns) + " |"
    lines += [head, "|---|" + "---|---|---|" * len(ns)]
    for key, *_ in METRICS:
        cells = []
        for m in ns:
            v = claims["ratios"][m][key]
            cells.append(f"{_g(v['cubic'], 3)} | {_g(v['schlick'], 3)} | {v['ratio']:.2f}")
        lines.append(f"| {desc[key]} | " + " | ".join(cells) + " |")
    near = claims["about_17"]
    lines += [""]
    if near:
        lines.append(f"At n = {_g(n)} the ratio is about 17 under: "
                     + ", ".join(desc[k] for k in near) + ".")
    else:
        lines.append(f"At n = {_g(n)} no metric gives a ratio of about 17 (16.5 .. 17.5).")
    lines += [
        f"Schlick's own max relative error in the epicentre is "
        f"{_pct(claims['schlick_epicentre_rel'])}, which may be where the figure 17 comes from.",
        "",
        "The exponents (searched over n in [4, 1e4], interp cubic with Q = 0.5, G = 1/18, "
        "uniform grids of 2^17 + 1 points) at which a metric's ratio would be exactly 17:",
        "",
        "| metric | n with ratio 17 |",
        "|---|---|",
    ]
    for key, *_ in METRICS:
        hits = claims["crossings"][key]
        lines.append(f"| {desc[key]} | " + (", ".join(f"{h:.2g}" if h < 100 else f"{h:.3g}"
                                                      for h in hits) or "none") + " |")
    lines.append("")
    return "\n".join(lines)


def main():
    """Print :func:`render_markdown` of :func:`paper_claims` to stdout."""
    print(render_markdown(paper_claims()), end="")


if __name__ == "__main__":
    main()
