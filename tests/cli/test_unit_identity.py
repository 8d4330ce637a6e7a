"""One value for "this unit": every command reaches the unit its scene asks
for, whole. A scene with ``prune = false`` must reach the generic unit in
verilog, sim, synth, cost, report and the cocotb bench alike (before the
UnitSpec, synth, cost, report and cocotb built the pruned unit for it)."""

import json

import pytest

from cubispec.analysis import synthesis
from cubispec.analysis.netlist import skipped_record
from cubispec.report import build as rep
from cubispec.tools.targets import flow
from cubispec.hw.cost import unit_cost
from cubispec.hw.pipeline import pipeline
from cubispec.hw.verilog import verilog_text
from cubispec.model.scene import parse_scene, plan
from cubispec.model.unit import UnitSpec

SCENE = ('[datapath]\ninput_bits = 10\noutput_bits = 10\n[hardware]\nmultiplier_stages = {k}\nprune = {prune}\n'
         '[[material]]\nname = "plastic"\nn = 45\n')


def _plan(prune, k=1):
    return plan(parse_scene(SCENE.format(k=k, prune="true" if prune else "false"), "one.toml"))


@pytest.fixture(scope="module")
def generic():
    return _plan(False)


def test_plan_gives_the_whole_unit(generic):
    spec = generic.unit
    assert spec == UnitSpec(generic.cfg, generic.rom, 1, prune=False)
    assert _plan(True).unit == spec.replace(prune=True)
    # the scene is one where pruning changes the circuit, or the tests below prove nothing
    assert pipeline(spec).pruned == () and pipeline(spec.replace(prune=True)).pruned
    assert verilog_text(spec) != verilog_text(spec.replace(prune=True))


def test_verilog_command(cli, tmp_path):
    scene = tmp_path / "one.toml"
    scene.write_text(SCENE.format(k=1, prune="false"))
    assert cli("verilog", scene, "-o", tmp_path / "rtl").returncode == 0
    manifest = json.loads((tmp_path / "rtl" / "specular.json").read_text())
    assert manifest["prune"] is False and manifest["pruned"] == []
    assert (tmp_path / "rtl" / "specular.v").read_text() == verilog_text(_plan(False).unit)


def test_sim_command(cli, tmp_path):
    scene = tmp_path / "one.toml"
    scene.write_text(SCENE.format(k=1, prune="false"))
    res = cli("sim", scene, "--exhaustive", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["passed"] and d["unit"] == {"multiplier_stages": 1, "schedule": "levels", "prune": False,
                                         "pruned": []}


def test_synth_builds_the_generic_unit(generic, monkeypatch):
    seen = []

    def fake(text, top, **kw):
        seen.append(text)
        return flow.SynthResult(top, kw["device"], kw["package"], kw["seeds"], 250.0, None,
                                {"lut": 1, "carry": 0, "ff": 1, "dsp": 0, "bram": 0, "native": {}}, {},
                                {1: 200.0}, None, kw["latency"], {})
    monkeypatch.setattr(synthesis, "synthesize", fake)
    # The flow is mocked: so is the proof of its netlist (tests/analysis/test_netlist_proof.py runs it).
    monkeypatch.setattr(synthesis, "netlist_proof", lambda spec, **kw: skipped_record())
    synthesis.synth_scene(generic, seeds=(1,), baseline=False, progress=lambda m: None)
    assert seen == [verilog_text(generic.unit)]


def test_cost_of_the_generic_unit(generic):
    pruned = unit_cost(generic.unit.replace(prune=True))
    cost = unit_cost(generic.unit)
    assert cost["register_bits"] == pipeline(generic.unit).register_bits
    assert cost != pruned


def test_report_hardware_row_and_cache_lookup(generic, monkeypatch):
    hw = rep._hardware(generic)
    assert hw["register_bits"] == pipeline(generic.unit).register_bits
    assert hw["register_bits"] != pipeline(generic.unit.replace(prune=True)).register_bits
    seen = []
    monkeypatch.setattr(flow, "synthesize", lambda text, top, **kw: seen.append((text, kw["cached_only"])))
    assert rep.cached_fmax(generic) is None
    assert seen == [(verilog_text(generic.unit), True)]


def test_cocotb_bench_builds_the_generic_unit(generic, tmp_path):
    from cubispec.sim.cocotb_bench import run_cocotb
    res = run_cocotb(generic.unit, vectors=50, seed=1, cache_dir=tmp_path / "cache", work_dir=tmp_path / "run",
                     testcase="stream_random_handshake")
    assert res.passed
    manifest = json.loads((tmp_path / "run" / "rtl" / "specular.json").read_text())
    assert manifest["prune"] is False and manifest["pruned"] == []
    assert (tmp_path / "run" / "rtl" / "specular.v").read_text() == verilog_text(generic.unit)


def test_report_cost_chart_costs_the_generic_unit(generic):
    from cubispec.report.cost import unit_costs
    plans = rep._width_plans(generic, (), (), lambda m: None)
    cost = unit_costs(plans, [{"rows": [{"id": "fixed-scene", "pareto_error": 0.1}]}], False)
    (pt,) = cost["points"]
    assert pt["latency"] == pipeline(generic.unit).latency
    assert pt["register_bits"] == pipeline(generic.unit).register_bits
    assert pt["register_bits"] != pipeline(generic.unit.replace(prune=True)).register_bits
    assert pt["dsp"] == unit_cost(generic.unit)["dsp18"]
