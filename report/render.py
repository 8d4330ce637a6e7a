"""Rendered Blinn-Phong spheres: what the cubic unit looks like next to ``x^n`` and Schlick.

One sphere per material, orthographic view along ``+z``, one directional
light, ``x = N.H`` per pixel (:func:`sphere`). Per material:

* **exact**: ``x^n`` on the float ``N.H``;
* **cubic (fixed point)**: the golden model of the scene's unit on the input
  codes of ``N.H`` (rounded to nearest, as a shader would feed the unit);
* **Schlick**: ``x / (n - n x + x)`` on the float ``N.H``;
* the absolute differences of the two substitutes from exact, each scaled so
  that its own maximum is white, with the maximum and the scale printed under
  it.

The shown spheres add a dim diffuse term for shape; the differences are of the
specular term alone. Everything is deterministic: the same scene gives the
same PNG bytes (matplotlib's default style, no ``Software`` metadata).
"""

import numpy as np

from cubispec.model.baselines import exact, schlick
from cubispec.model.errors import ConfigError
from cubispec.model.golden import output_codes

__all__ = ["SIZE", "LIGHT", "VIEW", "sphere", "specular_images", "render_scene", "png_metadata"]

SIZE = 128
"""Pixels per side of each sphere image."""

LIGHT = (-0.45, 0.55, 1.0)
"""Direction towards the light (normalised when used)."""

VIEW = (0.0, 0.0, 1.0)
"""Direction towards the viewer."""

_AMBIENT, _DIFFUSE = 0.04, 0.30


def png_metadata():
    """PNG metadata that makes matplotlib's output depend only on the pixels."""
    return {"Software": None}


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def sphere(size=SIZE, light=LIGHT, view=VIEW):
    """Per-pixel ``N.H`` and ``N.L`` of a unit sphere filling a ``size`` x ``size`` image.

    Returns
    -------
    mask : bool array (size, size)
        Pixels whose centre lies on the sphere.
    ndoth, ndotl : float arrays (size, size)
        ``clip(N.H, 0, 1)`` and ``clip(N.L, 0, 1)`` (0 off the sphere).
    """
    if not isinstance(size, int) or isinstance(size, bool) or size < 8:
        raise ConfigError(f"size must be an integer >= 8, not {size!r}")
    L, V = _unit(light), _unit(view)
    H = _unit(L + V)
    c = (np.arange(size, dtype=float) + 0.5) / size * 2.0 - 1.0
    px, py = np.meshgrid(c, -c)
    rr = px * px + py * py
    mask = rr < 1.0
    pz = np.sqrt(np.clip(1.0 - rr, 0.0, 1.0))
    ndoth = np.where(mask, np.clip(px * H[0] + py * H[1] + pz * H[2], 0.0, 1.0), 0.0)
    ndotl = np.where(mask, np.clip(px * L[0] + py * L[1] + pz * L[2], 0.0, 1.0), 0.0)
    return mask, ndoth, ndotl


def _golden_values(cfg, rom, index, codes):
    """Golden outputs (values) for an array of input codes, evaluating each distinct code once."""
    uniq, inv = np.unique(codes.ravel(), return_inverse=True)
    y = output_codes(cfg, rom, index, uniq)
    return (y[inv] / cfg.out.one).reshape(codes.shape)


def specular_images(plan, index, size=SIZE, light=LIGHT, view=VIEW):
    """The specular term of material ``index`` by each method, and the differences.

    Returns
    -------
    dict
        ``mask``, ``ndotl``, ``exact``, ``fixed``, ``schlick`` (float arrays),
        ``diff_fixed``, ``diff_schlick`` (absolute differences from exact) and
        their maxima ``max_diff_fixed``, ``max_diff_schlick``.
    """
    name, cubic = plan.cubics[index]
    cfg = plan.cfg
    mask, x, ndotl = sphere(size, light, view)
    one = cfg.x_sat.one
    codes = np.minimum(np.floor(x * one + 0.5), one).astype(np.int64)   # round to nearest
    ex = np.where(mask, exact(x, cubic.n), 0.0)
    fx = np.where(mask, _golden_values(cfg, plan.rom, index, codes), 0.0)
    sc = np.where(mask, np.clip(schlick(x, cubic.n), 0.0, 1.0), 0.0)
    d_f, d_s = np.abs(fx - ex), np.abs(sc - ex)
    return {"name": name, "n": cubic.n, "mask": mask, "ndotl": ndotl, "exact": ex, "fixed": fx,
            "schlick": sc, "diff_fixed": d_f, "diff_schlick": d_s,
            "max_diff_fixed": float(d_f.max()), "max_diff_schlick": float(d_s.max())}


def _shade(spec, ndotl, mask):
    """A displayable grey sphere: dim ambient + diffuse, plus the white specular term."""
    return np.where(mask, np.clip(_AMBIENT + _DIFFUSE * ndotl + spec, 0.0, 1.0), 1.0)


def render_scene(plan, path, size=SIZE, light=LIGHT, view=VIEW, dpi=100):
    """Render every material of ``plan`` into one PNG at ``path``.

    Rows are materials; columns exact, cubic (fixed point), Schlick,
    |cubic - exact|, |Schlick - exact|.

    Returns
    -------
    dict
        ``file``, ``size``, ``light``, ``view`` and ``materials`` (per material
        ``name``, ``n``, ``max_diff_fixed``, ``max_diff_schlick``,
        ``mean_diff_fixed``, ``mean_diff_schlick`` over the sphere's pixels).
    """
    import matplotlib.style
    from matplotlib.figure import Figure

    rows = [specular_images(plan, i, size, light, view) for i in range(len(plan.cubics))]
    cols = ("exact x^n", "cubic, fixed point", "Schlick", "|cubic - exact|", "|Schlick - exact|")
    with matplotlib.style.context("default"):
        fig = Figure(figsize=(2.0 * len(cols), 2.35 * len(rows) + 0.6), dpi=dpi)
        axes = fig.subplots(len(rows), len(cols), squeeze=False)
        for r, im in enumerate(rows):
            shown = [_shade(im["exact"], im["ndotl"], im["mask"]), _shade(im["fixed"], im["ndotl"], im["mask"]),
                     _shade(im["schlick"], im["ndotl"], im["mask"])]
            for c in range(3):
                ax = axes[r][c]
                ax.imshow(shown[c], cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest")
                ax.set_xlabel(f"peak {[im['exact'], im['fixed'], im['schlick']][c].max():.4f}", fontsize=8)
            for c, key in ((3, "diff_fixed"), (4, "diff_schlick")):
                ax = axes[r][c]
                d = im[key]
                top = float(d.max())
                scale = 1.0 / top if top > 0 else 1.0
                ax.imshow(np.where(im["mask"], d * scale, 0.0), cmap="magma", vmin=0.0, vmax=1.0,
                          interpolation="nearest")
                ax.set_xlabel(f"max {top:.3g}" + (f" (shown x{scale:.3g})" if top > 0 else ""), fontsize=8)
            for c in range(len(cols)):
                ax = axes[r][c]
                ax.set_xticks([])
                ax.set_yticks([])
                if r == 0:
                    ax.set_title(cols[c], fontsize=9)
            axes[r][0].set_ylabel(f"{im['name']}\nn = {im['n']:g}", fontsize=9)
        def vec(v):
            return "(" + ", ".join(f"{float(t):.3f}" for t in _unit(v)) + ")"
        fig.suptitle(f"Blinn-Phong, {size}x{size} per sphere, light {vec(light)}, view {vec(view)}\n"
                     "differences: of the specular term, each scaled to its own max", fontsize=9)
        fig.subplots_adjust(left=0.06, right=0.99, bottom=0.03, top=1.0 - 0.75 / (2.35 * len(rows) + 0.6),
                            wspace=0.08, hspace=0.22)
        fig.savefig(path, dpi=dpi, metadata=png_metadata())
    mats = []
    for im in rows:
        m = im["mask"]
        mats.append({"name": im["name"], "n": im["n"], "max_diff_fixed": im["max_diff_fixed"],
                     "max_diff_schlick": im["max_diff_schlick"],
                     "mean_diff_fixed": float(im["diff_fixed"][m].mean()),
                     "mean_diff_schlick": float(im["diff_schlick"][m].mean())})
    L, V = _unit(light), _unit(view)
    return {"file": str(path), "size": size, "light": [float(v) for v in L], "view": [float(v) for v in V],
            "half_vector": [float(v) for v in _unit(L + V)], "materials": mats,
            "highlight_pixels": {im["name"]: int(np.count_nonzero(im["exact"] > 0.5 / 255)) for im in rows}}

