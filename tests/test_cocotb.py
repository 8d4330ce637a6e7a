# amaranth: UnusedElaboratable=no
"""cocotb + Verilator (through ``cocotb_tools.runner``) on the generated Verilog.

Each run emits the Verilog, builds it (cached for the module in a temporary
directory), runs the three tests of :mod:`cubispec.sim.cocotb_bench` and
reads the results XML. A failing cocotb test fails the pytest; so does a
missing Verilator.
"""

from fractions import Fraction
from xml.etree import ElementTree

import numpy as np
import pytest

from cubispec.model.cubic import Cubic
from cubispec.model.datapath import DatapathConfig
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.sim.cocotb_bench import cocotb_stimulus, run_cocotb
from cubispec.sim.engines import expected_codes

BENCH_TESTS = {"stream_random_handshake", "full_throughput", "reset_flushes_pipeline"}


def _cubic(n, q=0.5, g=1 / 18):
    """The paper's three-point cubic (f(1) = 1, f(r) = Q, f(l) = G), solved in
    exact rationals so that a + b + c = 1 to float precision even at n = 1000."""
    r, l = q ** (1 / n), g ** (1 / n)
    nodes = [(Fraction(1), Fraction(1)), (Fraction(r), Fraction(q) / Fraction(r)),
             (Fraction(l), Fraction(g) / Fraction(l))]
    p = [Fraction(0)] * 3  # f(x) = x * p(x); coefficients of x^2, x, 1 of p (Lagrange)
    for i, (xi, vi) in enumerate(nodes):
        u, v = (xj for j, (xj, _) in enumerate(nodes) if j != i)
        w = vi / ((xi - u) * (xi - v))
        p[0] += w
        p[1] -= w * (u + v)
        p[2] += w * u * v
    return Cubic(n, "interp", float(p[0]), float(p[1]), float(p[2]), l, q, g, r, l)


CUBICS = {"n5": _cubic(5), "n45": _cubic(45), "n1000": _cubic(1000)}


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
    assert res.passed and res.tests == 3 and res.failed == 0, res.failures


@pytest.mark.parametrize("names", [["n45"], ["n5", "n45", "n1000"]], ids=["1-material", "3-materials"])
def test_cocotb_bench_passes(names, cache, tmp_path):
    cfg, rom = scene(names)
    res = run_cocotb(cfg, rom, vectors=1500, seed=3, cache_dir=cache, work_dir=tmp_path / "run")
    _assert_passed(res)
    stream = res.report["stream_random_handshake"]
    assert stream["vectors"] == res.vectors > 1500  # edge codes of every material, then the random ones
    assert stream["resets"] == 1 and stream["resent"] > 0
    assert stream["max_latency"] > res.latency  # back-pressure stalled it
    full = res.report["full_throughput"]
    assert full["first_output_cycle"] == res.latency and full["cycles"] == full["vectors"] + res.latency
    assert res.latency == 5


def test_cocotb_bench_can_fail(cache, tmp_path):
    """One wrong expected code makes the stream test fail, and it says which vector."""
    cfg, rom = scene(["n5", "n45", "n1000"])
    material, x = cocotb_stimulus(cfg, rom, vectors=300, seed=3)
    wrong = np.asarray(expected_codes(cfg, rom, material, x)).copy()
    k = 40
    wrong[k] ^= 4
    res = run_cocotb(cfg, rom, vectors=300, seed=3, cache_dir=cache, work_dir=tmp_path / "run", expected=wrong,
                     testcase="stream_random_handshake")
    assert not res.passed
    verdict = _xml_verdict(res.results_xml)
    assert verdict["stream_random_handshake"] is not None
    assert f"first mismatch: vector {k} material {material[k]} x {x[k]}" in res.failures["stream_random_handshake"]
