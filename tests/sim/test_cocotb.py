# amaranth: UnusedElaboratable=no
"""cocotb + Verilator (through ``cocotb_tools.runner``) on the generated Verilog.

Each run emits the Verilog, builds it (cached for the module in a temporary
directory), runs the three tests of :mod:`cubispec.sim.cocotb_bench` and
reads the results XML. A failing cocotb test fails the pytest; so does a
missing Verilator.
"""

from xml.etree import ElementTree

import numpy as np
import pytest

from cubispec.model.fit import fit
from cubispec.model.datapath import DatapathConfig
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.sim.cocotb_bench import ANGLE_STEPS, cocotb_stimulus, run_cocotb
from cubispec.sim.engines import expected_codes
from cubispec.model.golden import evaluate_exact
from cubispec.model.unit import UnitSpec
from cubispec.hw.pipeline import pipeline

BENCH_TESTS = {"stream_random_handshake", "full_throughput", "reset_flushes_pipeline", "angle_sweep"}


CUBICS = {"n5": fit(5), "n45": fit(45), "n1000": fit(1000)}


def scene(names):
    cfg = DatapathConfig()
    cfg = cfg.replace(**coefficient_formats([CUBICS[n] for n in names], 12, cfg.coef_rounding))
    return cfg, build_rom(cfg, [(n, CUBICS[n]) for n in names])


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cocotb-cache")


def _xml_verdict(path):
    """``{test name: None or failure text}`` from a cocotb results XML."""
    out = {}
    for case in ElementTree.parse(path).getroot().iter("testcase"):
        bad = case.findall("failure") + case.findall("error")
        out[case.get("name")] = (bad[0].get("message") or bad[0].text or "failed") if bad else None
    return out


def _assert_passed(res):
    verdict = _xml_verdict(res.results_xml)
    assert set(verdict) == BENCH_TESTS, verdict
    failed = {k: v for k, v in verdict.items() if v is not None}
    assert not failed, f"cocotb tests failed: {failed} (log: {res.log})"
    assert res.passed and res.tests == len(BENCH_TESTS) and res.failed == 0, res.failures


@pytest.mark.parametrize("names", [["n45"], ["n5", "n45", "n1000"]], ids=["1-material", "3-materials"])
def test_cocotb_bench_passes(names, cache, tmp_path):
    cfg, rom = scene(names)
    res = run_cocotb(UnitSpec(cfg, rom, 1), vectors=1500, seed=3, cache_dir=cache, work_dir=tmp_path / "run")
    _assert_passed(res)
    stream = res.report["stream_random_handshake"]
    assert stream["vectors"] == res.vectors > 1500  # edge codes of every material, then the random ones
    assert stream["resets"] == 1 and stream["resent"] > 0
    assert stream["max_latency"] > res.latency  # back-pressure stalled it
    full = res.report["full_throughput"]
    assert full["first_output_cycle"] == res.latency and full["cycles"] == full["vectors"] + res.latency
    assert res.latency == 5
    # Angles: every material swept, the largest error against cos(gamma)^n within the budget,
    # which is the unit's error on its codes plus half an input step's change of x^n (checked here
    # against the closed form 1 - (1 - h/2)^n).
    sweep = res.report["angle_sweep"]
    assert sweep["vectors"] == len(rom) * (ANGLE_STEPS + 1)
    for i, m in enumerate(rom.materials):
        r = sweep["materials"][str(i)]
        code_error = max(abs(evaluate_exact(cfg, rom, i, k) / cfg.out.one - (k / cfg.x_sat.one) ** m.n)
                         for k in range(cfg.x_sat.one + 1))
        bound = code_error + 1 - (1 - 2.0 ** -(cfg.x.frac_bits + 1)) ** m.n
        assert r["bound"] == pytest.approx(bound, rel=1e-9)
        assert 0 < r["max_error"] <= r["bound"] and 0 <= r["at_gamma_deg"] <= 90


def test_angle_sweep_fails_outside_its_budget(cache, tmp_path):
    """A budget below what the unit reaches fails the angle test, naming the material and the angle."""
    cfg, rom = scene(["n5", "n45"])
    res = run_cocotb(UnitSpec(cfg, rom, 1), vectors=10, seed=3, cache_dir=cache, work_dir=tmp_path / "run",
                     testcase="angle_sweep", angle_bounds=[1e-6, 1.0])
    assert not res.passed
    message = _xml_verdict(res.results_xml)["angle_sweep"]
    assert "material 0" in message and "degrees" in message and "material 1" not in message


def test_cocotb_bench_can_fail(cache, tmp_path):
    """One wrong expected code makes the stream test fail, and it says which vector."""
    cfg, rom = scene(["n5", "n45", "n1000"])
    material, x = cocotb_stimulus(cfg, rom, vectors=300, seed=3)
    wrong = np.asarray(expected_codes(cfg, rom, material, x)).copy()
    k = 40
    wrong[k] ^= 4
    res = run_cocotb(UnitSpec(cfg, rom, 1), vectors=300, seed=3, cache_dir=cache, work_dir=tmp_path / "run", expected=wrong, testcase="stream_random_handshake")
    assert not res.passed
    verdict = _xml_verdict(res.results_xml)
    assert verdict["stream_random_handshake"] is not None
    assert f"first mismatch: vector {k} material {material[k]} x {x[k]}" in res.failures["stream_random_handshake"]


def test_cocotb_bench_passes_with_ecp5_primitives(cache, tmp_path):
    """The unit written with MULT18X18D primitives (``dsp = "ecp5"``), built
    with their simulation model: the stream, reset and throughput tests."""
    cfg, rom = scene(["n5", "n1000"])
    spec = UnitSpec(cfg, rom, 4, dsp="ecp5")
    res = run_cocotb(spec, vectors=600, seed=5, cache_dir=cache, work_dir=tmp_path / "run")
    _assert_passed(res)
    assert res.latency == pipeline(spec).latency
    stream = res.report["stream_random_handshake"]
    assert stream["resets"] == 1 and stream["resent"] > 0 and stream["max_latency"] > res.latency
    full = res.report["full_throughput"]
    assert full["first_output_cycle"] == res.latency and full["cycles"] == full["vectors"] + res.latency
