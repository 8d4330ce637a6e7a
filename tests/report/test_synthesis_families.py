"""docs/synthesis.md's tables on other families (``report/synthesis.py``): a matrix on a timed
target with scenes that do not fit (their rows say why, the worst ratio is over those that fit),
and an estimate target's resource table (no Fmax anywhere), from the matrix code on mocked
synthesis results (no tool is run)."""

import re

from cubispec.analysis import synthesis
from cubispec.report.synthesis import matrix_markdown
from cubispec.tools.targets import ESTIMATE
from cubispec.tools.targets.flow import SynthResult

from tests.util import ROOT

SCENES = [ROOT / "scenes/default.toml", ROOT / "scenes/matrix/one-n45.toml", ROOT / "scenes/matrix/two-shifted.toml"]


def _fake(target, fmax):
    family = target.split("-")[0]
    native = {"ice40": {"lut4": 7, "carry": 3, "ff": 5, "mac16": 2, "ram40_4k": 0, "spram": 0, "other": {}},
              "xilinx": {"lut": 7, "carry": 3, "ff": 5, "dsp": 2, "ramb36": 0, "ramb18": 0, "lutram": 0, "srl": 0,
                         "muxf": 0, "other": {}}}[family]

    def synthesize(text, top, target=None, clock_mhz=None, latency=None, label=None, seeds=(1,), **kw):
        from cubispec.tools.targets import parse_target
        fpga, device = parse_target(target)
        return SynthResult(top=top, device=device, package=fpga.default_package_of(device), seeds=tuple(seeds),
                           target_mhz=250.0, clock_mhz=clock_mhz, resources=fpga.normalise(native), wrapped={},
                           fmax_by_seed={s: fmax for s in seeds} if fpga.timed else {}, critical_path=None,
                           latency_cycles=latency, tools={}, target=fpga.name(device), timed=fpga.timed)
    return synthesize


def _matrix(monkeypatch, target, unit_mhz, bare_mhz):
    monkeypatch.setattr(synthesis, "synthesize", _fake(target, unit_mhz))
    monkeypatch.setattr(synthesis, "synthesize_baseline", lambda **kw: _fake(target, bare_mhz)("", "bare", **kw))
    return synthesis.synth_matrix(SCENES, seeds=(1,), jobs=1, target=target, dsp="inferred")


def test_a_timed_matrix_with_scenes_that_do_not_fit(monkeypatch):
    res = _matrix(monkeypatch, "ice40-up5k", 50.0, 100.0)
    rows = {r["name"]: r for r in res["rows"]}
    assert rows["default"]["misfit"].endswith("SB_MAC16 against 8 on ice40-up5k; try structure = \"shifted\" or "
                                             "fewer materials")
    assert rows["default"]["ratio"] is None and rows["one-n45"]["ratio"] == 0.5
    assert res["worst"]["name"] in ("one-n45", "two-shifted")
    text = matrix_markdown(res)
    assert "| default | direct | 5 |" in text and "does not fit: " in text
    assert "SB_MAC16 (16x16 needed)" in text and "Bare 16x16 multiplier in the same run: 100.0 MHz" in text
    assert "0 of 2 scenes reach 0.95 (1 do not fit the device)." in text


def test_a_device_without_dsp_blocks_has_no_blocks_needed(monkeypatch):
    # The HX8K builds every product from soft 12 x 12 limbs: its table counts
    # the (zero) SB_MAC16 cells and says the limbs are soft, not that the
    # unit needs some number of 12 x 12 blocks.
    res = _matrix(monkeypatch, "ice40-hx8k", 80.0, 100.0)
    text = matrix_markdown(res)
    assert "SB_MAC16 (soft 12x12 limbs, no DSP block)" in text and "needed" not in text
    row = next(line for line in text.splitlines() if line.startswith("| one-n45 |")).split(" | ")
    assert row[7:9] == ["0.800", "2"]               # the ratio, then the cell count alone
    assert "Bare 16x16 multiplier in the same run: 100.0 MHz" in text


def test_an_estimate_table_has_no_fmax(monkeypatch):
    res = _matrix(monkeypatch, "xilinx-xc7a35t", None, None)
    assert all(r["ratio"] is None and r["fmax_mhz"] is None for r in res["rows"]) and res["worst"] is None
    text = matrix_markdown(res)
    assert "MHz" not in text and "Fmax" not in text.replace("no Fmax", "")
    assert "DSP48 (25x18 needed)" in text and ESTIMATE in text.lower()
    assert len(re.findall(r"^\| (default|one-n45|two-shifted) \|", text, re.M)) == 3


def test_a_scene_that_synthesis_finds_too_big_is_its_rows_misfit(monkeypatch):
    # The LUTs are known only after synthesis (tools/targets/flow.py raises
    # DeviceMisfit there): that scene's row says so, the others are measured.
    from cubispec.tools.targets.flow import DeviceMisfit
    real = synthesis.synth_scene

    def synth_scene(plan, **kw):
        if len(plan.rom) == 5:
            raise DeviceMisfit("unit, multiplier_stages = 4",
                               "7783 SB_LUT4 (with its SB_CARRY cells) against 7680 on ice40-hx8k; try fewer "
                               "materials or narrower widths")
        return real(plan, **kw)
    monkeypatch.setattr(synthesis, "synth_scene", synth_scene)
    res = _matrix(monkeypatch, "ice40-hx8k", 50.0, 100.0)
    rows = {r["name"]: r for r in res["rows"]}
    assert rows["default"]["misfit"].startswith("7783 SB_LUT4 (with its SB_CARRY cells) against 7680")
    assert rows["default"]["fmax_mhz"] is None and rows["one-n45"]["ratio"] == 0.5
    assert "does not fit: 7783 SB_LUT4" in matrix_markdown(res)


def test_a_family_whose_dsp_is_timed_is_measured_with_its_primitives_too(monkeypatch):
    """The Nexus section has the matrix twice, inferred and with the MULT18X18 primitives; the iCE40
    UP5K, whose SB_MAC16 nextpnr does not time, and GateMate, with no primitive, only inferred."""
    from cubispec.report import synthesis as report

    ran = []

    def matrix(paths, seeds, jobs, target, cache_dir, progress, dsp):
        ran.append((target, dsp))
        return f"<{target} {dsp}>"

    monkeypatch.setattr(report, "synth_matrix", matrix)
    monkeypatch.setattr(report, "matrix_markdown", lambda result: result + "\n")
    text = report.families_markdown(targets=("nexus-LIFCL-40", "ice40-up5k", "gatemate-CCGM1A1"))
    assert ran == [("nexus-LIFCL-40", "inferred"), ("nexus-LIFCL-40", "nexus"), ("ice40-up5k", "inferred"),
                   ("gatemate-CCGM1A1", "inferred")]
    nexus = text.split("\n### Nexus")[1].split("\n### ")[0]
    assert nexus.index("#### Inferred products") < nexus.index("<nexus-LIFCL-40 inferred>") \
        < nexus.index('#### MULT18X18 primitives (`dsp = "nexus"`)') < nexus.index("<nexus-LIFCL-40 nexus>")
    assert "####" not in text.split("\n### iCE40")[1]
