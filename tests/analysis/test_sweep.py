"""cubispec sweep: grid, CSV agreeing with the golden model, plots, parallel and Dask paths, bad --vary."""

import csv
import io
import math

import numpy as np
import pytest

from cubispec.analysis import sweep
from cubispec.cli.main import main as cli_main
from cubispec.hw.pipeline import pipeline
from cubispec.model.errors import ConfigError
from cubispec.model.golden import evaluate
from cubispec.model.scene import parse_scene, plan
from cubispec.model.unit import UnitSpec

TINY = """
[datapath]
input_bits = 9
output_bits = 8

[hardware]
multiplier_stages = 1

[[material]]
name = "dull"
n = 5

[[material]]
name = "shiny"
n = 45
"""

VARY = ["--vary", "coef_frac=4:8:2", "--vary", "x2_frac=8,12", "--vary", "x3_frac=12"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "tiny.toml").write_text(TINY)
    return d


@pytest.fixture(scope="module")
def local_run(tiny):
    out = tiny / "local"
    rc = cli_main(["sweep", str(tiny / "tiny.toml"), *VARY, "-o", str(out), "--quiet"])
    assert rc == 0
    return out


def _rows(out):
    return list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))


def test_csv_columns_and_grid(local_run):
    text = (local_run / "sweep.csv").read_text()
    header = text.splitlines()[0].split(",")
    assert header == ["point", "coef_frac", "x2_frac", "x3_frac", *sweep.COLUMNS]
    for col in ("total_abs", "epicentre_rel", "blooming_abs", "fit_total_abs", "dsp18", "register_bits",
                "rom_bits", "latency", "multipliers", "multiplier_widths"):
        assert col in header
    rows = _rows(local_run)
    assert len(rows) == 3 * 2 * 2            # points x materials
    points = {(r["coef_frac"], r["x2_frac"], r["x3_frac"]) for r in rows}
    assert points == {(str(c), str(x2), "12") for c in (4, 6, 8) for x2 in (8, 12)}
    assert [r["material"] for r in rows[:2]] == ["dull", "shiny"]


def _direct(coef_frac, x2_frac, x3_frac):
    """The unit of a grid point, planned from a scene text written here."""
    text = TINY.replace("output_bits = 8", f"output_bits = 8\ncoef_frac = {coef_frac}\nx2_frac = {x2_frac}\n"
                        f"x3_frac = {x3_frac}")
    return plan(parse_scene(text, "direct.toml"))


def test_numbers_agree_with_direct_golden_evaluation(local_run):
    for r in _rows(local_run):
        p = _direct(int(r["coef_frac"]), int(r["x2_frac"]), int(r["x3_frac"]))
        i = [name for name, _ in p.cubics].index(r["material"])
        cubic = p.cubics[i][1]
        codes = np.arange(p.cfg.x_sat.one + 1)
        x = codes / p.cfg.x_sat.one
        y = evaluate(p.cfg, p.rom, i, codes) / p.cfg.out.one
        err = np.abs(y - x ** cubic.n)
        assert float(r["total_abs"]) == pytest.approx(err.max(), rel=1e-12, abs=1e-15)
        epi = x >= cubic.r
        rel = err[epi] / x[epi] ** cubic.n
        assert float(r["epicentre_rel"]) == pytest.approx(rel.max(), rel=1e-12)
        bloom = (x >= cubic.l) & ~epi
        assert float(r["blooming_abs"]) == pytest.approx(err[bloom].max(), rel=1e-12)
        fit_err = np.abs(cubic.unit(x) - x ** cubic.n).max()
        assert float(r["fit_total_abs"]) == pytest.approx(fit_err, rel=1e-12)
        assert r["a"] == repr(p.cfg.a) and r["x2"] == repr(p.cfg.x2_format)
        st = pipeline(UnitSpec(p.cfg, p.rom, 1))
        assert int(r["register_bits"]) == st.register_bits
        assert int(r["rom_bits"]) == st.rom_bits
        assert int(r["latency"]) == st.latency
        assert int(r["multipliers"]) == len(st.multipliers)
        dsp = 0
        for m in st.multipliers:
            wa, wb = (w + (not s) for w, s in zip(m.widths, m.signed))
            dsp += math.ceil(wa / 18) * math.ceil(wb / 18)
        assert int(r["dsp18"]) == dsp


def test_pngs_decode_and_are_not_blank(local_run):
    from matplotlib.image import imread
    for name in ("error_vs_width.png", "error_vs_cost.png"):
        data = (local_run / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        img = imread(local_run / name)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 300
        rgb = img[..., :3].reshape(-1, 3)
        assert rgb.std() > 0.05
        colours = {tuple(c) for c in np.round(rgb[:: 7] * 255).astype(int).tolist()}
        assert len(colours) > 20          # axes, text and curves in several colours


def test_process_pool_gives_the_same_csv(tiny, local_run):
    out = tiny / "pool"
    assert cli_main(["sweep", str(tiny / "tiny.toml"), *VARY, "-o", str(out), "--jobs", "2", "--quiet"]) == 0
    assert (out / "sweep.csv").read_text() == (local_run / "sweep.csv").read_text()


def test_dask_cluster_gives_the_same_csv(tiny, local_run):
    import distributed
    out = tiny / "dask"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster:
        rc = cli_main(["sweep", str(tiny / "tiny.toml"), *VARY, "-o", str(out), "--scheduler",
                         cluster.scheduler_address, "--quiet"])
    assert rc == 0
    assert (out / "sweep.csv").read_text() == (local_run / "sweep.csv").read_text()


def test_progress_on_stderr(tiny, capsys):
    out = tiny / "progress"
    assert cli_main(["sweep", str(tiny / "tiny.toml"), "--vary", "coef_frac=5,6", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "sweep: 2 point(s) x 2 material(s)" in err and "2/2 points" in err


@pytest.mark.parametrize("vary, words", [
    ("bogus=1:3", ["unknown parameter 'bogus'"]),
    ("coef_frac=8:4", ["empty"]),
    ("coef_frac=a:b", ["expected integers"]),
    ("coef_frac=1:5:0", ["step"]),
    ("coef_frac=60:70", ["coef_frac", "65", "0 .. 64"]),
    ("input_bits=1,9", ["input_bits", "2 .. 32"]),
    ("x_frac=0:3", ["input_bits", "2 .. 32"]),
    ("rounding=up", ["rounding", "'up'"]),
    ("coef_int=2", ["coef_int"]),
    ("coef_frac", ["NAME=VALUES"]),
])
def test_bad_vary_is_one_line_and_writes_nothing(tiny, capsys, vary, words):
    out = tiny / "bad"
    rc = cli_main(["sweep", str(tiny / "tiny.toml"), "--vary", vary, "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()


# Found by tests/cli/test_fuzz.py: the sweep set its values in the raw TOML
# first, so `datapath = 5` was a TypeError, an unknown key in the [budget] it
# drops was accepted, and a NaN or a date came out as "cannot write as TOML".
@pytest.mark.parametrize("text, reason", [
    ("datapath = 5\n", "datapath: must be a table, not 5"),
    ("[budget]\ncolour = 1\n", "budget.colour: unknown key"),
    ('[budget]\ntotal_abs = "potato"\n', "budget.total_abs: "),
    ("[[material]]\nname = \"c\"\nn = nan\n", "material[2].n: must be a finite number"),
    ("[[material]]\nname = \"c\"\nn = 5\nwhen = 1979-05-27\n", "material[2].when: unknown key"),
])
def test_bad_scene_is_refused_as_a_scene(tiny, capsys, text, reason):
    bad = tiny / "bad-scene.toml"
    mats = TINY[TINY.index("[[material]]"):]
    bad.write_text(mats + text if text.startswith("[[") else text + mats)
    out = tiny / "bad-scene-out"
    assert cli_main(["sweep", str(bad), "--vary", "coef_frac=5,6", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"cubispec: {bad}: {reason}") and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_repeated_and_conflicting_vary(tiny, capsys):
    out = tiny / "bad2"
    for args in (["--vary", "coef_frac=4", "--vary", "coef_frac=5"],
                 ["--vary", "x_frac=8", "--vary", "input_bits=9"], []):
        assert cli_main(["sweep", str(tiny / "tiny.toml"), *args, "-o", str(out)]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not out.exists()


def test_x_frac_alias_and_rounding(tiny):
    points = sweep.grid(tiny / "tiny.toml", ["x_frac=8,9", "rounding=floor,half_even"])
    assert len(points) == 4
    assert [p.cfg.x.frac_bits for _, p in points] == [8, 8, 9, 9]
    assert {p.cfg.pa.rounding.value for _, p in points} == {"floor", "half_even"}


def test_depths_of_a_scene_with_ecp5_primitives(tiny, tmp_path):
    """A scene with ``dsp = "ecp5"`` sweeps every depth: the primitives at
    the timed depth, inferred products below it (as ``UnitSpec.at_depth``)."""
    scene = tmp_path / "ecp5.toml"
    scene.write_text((tiny / "tiny.toml").read_text().replace("multiplier_stages = 1",
                                                              'multiplier_stages = 4\ndsp = "ecp5"'))
    points = sweep.grid(scene, ["multiplier_stages=0,2,4"])
    assert [(p.unit.multiplier_stages, p.unit.dsp) for _, p in points] == [(0, "inferred"), (2, "inferred"),
                                                                         (4, "ecp5")]


def test_tied_parameters(tiny):
    points = sweep.grid(tiny / "tiny.toml", ["x2_frac+x3_frac=10:12", "coef_frac=5,6"])
    assert [a for a, _ in points][:2] == [(("x2_frac", 10), ("x3_frac", 10), ("coef_frac", 5)),
                                          (("x2_frac", 10), ("x3_frac", 10), ("coef_frac", 6))]
    assert len(points) == 6
    assert all(p.cfg.x2.frac_bits == p.cfg.x3.frac_bits for _, p in points)
    with pytest.raises(ConfigError, match="same kind"):
        sweep.grid(tiny / "tiny.toml", ["x2_frac+rounding=10"])


def test_parse_vary_forms():
    assert sweep.parse_vary("coef_frac=8:12:2") == ("coef_frac", [8, 10, 12])
    assert sweep.parse_vary("coef_frac=8:9,12") == ("coef_frac", [8, 9, 12])
    assert sweep.parse_vary("output_one_bit=true,false") == ("output_one_bit", [True, False])
    assert sweep.parse_vary("structure=direct") == ("structure", ["direct"])
    assert sweep.parse_vary("coef_int=auto,24") == ("coef_int", ["auto", 24])


def test_toml_round_trip():
    import tomllib
    data = {"datapath": {"input_bits": 9, "rounding": "floor", "output_one_bit": True,
                         "step_rounding": {"x2": "half_even"}},
            "hardware": {"clock_mhz": 125.5}, "material": [{"name": 'a "b"', "n": 5}, {"name": "c", "n": 4.5}]}
    assert tomllib.loads(sweep.toml_text(data)) == data


def test_synth_columns_are_real_synthesis(tiny, tmp_path, monkeypatch):
    """--synth: every point placed and routed (in parallel), its numbers agreeing
    with a direct synthesize() call of the same unit, and cached."""
    from cubispec.tools.targets.flow import synthesize
    from cubispec.hw.verilog import verilog_text
    monkeypatch.setenv("CUBISPEC_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "synth"
    rc = cli_main(["sweep", str(tiny / "tiny.toml"), "--vary", "multiplier_stages=0,1", "--synth", "--jobs", "2",
                     "-o", str(out), "--quiet"])
    assert rc == 0
    rows = _rows(out)
    assert {r["multiplier_stages"] for r in rows} == {"0", "1"}
    by_k = {}
    for r in rows:
        for c in sweep.SYNTH_COLUMNS:
            assert r[c] != "", c
        by_k.setdefault(r["multiplier_stages"], r)
    for k, r in by_k.items():
        p = plan(parse_scene(TINY.replace("multiplier_stages = 1", f"multiplier_stages = {k}"), "t.toml"))
        res = synthesize(verilog_text(UnitSpec(p.cfg, p.rom, int(k), prune=p.prune)), "specular", seeds=(1,),
                         progress=lambda m: None)
        assert res.cached                       # the sweep's own run filled the cache
        assert int(r["synth_ff"]) == res.resources["ff"]
        assert int(r["synth_dsp"]) == res.resources["dsp"] == res.resources["native"]["mult18x18d"] >= 1
        assert [int(r[f"synth_{k}"]) for k in ("lut", "carry", "bram")] == [
            res.resources["native"][k] for k in ("lut4", "ccu2c", "dp16kd")]
        assert float(r["synth_fmax_mhz"]) == pytest.approx(res.fmax_mhz)
    # the registered pipeline is faster than the combinational one
    assert float(by_k["1"]["synth_fmax_mhz"]) > float(by_k["0"]["synth_fmax_mhz"])
