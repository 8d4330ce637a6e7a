"""The synthesis matrix: its scenes cover the axes it claims, and its rows and worst ratio
(the synthesis itself faked: tests/tools/test_target_ecp5.py runs the real flow)."""

from dataclasses import replace

import pytest

from cubispec.analysis import synthesis
from cubispec.analysis.netlist import skipped_record
from cubispec.hw.cost import plan_scene, unit_cost
from cubispec.model.errors import ConfigError
from cubispec.model.structures import REGISTRY
from cubispec.tools.targets.ecp5 import TARGET as ECP5
from cubispec.tools.targets.flow import SynthResult
from util import ROOT


def test_the_matrix_covers_every_axis():
    paths = synthesis.matrix_scenes(ROOT)
    assert len(paths) >= 12 and paths[0] == ROOT / "scenes/default.toml"
    plans = [plan_scene(p) for p in paths]
    assert {p.cfg.structure for p in plans} == set(REGISTRY)               # every structure
    sizes = [len(p.rom) for p in plans]
    assert min(sizes) == 1 and max(sizes) >= 16
    ns = [c.n for p in plans for _, c in p.cubics]
    assert min(ns) == 1 and max(ns) == 1e4
    assert any(not p.unit.prune for p in plans) and any(p.unit.user_bits for p in plans)
    # constant coefficients: one material, pruned, at the timed depth
    assert any(len(p.rom) == 1 and p.unit.prune and p.unit.schedule == "timed" and
               unit_cost(p.unit)["const_multipliers"] for p in plans)
    inputs = [p.cfg.x.width for p in plans]
    assert min(inputs) <= 12 and max(inputs) >= 20            # narrow and wide
    assert max(max(w) for p in plans for m in unit_cost(p.unit)["multiplier_widths"].split()
               for w in [tuple(int(v) for v in m.split(":")[1].split("x"))]) > 36   # products past two limbs


def _fake(fmax):
    def synthesize(text, top, clock_mhz=None, latency=None, label=None, seeds=(1,), **kw):
        return SynthResult(top=top, device="25k", package="CABGA256", seeds=tuple(seeds), target_mhz=250.0,
                           clock_mhz=clock_mhz, resources={"lut4": 1, "ccu2c": 2, "ff": 3, "mult18x18d": 4,
                                                           "dp16kd": 0},
                           wrapped={}, fmax_by_seed={s: fmax(text) for s in seeds}, critical_path=None,
                           latency_cycles=latency, tools={})
    return synthesize


def test_a_row_whose_netlist_is_not_the_unit_is_not_counted(monkeypatch):
    # The slowest unit's netlist is shown to be another circuit: its Fmax is
    # not the unit's, so neither the worst ratio nor the page's count of the
    # scenes that reach 0.95 takes it, and the page says why.
    from cubispec.report.synthesis import matrix_markdown
    paths = synthesis.matrix_scenes(ROOT)[:3]
    speeds, proofs = {}, []           # jobs=1: the rows in order, the first the slow one

    def fmax(text):
        return speeds.setdefault(text, 100.0 if not speeds else 150.0)

    def netlist_proof(spec, **kw):
        proofs.append(spec)
        if len(proofs) > 1:
            return skipped_record()
        return {**skipped_record(), "proven": False, "mismatches": 3, "first_mismatch": None}
    monkeypatch.setattr(synthesis, "synthesize", _fake(fmax))
    monkeypatch.setattr(synthesis, "synthesize_baseline", lambda **kw: _fake(lambda t: 140.0)("", "bare", **kw))
    monkeypatch.setattr(synthesis, "netlist_proof", netlist_proof)
    res = synthesis.synth_matrix(paths, seeds=(1,), jobs=1, progress=lambda m: None)
    rows = res["rows"]
    assert rows[0]["ratio"] == pytest.approx(100 / 140) and not synthesis.counted(rows[0])
    assert all(synthesis.counted(r) for r in rows[1:]) and res["worst"] is rows[1]
    for r in rows:        # this file's fake gives the native ECP5 counts, the page the normalised record
        r["resources"] = ECP5.normalise({**r["resources"], "other": {}})
    text = matrix_markdown(res)
    assert "2 of 2 scenes reach 0.95 (1 whose netlist is not the unit, not counted)." in text
    assert "**NOT the unit**: 3 mismatches" in text


def test_rows_ratios_and_the_worst(monkeypatch):
    paths = synthesis.matrix_scenes(ROOT)[:3]
    # the bare multiplier at 140 MHz; each unit at a speed of its own Verilog's length
    speeds = {}

    def fmax(text):
        return speeds.setdefault(text, 100.0 + 10 * len(speeds))
    monkeypatch.setattr(synthesis, "synthesize", _fake(fmax))
    monkeypatch.setattr(synthesis, "synthesize_baseline", lambda **kw: _fake(lambda t: 140.0)("", "bare", **kw))
    # The flow is mocked: so is the proof of its netlist (tests/analysis/test_netlist_proof.py runs it).
    monkeypatch.setattr(synthesis, "netlist_proof", lambda spec, **kw: skipped_record())
    res = synthesis.synth_matrix(paths, seeds=(1, 2), jobs=1, progress=lambda m: None)
    assert res["baseline"].fmax_mhz == 140.0
    assert [r["scene"] for r in res["rows"]] == [str(p) for p in paths]
    for r in res["rows"]:
        assert r["ratio"] == pytest.approx(r["fmax_mhz"] / 140.0)
        assert r["dsp18_needed"] == unit_cost(plan_scene(r["scene"]).unit)["dsp18"]
    assert res["worst"] is min(res["rows"], key=lambda r: r["fmax_mhz"])
    with pytest.raises(ConfigError, match="jobs must be an integer >= 1, not 0"):
        synthesis.synth_matrix(paths, jobs=0)
    # --dsp: every timed unit with the primitives, or every one inferred; the Verilog differs
    for dsp in ("ecp5", "inferred"):
        seen = len(speeds)
        rows = synthesis.synth_matrix(paths, seeds=(1,), jobs=1, progress=lambda m: None, dsp=dsp)["rows"]
        for r in rows:
            timed = plan_scene(r["scene"]).unit.schedule == "timed"
            assert r["dsp"] == (dsp if timed else "inferred")
        assert len(speeds) > seen or dsp == plan_scene(paths[0]).unit.dsp
    with pytest.raises(ConfigError, match="dsp must be None or one of 'inferred', 'ecp5', 'ice40', 'nexus', not 'xilinx'"):
        synthesis.synth_matrix(paths, jobs=1, dsp="xilinx")


def test_a_tool_that_fails_on_one_scene_is_that_rows_result(monkeypatch):
    """nextpnr-himbaechel-gatemate crashed (a wasm trap) on one scene of the
    matrix: that row says so and has no numbers, the others are measured."""
    from cubispec.report.synthesis import matrix_markdown
    from cubispec.tools.yowasp import ToolError
    paths = synthesis.matrix_scenes(ROOT)[:2]
    real, calls = _fake(lambda t: 120.0), []

    def synthesize(text, top, **kw):     # one call per row (its own depth), in order with jobs = 1
        calls.append(top)
        if len(calls) == 2:
            raise ToolError("nextpnr-example failed (exit status 1)",
                            ["wasmtime._trap.Trap: error", "    1: wasm trap: out of bounds memory access"])
        return replace(real(text, top, **kw), resources={"lut": 1, "carry": 2, "ff": 3, "dsp": 4, "bram": 0, "native": {}})
    monkeypatch.setattr(synthesis, "synthesize", synthesize)
    monkeypatch.setattr(synthesis, "synthesize_baseline", lambda **kw: _fake(lambda t: 140.0)("", "bare", **kw))
    monkeypatch.setattr(synthesis, "netlist_proof", lambda spec, **kw: skipped_record())
    res = synthesis.synth_matrix(paths, seeds=(1,), jobs=1, progress=lambda m: None)
    ok, bad = res["rows"]
    assert ok["failed"] is None and ok["fmax_mhz"] == 120.0
    assert bad["failed"] == "nextpnr-example failed (exit status 1); 1: wasm trap: out of bounds memory access"
    assert bad["fmax_mhz"] is None and bad["ratio"] is None and res["worst"] is ok
    assert bad["netlist"]["proven"] is None and "not synthesised: nextpnr-example failed" in bad["netlist"]["reason"]
    text = matrix_markdown(res)
    assert f"| {bad['name']} |" in text and "synthesis failed: nextpnr-example failed" in text
    assert "0 of 1 scenes reach 0.95 (1 failed in synthesis)." in text and "do not fit" not in text
