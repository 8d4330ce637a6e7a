"""The report's pictures (matplotlib, Agg): per material the Pareto plot, the curves and the
error curves; the stability plot.

Each ``_plot_*`` function returns the PNG's bytes, which the page carries
inside itself (:func:`cubispec.report.html.render_html`); each ``*_figure``
function returns the figure before it is drawn, for the tests that measure
where its text lands.

Every colour comes from :data:`OKABE_ITO`, and every method keeps one colour,
line style and marker in every plot (:data:`METHOD_STYLE`), so that a line
stays recognisable in grey print and to readers with a colour-vision
deficiency.
"""

import io
import math

import numpy as np

from cubispec.model import structures
from cubispec.model.baselines import exact, schlick
from cubispec.report.cost import AXES

__all__ = ["OKABE_ITO", "METHOD_STYLE", "point_numbers", "png_bytes", "pareto_figure", "curves_figure",
           "errors_figure", "cost_figure", "stability_figure"]


OKABE_ITO = {"black": "#000000", "orange": "#E69F00", "sky blue": "#56B4E9", "bluish green": "#009E73",
             "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "reddish purple": "#CC79A7"}
"""Okabe and Ito's eight colours, told apart under the common colour-vision deficiencies."""


METHOD_STYLE = {
    "exact": {"color": OKABE_ITO["black"], "ls": "-", "marker": "*"},
    "schlick": {"color": OKABE_ITO["vermillion"], "ls": "-", "marker": "o"},
    "cubic-interp": {"color": OKABE_ITO["blue"], "ls": "-", "marker": "o"},
    "cubic-minzero": {"color": OKABE_ITO["bluish green"], "ls": "--", "marker": "o"},
    "cubic-tuned": {"color": OKABE_ITO["reddish purple"], "ls": "-.", "marker": "o"},
    "cubic-minimax": {"color": OKABE_ITO["sky blue"], "ls": ":", "marker": "o"},
    "fixed": {"color": OKABE_ITO["orange"], "ls": "-", "marker": "s"},
    "hardware": {"color": OKABE_ITO["yellow"], "ls": "-", "marker": "D"},
}
"""Colour, line style and marker of each method: by row id, ``fixed`` for every golden-model row."""


_ZONES = {"blooming": {"color": OKABE_ITO["black"], "alpha": 0.06},
          "epicentre": {"color": OKABE_ITO["black"], "alpha": 0.15}}

_X_LABEL = r"$x = \cos\gamma$"


def _style(rid):
    return METHOD_STYLE.get(rid) or METHOD_STYLE["fixed" if rid.startswith("fixed") else "exact"]


def _figure(w, h, left=0.95, right=0.45, bottom=0.6, top=0.4, wspace=0.28):
    # matplotlib (about 0.45 s) only when a plot is drawn: every command imports this module (cli/main).
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=100)
    FigureCanvasAgg(fig)    # text is measured before the figure is saved (label placement, tests)
    # fixed margins in inches: tight_layout would cost about half of each plot's time. The right
    # margin holds half of the last x tick label ("1.000" at x = 1).
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, bottom=bottom / h, top=1.0 - top / h,
                        wspace=wspace)
    return fig


def png_bytes(fig):
    """The figure as PNG bytes, with no metadata that would change from run to run."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    return buf.getvalue()


#: Width (inches) of the key to the right of the axes: a key inside them would hide lines.
_KEY_IN = 2.6


def _side_key(fig, handles, labels=None, width=_KEY_IN, **kw):
    """The figure's key in the strip ``width`` inches wide that :func:`_figure` left on the right."""
    w = fig.get_figwidth()
    if labels is not None:
        kw["labels"] = labels
    return fig.legend(handles=handles, loc="center left", bbox_to_anchor=(1.0 - (width - 0.1) / w, 0.5), fontsize=7.5,
                      frameon=False, handlelength=2.4, **kw)


def _plot_range(l):
    return max(0.0, 1.0 - 3.0 * (1.0 - l))


def _shade_zones(ax, r, l, lo):
    ax.axvspan(max(l, lo), r, lw=0, label="blooming zone", **_ZONES["blooming"])
    ax.axvspan(r, 1.0, lw=0, label="epicentre", **_ZONES["epicentre"])


def _cubic_lines(ax, sec, cubics, x, values):
    for v, cu in cubics.items():
        main = v == sec["variant"]
        st = _style(f"cubic-{v}")
        ax.plot(x, values(cu), color=st["color"], ls=st["ls"], lw=2.0 if main else 1.3,
                label=f"cubic {v}" + (" (the scene's)" if main else ""))


def curves_figure(sec, cubics, fixed):
    """The specular term by each method on a linear and a log scale."""
    n, r, l = sec["n"], sec["zones"]["r"], sec["zones"]["l"]
    lo = _plot_range(l)
    x = 1.0 - (1.0 - lo) * np.linspace(1.0, 0.0, 2001)
    fx, fy, _ = fixed
    keep = fx >= lo
    fig = _figure(11 + _KEY_IN, 4.4, right=_KEY_IN + 0.4)
    for k, (ax, scale) in enumerate(zip(fig.subplots(1, 2), ("linear", "log"))):
        _shade_zones(ax, r, l, lo)
        ax.plot(x, exact(x, n), color=_style("exact")["color"], lw=2.4, label=r"$x^n$")
        _cubic_lines(ax, sec, cubics, x, lambda cu: cu.unit(x))
        st = _style("schlick")
        ax.plot(x, np.clip(schlick(x, n), 0, 1), color=st["color"], ls=st["ls"], lw=1.4, label="Schlick")
        ax.step(fx[keep], fy[keep], where="post", color=_style("fixed")["color"], lw=1.0,
                label="golden model, scene widths")
        ax.set_yscale(scale)
        if scale == "log":
            ax.set_ylim(1e-5, 1.5)
        ax.set_xlim(lo, 1.0)
        ax.set_xlabel(_X_LABEL)
        ax.set_ylabel(r"specular term $y$ ($x^n$ or its substitute)")
        ax.set_title(f"{sec['name']}, n = {n:g}: {scale} scale")
    _side_key(fig, *ax.get_legend_handles_labels())
    return fig


def errors_figure(sec, cubics, fixed):
    """Each method's error against ``x^n``, signed and (log scale) absolute."""
    n, r, l = sec["n"], sec["zones"]["r"], sec["zones"]["l"]
    lo = _plot_range(l)
    x = 1.0 - (1.0 - lo) * np.linspace(1.0, 0.0, 4001)
    ref = exact(x, n)
    fx, fy, _ = fixed
    keep = fx >= lo
    fe = fy[keep] - exact(fx[keep], n)
    sch = np.clip(schlick(x, n), 0, 1) - ref
    fig = _figure(11 + _KEY_IN, 4.4, right=_KEY_IN + 0.4)
    for k, ax in enumerate(fig.subplots(1, 2)):
        shown = (lambda e: e) if k == 0 else np.abs
        _shade_zones(ax, r, l, lo)
        _cubic_lines(ax, sec, cubics, x, lambda cu: shown(cu.unit(x) - ref))
        st = _style("schlick")
        ax.plot(x, shown(sch), color=st["color"], ls=st["ls"], lw=1.4, label="Schlick")
        ax.plot(fx[keep], shown(fe), ".", ms=2.0, color=_style("fixed")["color"], zorder=4,
                label="golden model, scene widths\n(each input code)")
        ax.set_xlim(lo, 1.0)
        ax.set_xlabel(_X_LABEL)
        if k == 0:
            ax.axhline(0.0, color=OKABE_ITO["black"], lw=0.6)
            ax.set_ylabel(r"error $y - x^n$")
            ax.set_title(f"{sec['name']}, n = {n:g}: error of each method")
        else:
            ax.set_yscale("log")
            ax.set_ylim(1e-7, 1.0)
            ax.set_ylabel(r"absolute error $|y - x^n|$ (log scale)")
            ax.set_title(f"{sec['name']}: absolute error")
    _side_key(fig, *ax.get_legend_handles_labels(), markerscale=3)
    return fig


def point_numbers(sec):
    """``{row id: number}`` of the rows the Pareto plot draws, numbered 1, 2, ... in the rows' order.

    The plot writes these numbers beside its points and the page's table
    shows them beside each method, so that a crowded corner of the plot
    needs no long labels.
    """
    drawn = [row["id"] for row in sec["rows"]
             if row["time_per_eval_s"] is not None and row["pareto_error"] is not None]
    return {rid: k for k, rid in enumerate(drawn, 1)}


#: Pareto points closer than this on the screen (pixels) share one label.
_NEAR_PX = 11.0

_FLOOR = 1e-18   # the exact row's rounding error can be 0 on a log axis


def _groups(screen, near):
    """Single-link groups of the screen points ``[(number, px, py)]`` closer than ``near``."""
    parent = list(range(len(screen)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for i, (_, xi, yi) in enumerate(screen):
        for j in range(i):
            _, xj, yj = screen[j]
            if math.hypot(xi - xj, yi - yj) < near:
                parent[root(i)] = root(j)
    out = {}
    for i, p in enumerate(screen):
        out.setdefault(root(i), []).append(p)
    return sorted(out.values(), key=lambda g: min(k for k, _, _ in g))


def _overlap(a, b):
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def _label_points(ax, pts, fontsize=8):
    """Write each point's number beside it, where it overlaps no other label, point or the axes' edge.

    ``pts`` is ``[(number, x, y)]`` in data coordinates (the axes' limits
    already set). Points that nearly coincide share one label ("6, 7, 9").
    Each label takes the first free place on rings of growing distance; a
    label set away from its points gets a thin leader line.
    """
    from matplotlib.transforms import Bbox  # only when drawing, as in _figure
    renderer = ax.figure.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    screen = [(k, *ax.transData.transform((x, y))) for k, x, y in pts]
    taken = [Bbox.from_extents(px - 6, py - 6, px + 6, py + 6) for _, px, py in screen]
    directions = [(1, 0), (1, 1), (0, 1), (1, -1), (0, -1), (-1, 1), (-1, 0), (-1, -1)]
    placed = []
    for group in _groups(screen, _NEAR_PX):
        text = ", ".join(str(k) for k, _, _ in sorted(group))
        gx0, gx1 = min(p[1] for p in group), max(p[1] for p in group)
        gy0, gy1 = min(p[2] for p in group), max(p[2] for p in group)
        best = None
        for dist in (7, 14, 24, 38, 56):
            for dx, dy in directions:
                lx = gx1 + dist if dx > 0 else gx0 - dist if dx < 0 else (gx0 + gx1) / 2
                ly = gy1 + dist if dy > 0 else gy0 - dist if dy < 0 else (gy0 + gy1) / 2
                # in pixels (transform None): overlaps are a matter of the screen, not of the data
                t = ax.text(lx, ly, text, transform=None, fontsize=fontsize, zorder=5,
                            ha={1: "left", 0: "center", -1: "right"}[dx],
                            va={1: "bottom", 0: "center", -1: "top"}[dy])
                box = t.get_window_extent(renderer).padded(1.5)
                inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0
                          and box.y1 <= frame.y1)
                cost = sum(_overlap(box, o) for o in taken) + (0.0 if inside else 1e9)
                if best is None or cost < best[0]:
                    if best is not None:
                        best[1].remove()
                    best = (cost, t, box, dist)
                else:
                    t.remove()
                if cost == 0.0:
                    break
            if best[0] == 0.0:
                break
        _, t, box, dist = best
        taken.append(box)
        placed.append(t)
        if dist > 14:
            cx, cy = (gx0 + gx1) / 2, (gy0 + gy1) / 2
            ex = min(max(cx, box.x0), box.x1)
            ey = min(max(cy, box.y0), box.y1)
            ax.plot([cx, ex], [cy, ey], transform=None, color=OKABE_ITO["black"], lw=0.5, alpha=0.6, zorder=4)
    return placed


def _log_limits(values, pad):
    lo, hi = min(values), max(values)
    return lo / 10 ** pad, hi * 10 ** pad


def pareto_figure(sec):
    """Error against time per result, every row a numbered point; the key on the right."""
    key = 3.3     # the rows' own labels are long
    fig = _figure(11.4 + key, 5.6, right=key + 0.4, wspace=0.3)
    numbers = point_numbers(sec)
    pts = [row for row in sec["rows"] if row["id"] in numbers]
    for k, ax in enumerate(fig.subplots(1, 2)):
        shown = pts if k == 0 else [row for row in pts if row["kind"] != "reference"]
        ys = [max(row["pareto_error"], _FLOOR) for row in shown]
        ts = [row["time_per_eval_s"] for row in shown]
        for row, t, y in zip(shown, ts, ys):
            st = _style(row["id"])
            lo, hi = row.get("time_spread_s") or (t, t)
            if hi > lo:
                ax.errorbar(t, y, xerr=[[t - lo], [hi - t]], fmt="none", ecolor=st["color"], elinewidth=1.2,
                            capsize=3, zorder=2)
            ax.scatter(t, y, s=90 if st["marker"] == "*" else 42, color=st["color"], marker=st["marker"],
                       edgecolors=OKABE_ITO["black"], linewidths=0.6, zorder=3)
            if row["on_front"]:
                ax.scatter(t, y, s=190, facecolors="none", edgecolors=OKABE_ITO["black"], linewidths=1.1, zorder=3)
        front = sorted((row for row in shown if row["on_front"]), key=lambda row: row["time_per_eval_s"])
        if front:
            ax.step([row["time_per_eval_s"] for row in front], [max(row["pareto_error"], _FLOOR) for row in front],
                    where="post", color=OKABE_ITO["black"], ls="--", lw=0.9, zorder=2)
        ax.set_xscale("log")
        ax.set_yscale("log")
        spans = [v for row in shown for v in (row.get("time_spread_s") or ())]
        ax.set_xlim(*_log_limits(ts + spans, 0.25))
        ax.set_ylim(*_log_limits(ys, 0.35 if k == 0 else 0.12))
        ax.set_xlabel("time per result (s): software measured here, hardware 1 / clock")
        ax.set_ylabel(r"whole-range max abs error $\max|y - x^n|$")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"{sec['name']}, n = {sec['n']:g}: error against time" if k == 0
                     else "the same without the exact reference")
        _label_points(ax, [(numbers[row["id"]], t, y) for row, t, y in zip(shown, ts, ys)])
    _numbered_key(fig, [(numbers[row["id"]], row["label"], _style(row["id"])) for row in pts],
                  "ringed: on the Pareto front", key)
    return fig


def _numbered_key(fig, entries, ring, width):
    """The key of a plot whose points are numbered: ``entries`` are
    ``(number, label, style)``; ``ring`` says what a ringed point is."""
    from matplotlib.lines import Line2D  # only when drawing, as in _figure
    handles = [Line2D([], [], ls="none", marker=st["marker"], color=st["color"], markeredgecolor=OKABE_ITO["black"],
                      markeredgewidth=0.6, markersize=9 if st["marker"] == "*" else 6.5, label=f"{k}  {label}")
               for k, label, st in entries]
    handles.append(Line2D([], [], ls="--", color=OKABE_ITO["black"], lw=0.9, marker="o", markersize=10,
                          markerfacecolor="none", markeredgecolor=OKABE_ITO["black"], label=ring))
    _side_key(fig, handles, width=width, title="key: the number beside each point", title_fontsize=8)


# The colour and marker pairs the structures take in registry order: one
# pair each, so that a new structure gets its own.
_STRUCTURE_PAIRS = (("blue", "o"), ("vermillion", "s"), ("bluish green", "^"), ("black", "*"), ("orange", "D"),
                    ("reddish purple", "v"), ("sky blue", "P"), ("yellow", "X"))

#: Colour and marker of each evaluation structure (the registry,
#: :mod:`cubispec.model.structures`, in order) in the cost chart.
STRUCTURE_STYLE = {name: {"color": OKABE_ITO[colour], "marker": marker}
                   for name, (colour, marker) in zip(structures.NAMES, _STRUCTURE_PAIRS)}


def cost_figure(cost):
    """Worst error against each hardware cost (:data:`cubispec.report.cost.AXES`), every unit a
    numbered point, each axis's front ringed; ``None`` without points."""
    pts = cost["points"]
    if not pts:
        return None
    key = 3.3
    fig = _figure(14.4 + key, 4.6, right=key + 0.4, wspace=0.32)
    numbers = {pt["id"]: k for k, pt in enumerate(pts, 1)}
    # The unit's own target names the axes (cost["axes"]; the default target's before it was recorded).
    for ax, (axis, title) in zip(fig.subplots(1, 3), cost.get("axes", AXES)):
        shown = [pt for pt in pts if pt[axis] is not None]
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        shape = cost.get("dsp_shape", "18x18")
        ax.set_xlabel((title if axis != "dsp" or cost["measured"] else f"DSP blocks ({shape}, by the tiling rule)")
                      + (f" on {cost['target']}" if axis == "dsp" and "target" in cost else ""))
        ax.set_ylabel(r"worst max abs error $\max|y - x^n|$")
        if not shown:
            ax.text(0.5, 0.5, "not synthesised\n(--no-synth)", transform=ax.transAxes, ha="center", va="center")
            continue
        for pt in shown:
            st = STRUCTURE_STYLE[pt["structure"]]
            ax.scatter(pt[axis], pt["error"], s=48, color=st["color"], marker=st["marker"],
                       edgecolors=OKABE_ITO["black"], linewidths=0.6, zorder=3)
            if pt["id"] in cost["fronts"][axis]:
                ax.scatter(pt[axis], pt["error"], s=190, facecolors="none", edgecolors=OKABE_ITO["black"],
                           linewidths=1.1, zorder=3)
        front = sorted((pt for pt in shown if pt["id"] in cost["fronts"][axis]), key=lambda pt: pt[axis])
        ax.step([pt[axis] for pt in front], [pt["error"] for pt in front], where="post", color=OKABE_ITO["black"],
                ls="--", lw=0.9, zorder=2)
        xs = [pt[axis] for pt in shown]
        lo, hi = min(xs), max(xs)
        pad = max(1.0, 0.12 * (hi - lo))
        ax.set_xlim(max(0.0, lo - pad), hi + pad)
        ax.set_ylim(*_log_limits([pt["error"] for pt in shown], 0.3))
        ax.set_title(f"error against {title.split(' (')[0].split(':')[0]}")
        _label_points(ax, [(numbers[pt["id"]], pt[axis], pt["error"]) for pt in shown])
    _numbered_key(fig, [(numbers[pt["id"]], pt["label"], STRUCTURE_STYLE[pt["structure"]]) for pt in pts],
                  "ringed: on that cost's front", key)
    return fig


def stability_figure(stab):
    """Coefficient magnitudes and conditioning, and the widths a budget needs, against ``n``;
    ``None`` without cases on the ``n`` grid."""
    grid = sorted((c for c in stab["cases"] if c["group"] == "n" and "direct" in c), key=lambda c: c["n"])
    if not grid:
        return None
    n = [c["n"] for c in grid]
    c = OKABE_ITO
    fig = _figure(11, 4.4)
    a1, a2 = fig.subplots(1, 2)
    a1.loglog(n, [g["direct"]["max_abs_coef"] for g in grid], "o-", color=c["blue"],
              label="max |a|,|b|,|c| (direct)")
    a1.loglog(n, [g["shifted"]["max_abs_q"] for g in grid], "s--", color=c["vermillion"],
              label="max |q1|,|q2|,|q3| (shifted)")
    conds = [g["fits"][g["variant"]].get("cond") for g in grid]
    if all(v is not None for v in conds):
        a1.loglog(n, conds, "^-.", color=c["bluish green"], label="condition number of the 3x3 system")
    a1.set_xlabel("shininess n")
    a1.set_ylabel("magnitude (dimensionless)")
    a1.set_title("coefficient magnitudes and conditioning")
    a1.legend(fontsize=7)
    a1.grid(True, which="both", alpha=0.3)
    a2.semilogx(n, [g["input"]["frac_needed"] for g in grid], "o-", color=c["blue"],
                label="input fraction bits (floor <= budget)")
    a2.semilogx(n, [g["widths"]["x23_frac"] or np.nan for g in grid], "s-", color=c["orange"],
                label="x2/x3 fraction bits (measured)")
    a2.semilogx(n, [g["widths"]["estimate"]["x23_frac"] for g in grid], ":", color=c["black"], lw=1.6,
                label="estimate 2 log2 n + 8 + log2(1e-3 / budget)")
    a2.semilogx(n, [g["direct"]["int_bits"] for g in grid], "^--", color=c["bluish green"],
                label="coefficient integer bits, direct")
    a2.semilogx(n, [g["shifted"]["int_bits"] for g in grid], "v-.", color=c["reddish purple"],
                label="coefficient integer bits, shifted")
    a2.axhline(grid[0]["input"]["scene_frac"], color=c["sky blue"], lw=1.2, ls="--",
               label="scene's input fraction bits")
    a2.set_xlabel("shininess n")
    a2.set_ylabel("bits")
    a2.set_title(f"widths for a budget of {stab['budget']:g}")
    a2.legend(fontsize=7)
    a2.grid(True, which="both", alpha=0.3)
    return fig


def _plot_pareto(sec):
    return png_bytes(pareto_figure(sec))


def _plot_curves(sec, cubics, fixed):
    return png_bytes(curves_figure(sec, cubics, fixed))


def _plot_errors(sec, cubics, fixed):
    return png_bytes(errors_figure(sec, cubics, fixed))


def _plot_cost(cost):
    fig = cost_figure(cost)
    return None if fig is None else png_bytes(fig)


def _plot_stability(stab):
    fig = stability_figure(stab)
    return None if fig is None else png_bytes(fig)
