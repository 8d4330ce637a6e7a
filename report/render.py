"""Rendered Blinn-Phong spheres: what the cubic unit looks like next to ``x^n`` and Schlick.

One sphere per material, orthographic view along ``+z``, one directional
light, ``x = N.H`` per pixel (:func:`sphere`). Per material:

* **exact**: ``x^n`` on the float ``N.H``;
* **cubic (fixed point)**: the golden model of the scene's unit on the input
  codes of ``N.H`` (rounded to nearest, as a shader would feed the unit);
* **Schlick**: ``x / (n - n x + x)`` on the float ``N.H``;
* the absolute differences of the two substitutes from exact, each on its
  own colour scale from 0 to its maximum, with a colour bar in the specular
  term's units and the maximum printed under it.

The shown spheres add a dim diffuse term for shape; the differences are of the
specular term alone. Everything is deterministic: the same scene gives the
same PNG bytes (matplotlib's default style, no ``Software`` metadata).
"""

import os

import numpy as np

from cubispec.model.baselines import exact, schlick
from cubispec.model.errors import ConfigError
from cubispec.model.golden import output_codes

__all__ = ["SIZE", "LIGHT", "VIEW", "sphere", "specular_images", "render_figure", "render_scene", "png_metadata"]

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


def _vec(v):
    return "(" + ", ".join(f"{float(t):.3f}" for t in _unit(v)) + ")"


def render_figure(plan, size=SIZE, light=LIGHT, view=VIEW, dpi=100):
    """The figure of :func:`render_scene`, before it is drawn, and the images behind it.

    Returns
    -------
    fig : matplotlib.figure.Figure
        Rows are materials; columns exact, cubic (fixed point), Schlick,
        |cubic - exact|, |Schlick - exact|, each difference with its own
        colour bar in the specular term's units.
    rows : list of dict
        :func:`specular_images` of each material.
    """
    # matplotlib (about 0.45 s) only when a figure is drawn: the report's modules
    # are imported by every command (cli/main).
    import matplotlib.style
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = [specular_images(plan, i, size, light, view) for i in range(len(plan.cubics))]
    cols = ("exact x^n", "cubic, fixed point", "Schlick", "|cubic - exact|", "|Schlick - exact|")
    height = 2.35 * len(rows) + 0.75
    with matplotlib.style.context("default"):
        fig = Figure(figsize=(2.0 * len(cols) + 1.4, height), dpi=dpi)
        FigureCanvasAgg(fig)    # the tests measure the figure's text before it is saved
        # a narrow empty column keeps the first difference's colour bar clear of the second image
        grid = fig.subplots(len(rows), len(cols) + 1, squeeze=False,
                            gridspec_kw={"width_ratios": (1, 1, 1, 1, 0.22, 1)})
        for r in range(len(rows)):
            grid[r][4].set_axis_off()
        axes = [[line[c] for c in (0, 1, 2, 3, 5)] for line in grid]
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
                # each difference keeps its own scale: the cubic's is many times smaller than
                # Schlick's, and one shared scale would show it black
                shown_d = ax.imshow(np.where(im["mask"], d, 0.0), cmap="magma", vmin=0.0,
                                    vmax=top if top > 0 else 1.0, interpolation="nearest")
                bar = fig.colorbar(shown_d, cax=ax.inset_axes((1.04, 0.0, 0.07, 1.0)))
                bar.ax.tick_params(labelsize=7)
                bar.ax.yaxis.get_offset_text().set_fontsize(7)
                ax.set_xlabel(f"max {top:.3g}", fontsize=8)
            for c in range(len(cols)):
                ax = axes[r][c]
                ax.set_xticks([])
                ax.set_yticks([])
                if r == 0:
                    ax.set_title(cols[c], fontsize=9)
            axes[r][0].set_ylabel(f"{im['name']}\nn = {im['n']:g}", fontsize=9)
        fig.suptitle(f"Blinn-Phong, {size}x{size} per sphere, light {_vec(light)}, view {_vec(view)}\n"
                     "differences: |substitute - exact| of the specular term (0 .. 1), each with its own "
                     "colour bar", fontsize=9)
        fig.subplots_adjust(left=0.5 / fig.get_figwidth(), right=1.0 - 0.75 / fig.get_figwidth(),
                            bottom=0.25 / height, top=1.0 - 0.85 / height, wspace=0.12, hspace=0.22)
    return fig, rows


def render_scene(plan, out, size=SIZE, light=LIGHT, view=VIEW, dpi=100):
    """Render every material of ``plan`` into one PNG, written to ``out`` (a path or a binary file).

    Rows are materials; columns exact, cubic (fixed point), Schlick,
    |cubic - exact|, |Schlick - exact| (:func:`render_figure`).

    Returns
    -------
    dict
        ``size``, ``light``, ``view``, ``half_vector``, ``materials`` (per
        material ``name``, ``n``, ``max_diff_fixed``, ``max_diff_schlick``,
        ``mean_diff_fixed``, ``mean_diff_schlick`` over the sphere's pixels)
        and ``highlight_pixels``; ``file`` too when ``out`` is a path.
    """
    import matplotlib.style  # only when drawing, as in render_figure
    fig, rows = render_figure(plan, size, light, view, dpi)
    with matplotlib.style.context("default"):
        fig.savefig(out, format="png", dpi=dpi, metadata=png_metadata())
    mats = []
    for im in rows:
        m = im["mask"]
        mats.append({"name": im["name"], "n": im["n"], "max_diff_fixed": im["max_diff_fixed"],
                     "max_diff_schlick": im["max_diff_schlick"],
                     "mean_diff_fixed": float(im["diff_fixed"][m].mean()),
                     "mean_diff_schlick": float(im["diff_schlick"][m].mean())})
    L, V = _unit(light), _unit(view)
    res = {"size": size, "light": [float(v) for v in L], "view": [float(v) for v in V],
           "half_vector": [float(v) for v in _unit(L + V)], "materials": mats,
           "highlight_pixels": {im["name"]: int(np.count_nonzero(im["exact"] > 0.5 / 255)) for im in rows}}
    if isinstance(out, (str, os.PathLike)):
        res["file"] = str(out)
    return res
