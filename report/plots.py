"""The report's pictures (matplotlib, Agg): per material the Pareto plot, the curves and the
error curves; the stability plot.
"""

import numpy as np

from cubispec.model.baselines import exact, schlick

def _figure(w, h):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=100)
    # fixed margins: tight_layout would cost about half of each plot's time
    fig.subplots_adjust(left=0.8 / w, right=1.0 - 0.15 / w, bottom=0.55 / h, top=1.0 - 0.35 / h, wspace=0.22)
    return fig


def _save(fig, path):
    fig.savefig(path, dpi=100, metadata={"Software": None})


def _plot_range(l):
    return max(0.0, 1.0 - 3.0 * (1.0 - l))


def _shade_zones(ax, r, l, lo):
    ax.axvspan(max(l, lo), r, color="tab:blue", alpha=0.10, lw=0, label="blooming zone")
    ax.axvspan(r, 1.0, color="tab:red", alpha=0.10, lw=0, label="epicentre")


def _plot_curves(sec, cubics, fixed, path):
    n, r, l = sec["n"], sec["zones"]["r"], sec["zones"]["l"]
    lo = _plot_range(l)
    x = 1.0 - (1.0 - lo) * np.linspace(1.0, 0.0, 2001)
    fx, fy, _ = fixed
    keep = fx >= lo
    fig = _figure(11, 4.2)
    for k, (ax, scale) in enumerate(zip(fig.subplots(1, 2), ("linear", "log"))):
        _shade_zones(ax, r, l, lo)
        ax.plot(x, exact(x, n), color="black", lw=2.2, label="x^n")
        for v, cu in cubics.items():
            main = v == sec["variant"]
            ax.plot(x, cu.unit(x), lw=1.6 if main else 0.9, ls="-" if main else "--",
                    label=f"cubic {v}" + (" (scene)" if main else ""))
        ax.plot(x, np.clip(schlick(x, n), 0, 1), color="tab:orange", lw=1.4, label="Schlick")
        ax.step(fx[keep], fy[keep], where="post", color="tab:brown", lw=0.9, alpha=0.8,
                label="golden, scene widths")
        ax.set_yscale(scale)
        if scale == "log":
            ax.set_ylim(1e-5, 1.5)
        ax.set_xlim(lo, 1.0)
        ax.set_xlabel("x = cos(gamma)")
        ax.set_title(f"{sec['name']}, n = {n:g}: {scale} scale")
        if k == 0:
            ax.legend(fontsize=7, loc="upper left")
    _save(fig, path)


def _plot_errors(sec, cubics, fixed, path):
    n, r, l = sec["n"], sec["zones"]["r"], sec["zones"]["l"]
    lo = _plot_range(l)
    x = 1.0 - (1.0 - lo) * np.linspace(1.0, 0.0, 4001)
    ref = exact(x, n)
    fx, fy, _ = fixed
    keep = fx >= lo
    fig = _figure(11, 4.2)
    axes = fig.subplots(1, 2)
    curves = [(f"cubic {v}", cu.unit(x) - ref) for v, cu in cubics.items()]
    curves.append(("Schlick", np.clip(schlick(x, n), 0, 1) - ref))
    for k, ax in enumerate(axes):
        _shade_zones(ax, r, l, lo)
        for label, e in curves:
            ax.plot(x, e if k == 0 else np.abs(e), lw=1.0, label=label)
        fe = fy[keep] - exact(fx[keep], n)
        ax.plot(fx[keep], fe if k == 0 else np.abs(fe), ".", ms=1.5, color="tab:brown",
                label="golden, scene widths (codes)")
        ax.set_xlim(lo, 1.0)
        ax.set_xlabel("x = cos(gamma)")
        if k == 0:
            ax.axhline(0.0, color="black", lw=0.6)
            ax.set_title(f"{sec['name']}: error, method - x^n")
            ax.legend(fontsize=7)
        else:
            ax.set_yscale("log")
            ax.set_ylim(1e-7, 1.0)
            ax.set_title(f"{sec['name']}: |error| (log)")
    _save(fig, path)


_SHORT = {"exact": "exact", "schlick": "Schlick", "cubic-interp": "interp", "cubic-minzero": "minzero",
          "cubic-tuned": "tuned", "cubic-minimax": "minimax", "fixed-scene": "golden", "hardware": "hardware"}


def _plot_pareto(sec, path):
    fig = _figure(13, 5.2)
    pts = [row for row in sec["rows"] if row["time_per_eval_s"] is not None and row["pareto_error"] is not None]
    colors = {"reference": "black", "float": "tab:blue", "fixed": "tab:green", "hardware": "tab:red"}
    names = {"reference": "exact (reference)", "float": "float64 software", "fixed": "golden model (software)",
             "hardware": "hardware unit"}
    for k, ax in enumerate(fig.subplots(1, 2)):
        shown = pts if k == 0 else [row for row in pts if row["kind"] != "reference"]
        for j, row in enumerate(sorted(shown, key=lambda row: row["time_per_eval_s"])):
            y = max(row["pareto_error"], 1e-18)
            ax.scatter(row["time_per_eval_s"], y, s=70 if row["on_front"] else 28, color=colors[row["kind"]],
                       edgecolors="gold" if row["on_front"] else "none", linewidths=2.0, zorder=3)
            ax.annotate(_SHORT.get(row["id"], row["id"].replace("fixed-", "golden ").replace("fixed", "golden ")),
                        (row["time_per_eval_s"], y), textcoords="offset points", xytext=(5, 3 + 9 * (j % 3)),
                        fontsize=7)
        front = sorted((row for row in shown if row["on_front"]), key=lambda row: row["time_per_eval_s"])
        if front:
            ax.step([row["time_per_eval_s"] for row in front], [max(row["pareto_error"], 1e-18) for row in front],
                    where="post", color="gold", lw=1.2, zorder=2, label="Pareto front (all rows)")
        for kind, c in colors.items():
            if k == 0 or kind != "reference":
                ax.scatter([], [], color=c, label=names[kind])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time per result (s): software measured here, hardware 1/clock")
        ax.grid(True, which="both", alpha=0.3)
        if k == 0:
            ax.set_ylabel("whole-range max abs error")
            ax.set_title(f"{sec['name']}, n = {sec['n']:g}: error against run time (front ringed)")
            ax.legend(fontsize=7, loc="center right")
        else:
            ax.set_title("the same without the exact reference")
    _save(fig, path)


def _plot_stability(stab, path):
    grid = sorted((c for c in stab["cases"] if c["group"] == "n" and "direct" in c), key=lambda c: c["n"])
    if not grid:
        return False
    n = [c["n"] for c in grid]
    fig = _figure(11, 4.2)
    a1, a2 = fig.subplots(1, 2)
    a1.loglog(n, [c["direct"]["max_abs_coef"] for c in grid], "o-", label="max |a|,|b|,|c| (direct)")
    a1.loglog(n, [c["shifted"]["max_abs_q"] for c in grid], "s-", label="max |q1|,|q2|,|q3| (shifted)")
    conds = [c["fits"][c["variant"]].get("cond") for c in grid]
    if all(v is not None for v in conds):
        a1.loglog(n, conds, "^-", label="condition number of the 3x3 system")
    a1.set_xlabel("n")
    a1.set_title("coefficient magnitudes and conditioning")
    a1.legend(fontsize=7)
    a1.grid(True, which="both", alpha=0.3)
    a2.semilogx(n, [c["input"]["frac_needed"] for c in grid], "o-", label="input fraction bits (floor <= budget)")
    a2.semilogx(n, [c["widths"]["x23_frac"] or np.nan for c in grid], "s-", label="x2/x3 fraction bits (measured)")
    a2.semilogx(n, [c["widths"]["estimate"]["x23_frac"] for c in grid], "k:",
                label="estimate 2 log2 n + 8 + log2(1e-3 / budget)")
    a2.semilogx(n, [c["direct"]["int_bits"] for c in grid], "^-", label="coefficient integer bits, direct")
    a2.semilogx(n, [c["shifted"]["int_bits"] for c in grid], "v-", label="coefficient integer bits, shifted")
    a2.axhline(grid[0]["input"]["scene_frac"], color="gray", lw=0.8, ls="--", label="scene's input fraction bits")
    a2.set_xlabel("n")
    a2.set_title(f"widths for a budget of {stab['budget']:g}")
    a2.legend(fontsize=7)
    a2.grid(True, which="both", alpha=0.3)
    _save(fig, path)
    return True
