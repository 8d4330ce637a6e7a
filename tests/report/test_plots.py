"""The report's figures: numbered Pareto points whose labels do not collide, every axis labelled,
one colour-blind-safe palette, nothing outside the figure."""

import itertools

import pytest
from matplotlib.colors import to_hex, to_rgba

from cubispec.analysis import stability as stab_mod
from cubispec.model.fit import VARIANTS, fit, zone_bounds
from cubispec.model.scene import load_scene, plan as make_plan
from cubispec.report import plots
from cubispec.report.build import fixed_outputs
from cubispec.report.render import render_figure
from util import REPORT_SCENE


PALETTE = {c.lower() for c in plots.OKABE_ITO.values()}


def _row(rid, kind, t, e, front=False, label=None):
    return {"id": rid, "kind": kind, "label": label or rid, "time_per_eval_s": t, "pareto_error": e,
            "on_front": front}


def crowded_section():
    """Rows placed as a real report places them, where labels used to pile up: five golden-model rows
    within a few per cent of each other, three cubics in one spot, a refused row with no point."""
    rows = [_row("exact", "reference", 6.0e-8, 5e-17, True, "exact x^n (float64 pow)"),
            _row("schlick", "float", 4.5e-8, 0.20),
            _row("cubic-interp", "float", 1.25e-7, 0.105),
            _row("cubic-minzero", "float", 1.28e-7, 0.108),
            _row("cubic-tuned", "float", 1.1e-7, 0.075),
            _row("cubic-minimax", "float", 1.5e-7, 0.046),
            _row("fixed-scene", "fixed", 1.30e-6, 0.105),
            _row("fixed-4", "fixed", 1.36e-6, 0.48),
            _row("fixed+4", "fixed", 1.38e-6, 0.104),
            _row("fixed-horner", "fixed", 1.02e-6, 0.105),
            _row("fixed-shifted", "fixed", 1.08e-6, 0.105),
            _row("fixed-wide", "fixed", None, None, label="refused"),
            _row("hardware", "hardware", 1.0e-8, 0.105, True, "hardware unit (100 MHz)")]
    return {"name": "chrome", "n": 1000.0, "rows": rows}


def _draw(fig):
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    return renderer


def _inside_figure(fig):
    renderer = _draw(fig)
    box = fig.get_tightbbox(renderer)       # inches; every drawn artist, tick labels and keys too
    w, h = fig.get_size_inches()
    tol = 0.01
    title = fig.axes[0].get_title() or fig.get_suptitle()
    assert box.x0 >= -tol and box.y0 >= -tol and box.x1 <= w + tol and box.y1 <= h + tol, \
        f"{title!r}: drawn over {box.bounds} (inches), the figure is {w:g} x {h:g}"


def _colours(ax):
    """Every colour the data of ``ax`` is drawn in (lines, markers, shaded spans), transparent ones aside."""
    out = []
    for line in ax.lines:
        out += [line.get_color(), line.get_markerfacecolor(), line.get_markeredgecolor()]
    for coll in ax.collections:
        out += list(coll.get_facecolors()) + list(coll.get_edgecolors())
    for patch in ax.patches:
        out.append(patch.get_facecolor())
    return {to_hex(c) for c in out if not (isinstance(c, str) and c == "none") and to_rgba(c)[3] > 0}


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    p = tmp_path_factory.mktemp("plots") / "scene.toml"
    p.write_text(REPORT_SCENE)
    return make_plan(load_scene(p))


def _material_figures(plan):
    for i, (name, cubic) in enumerate(plan.cubics):
        r, l, _, _ = zone_bounds(cubic.n)
        sec = {"name": name, "n": cubic.n, "variant": "interp", "zones": {"r": r, "l": l}}
        cubics = {v: fit(cubic.n, v) for v in VARIANTS}
        fixed = fixed_outputs(plan.cfg, plan.rom, i)
        yield plots.curves_figure(sec, cubics, fixed)
        yield plots.errors_figure(sec, cubics, fixed)


@pytest.fixture(scope="module")
def stability_fig():
    st = stab_mod.stability(cases=[stab_mod.Case(f"n = {n:g}", n) for n in (8.0, 45.0, 1000.0)])
    return plots.stability_figure(st)


def test_point_numbers_follow_the_rows_and_skip_rows_without_a_point():
    numbers = plots.point_numbers(crowded_section())
    assert list(numbers) == [r["id"] for r in crowded_section()["rows"] if r["time_per_eval_s"] is not None]
    assert list(numbers.values()) == list(range(1, 13))
    assert "fixed-wide" not in numbers


def test_pareto_labels_do_not_overlap_and_name_every_point():
    sec = crowded_section()
    fig = plots.pareto_figure(sec)
    renderer = _draw(fig)
    numbers = plots.point_numbers(sec)
    left, right = fig.axes[:2]
    for ax, drawn in ((left, set(numbers.values())), (right, set(numbers.values()) - {numbers["exact"]})):
        labels = [t for t in ax.texts if t.get_text()]
        boxes = [t.get_window_extent(renderer) for t in labels]
        frame = ax.get_window_extent(renderer)
        for t, b in zip(labels, boxes):
            assert frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0 and b.y1 <= frame.y1, t.get_text()
        for (ta, a), (tb, b) in itertools.combinations(zip(labels, boxes), 2):
            assert not a.overlaps(b), (ta.get_text(), tb.get_text())
        named = [int(k) for t in labels for k in t.get_text().split(", ")]
        assert sorted(named) == sorted(drawn)             # each point named once
    key = [t.get_text() for t in fig.legends[0].get_texts()]
    for row in sec["rows"]:
        if row["id"] in numbers:
            assert f"{numbers[row['id']]}  {row['label']}" in key
    _inside_figure(fig)


def test_every_figure_stays_inside_its_edges(plan, stability_fig):
    """The tick at x = 1 ("1.000" at n = 1000) and the keys used to run past the right edge."""
    figs = [plots.pareto_figure(crowded_section()), stability_fig, render_figure(plan)[0],
            *_material_figures(plan)]
    for fig in figs:
        _inside_figure(fig)
    chrome_curves = list(_material_figures(plan))[2]
    ticks = [t.get_text() for t in chrome_curves.axes[0].get_xticklabels()]
    assert "1.000" in ticks


def test_every_axis_has_a_label_with_its_quantity(plan, stability_fig):
    figs = [plots.pareto_figure(crowded_section()), stability_fig, *_material_figures(plan)]
    for fig in figs:
        for ax in fig.axes[:2]:
            assert ax.get_xlabel() and ax.get_ylabel(), ax.get_title()
    pareto = figs[0].axes[0]
    assert "(s)" in pareto.get_xlabel() and "x^n" in pareto.get_ylabel()
    for fig in figs[2:]:
        assert all(r"\cos\gamma" in ax.get_xlabel() for ax in fig.axes[:2])
        assert all("x^n" in ax.get_ylabel() for ax in fig.axes[:2])


def test_one_palette_and_distinct_lines(plan, stability_fig):
    figs = [plots.pareto_figure(crowded_section()), stability_fig, *_material_figures(plan)]
    for fig in figs:
        for ax in fig.axes[:2]:
            assert _colours(ax) <= PALETTE, (ax.get_title(), _colours(ax) - PALETTE)
    for fig in figs[2:]:
        for ax in fig.axes[:2]:
            lines = [ln for ln in ax.lines if not ln.get_label().startswith("_")]
            # Schlick and minzero were both orange, told apart only by a dash
            colours = [to_hex(ln.get_color()) for ln in lines]
            assert len(set(colours)) == len(colours), [ln.get_label() for ln in lines]
            cubic_styles = [ln.get_linestyle() for ln in lines if ln.get_label().startswith("cubic")]
            assert len(cubic_styles) == len(VARIANTS) and len(set(cubic_styles)) == len(VARIANTS)
    assert len(set(plots.OKABE_ITO.values())) == 8


def test_difference_maps_have_colour_bars_in_the_terms_units(plan):
    fig, rows = render_figure(plan)
    _draw(fig)
    bars = [c for ax in fig.axes for c in ax.child_axes if getattr(c, "_colorbar", None) is not None]
    assert len(bars) == 2 * len(rows)
    tops = sorted(v for im in rows for v in (im["max_diff_fixed"], im["max_diff_schlick"]))
    assert sorted(b.get_ylim()[1] for b in bars) == pytest.approx(tops, rel=1e-12)
    assert all(b.get_ylim()[0] == 0.0 for b in bars)


def cost_chart():
    """Five units, two of them nearly at one point (their labels must not collide)."""
    pts = [{"id": f"u{k}", "label": f"unit {k}", "structure": s, "error": e, "dsp": d, "logic": lg, "latency": lt}
           for k, (s, e, d, lg, lt) in enumerate([("direct", 0.1077, 13, 2217, 19), ("direct", 0.1081, 13, 1297, 17),
                                                  ("direct", 0.1079, 14, 2186, 19), ("horner", 0.1077, 8, 1735, 22),
                                                  ("shifted", 0.1080, 5, 1151, 20)])]
    fronts = {"dsp": ["u3", "u4"], "logic": ["u3", "u4"], "latency": ["u0", "u1"]}
    return {"points": pts, "fronts": fronts, "measured": True}


def test_the_cost_chart_is_inside_its_edges_labelled_and_numbered():
    fig = plots.cost_figure(cost_chart())
    _inside_figure(fig)
    axes = fig.axes[:3]
    assert [ax.get_xlabel() for ax in axes] == ["DSP blocks (MULT18X18D)", "logic cells: LUT4 + 2 x CCU2C + FF",
                                                "latency (clock cycles)"]
    assert all("x^n" in ax.get_ylabel() for ax in axes)
    for ax in axes:
        assert _colours(ax) <= PALETTE
        labels = [t for t in ax.texts if t.get_text()]
        numbers = sorted(int(n) for t in labels for n in t.get_text().split(", "))
        assert numbers == [1, 2, 3, 4, 5], ax.get_xlabel()       # every unit named once
        r = fig.canvas.get_renderer()
        boxes = [t.get_window_extent(r) for t in labels]
        assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:]), ax.get_xlabel()


def test_every_structure_has_a_cost_chart_style():
    from cubispec.model.datapath import ALL_STRUCTURES
    assert set(plots.STRUCTURE_STYLE) == set(ALL_STRUCTURES)
