# amaranth: UnusedElaboratable=no
"""The one proof result record (sim/result.py): its verdict line and JSON
record, built here by hand, and that every way of simulating the unit (the
harness, a range, the streamed proof, both engines, the CLI) ends in it.

The Verilator runs build one small unit once, with ``cache_dir=None`` and
the cache root pointed at a temporary directory: the build must land in the
default cache (``verilator/`` under :func:`cubispec.tools.files.cache_root`)
and be found there by every later run.
"""

import dataclasses
import json
import tempfile
from pathlib import Path

import pytest

from cubispec.cli.sim import report_sim, run_sim
from cubispec.hw.vendor import with_sim_model
from cubispec.hw.verilog import verilog_text
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.engines import exhaustive_stimulus, expected_codes, simulate
from cubispec.sim.proof import ProofJob, prove, run_range
from cubispec.sim.result import Mismatch, SimResult
from cubispec.sim.stream import StreamChecker
from cubispec.sim.verilator import build_harness, run_harness

#: The keys of ``cubispec sim --json`` and ``proof.json`` that other tools
#: read, in order (``tools`` and ``accuracy`` are the CLI's).
JSON_KEYS = ["engine", "exhaustive", "backpressure", "vectors", "expected_vectors", "mismatches", "first_mismatch",
             "protocol_errors", "protocol_error", "passed", "latency", "cycles", "seconds", "vectors_per_second",
             "build_seconds", "workers", "scheduler", "runs", "ranges", "unit"]

SCENE = ('[datapath]\ninput_bits = 12\noutput_bits = 12\n[hardware]\nmultiplier_stages = 1\n'
         '[[material]]\nname = "a"\nn = 45\n[[material]]\nname = "b"\nn = 5\n')


def _record(**kw):
    base = dict(engine="verilator", vectors=65536, total=65536, mismatches=0, first_mismatch=None, cycles=98_000,
                seconds=0.125, min_latency=21, max_latency=40, protocol_errors=0, protocol_error=None)
    return SimResult(**{**base, **kw})


# -- the record, built by hand --------------------------------------------------

def test_the_verdict_line_and_the_json_of_a_passing_proof():
    ranges = tuple({"lo": lo, "hi": lo + 16384, "vectors": 16384, "seconds": 0.03, "host": "here"}
                   for lo in range(0, 65536, 16384))
    unit = {"multiplier_stages": 4, "schedule": "timed", "prune": True, "pruned": ["clamp_low"]}
    r = _record(latency=21, exhaustive=True, build_seconds=1.3, runs=4, ranges=ranges, unit=unit)
    assert r.passed
    # 65536 vectors in 1/8 s
    assert r.vectors_per_second == 524288.0
    assert r.describe() == ("PASS verilator: 65536 vectors (exhaustive), 0 mismatches, 524,288 vectors/s, "
                            "latency 21 (build 1.3 s, 4 ranges on 1 process(es))")
    d = r.as_dict()
    assert list(d) == JSON_KEYS
    assert d == {"engine": "verilator", "exhaustive": True, "backpressure": True, "vectors": 65536,
                 "expected_vectors": 65536, "mismatches": 0, "first_mismatch": None, "protocol_errors": 0,
                 "protocol_error": None, "passed": True, "latency": 21, "cycles": 98_000, "seconds": 0.125,
                 "vectors_per_second": 524288.0, "build_seconds": 1.3, "workers": 1, "scheduler": None,
                 "runs": 4, "ranges": [dict(g) for g in ranges], "unit": unit}
    assert json.loads(json.dumps(d)) == d          # plain JSON types throughout
    on_dask = dataclasses.replace(r, workers=None, scheduler="tcp://10.0.0.5:8786")
    assert on_dask.describe().endswith("(build 1.3 s, 4 ranges on tcp://10.0.0.5:8786)")
    one = dataclasses.replace(r, runs=1, ranges=({"lo": 0, "hi": 65536, "vectors": 65536, "seconds": 0.125,
                                                  "host": "here"},))
    assert one.describe().endswith("(build 1.3 s, 1 range on 1 process(es))")


def test_a_mismatch_is_named_by_its_first_vector():
    m = Mismatch(index=7, position=123, material=1, x=300, expected=12, got=13, cycle=99)
    r = _record(vectors=10, total=10, mismatches=2, first_mismatch=m, seconds=0.5, latency=5, build_seconds=0.25)
    assert not r.passed
    assert r.describe() == ("FAIL verilator: 10 vectors, 2 mismatches, 20 vectors/s, latency 5; "
                            "first mismatch: vector 7 material 1 x 300 expected 12 got 13 (build 0.2 s)")
    d = r.as_dict()
    assert d["passed"] is False and d["mismatches"] == 2
    # the vector's place in the delivered stream, not in the stimulus arrays
    assert d["first_mismatch"] == {"vector": 7, "material": 1, "x": 300, "expected": 12, "got": 13}


def test_what_fails_a_run_and_what_the_line_leaves_out():
    short = _record(vectors=65535)                 # one vector never came out
    assert not short.passed and short.mismatches == 0
    assert short.describe().startswith("FAIL verilator: 65535 vectors, 0 mismatches, ")
    stalled = _record(protocol_errors=3, protocol_error="cycle 17: o_valid/o_y/o_user changed while o_ready was low")
    assert not stalled.passed
    assert stalled.describe().endswith("vectors/s; cycle 17: o_valid/o_y/o_user changed while o_ready was low")
    # one harness run: no unit latency given, no build timed, no time measured
    bare = _record(seconds=0.0)
    assert bare.vectors_per_second == 0.0
    assert bare.describe() == "PASS verilator: 65536 vectors, 0 mismatches, 0 vectors/s"
    with pytest.raises(dataclasses.FrozenInstanceError):
        bare.vectors = 3


def test_the_stream_checker_gives_the_record():
    c = StreamChecker([0, 0], [5, 6], [50, 61], latency=1)
    for cycle in ({"i_valid": 1, "i_ready": 1, "o_valid": 0, "o_y": 0},
                  {"i_valid": 1, "i_ready": 1, "o_valid": 1, "o_y": 50},
                  {"i_valid": 0, "i_ready": 1, "o_valid": 1, "o_y": 60}):
        c.cycle(rst=0, o_ready=1, **cycle)
    r = c.result("cocotb", 0.5, exhaustive=True)
    assert isinstance(r, SimResult) and not r.passed
    assert (r.vectors, r.total, r.mismatches, r.cycles, r.latency, r.min_latency, r.exhaustive) == \
           (2, 2, 1, 3, 1, 1, True)
    assert r.first_mismatch == Mismatch(index=1, position=1, material=0, x=6, expected=61, got=60, cycle=2)
    assert r.describe() == ("FAIL cocotb: 2 vectors (exhaustive), 1 mismatches, 4 vectors/s, latency 1; "
                            "first mismatch: vector 1 material 0 x 6 expected 61 got 60")


# -- every way of simulating ends in the record ----------------------------------

@pytest.fixture(scope="module")
def small():
    return plan(parse_scene(SCENE, "small.toml"))


@pytest.fixture(scope="module")
def cache_root(tmp_path_factory):
    return tmp_path_factory.mktemp("cache-root")


def _zones(p):
    return [(c.n, c.r, c.l) for _, c in p.cubics]


def test_harness_range_proof_simulate_and_cli_return_the_record(small, cache_root, monkeypatch, capsys):
    monkeypatch.setenv("CUBISPEC_CACHE", str(cache_root))
    spec = small.unit
    codes = spec.cfg.x.max_code + 1
    sim = simulate(spec, exhaustive=True, seed=1, zones=_zones(small), workers=1, cache_dir=None)
    assert type(sim) is SimResult and sim.passed, sim.describe()
    assert sim.vectors == sim.total == 2 * codes and sim.exhaustive and sim.build_seconds >= 0
    # cache_dir=None is the default cache: the build is under the cache root, and the only one
    builds = sorted(cache_root.glob("verilator/*/harness"))
    assert len(builds) == 1

    # the streamed proof alone, and one of its ranges
    proof = prove(spec, _zones(small), seed=1, workers=1)
    assert type(proof) is SimResult and proof.passed
    assert (proof.engine, proof.vectors, proof.runs, proof.latency) == ("verilator", 2 * codes, len(proof.ranges),
                                                                       sim.latency)
    assert proof.measured == sim.measured and proof.measured is not None
    job = ProofJob(spec=spec, verilog=with_sim_model(spec, verilog_text(spec)), latency=sim.latency,
                   zones=tuple(_zones(small)))
    one = run_range(job, 1, 1024, 2048, first_vector=2048)
    assert type(one) is SimResult and one.passed and one.vectors == one.total == 2 * 1024
    assert one.ranges == ({"lo": 1024, "hi": 2048, "vectors": 2048, "seconds": one.seconds,
                           "cpu_seconds": one.cpu_seconds, "host": one.ranges[0]["host"]},)
    assert one.cpu_seconds > 0 and one.seconds > 0          # the loop's thread ran, and was timed
    assert one.outputs is None and len(one.measured) == 2

    # the harness on its own, found in the default cache
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "specular.v"
        src.write_text(with_sim_model(spec, verilog_text(spec)))
        binary = build_harness(src, len(spec.rom), spec.cfg.x.width, spec.cfg.out.width)
    assert binary == builds[0]
    material, x = exhaustive_stimulus(spec.cfg, spec.rom, seed=2)
    r = run_harness(binary, material, x, expected_codes(spec.cfg, spec.rom, material, x), latency=sim.latency,
                    outputs=True)
    assert type(r) is SimResult and r.passed and r.returncode == 0 and r.latency == sim.latency
    assert r.outputs.size == x.size

    # random vectors through the same build, and the CLI's run
    rnd = simulate(spec, exhaustive=False, vectors=300, seed=3, cache_dir=None)
    assert type(rnd) is SimResult and rnd.passed and not rnd.exhaustive
    cli = run_sim(small, "verilator", False, 300, 3, None)
    assert type(cli) is SimResult and cli.passed
    assert (cli.vectors, cli.cycles) == (rnd.vectors, rnd.cycles)      # same seed, same run
    assert sorted(cache_root.glob("verilator/*/harness")) == builds     # no second build
    capsys.readouterr()
    report_sim(cli, as_json=True)
    d = json.loads(capsys.readouterr().out)
    assert list(d) == [*JSON_KEYS, "tools", "accuracy"]
    assert d["vectors"] == cli.vectors and d["passed"] is True and d["accuracy"] is None


def test_the_amaranth_engine_and_its_cli_return_the_record(small, capsys):
    r = simulate(small.unit, engine="amaranth", exhaustive=False, vectors=40, seed=2)
    assert type(r) is SimResult and r.passed, r.describe()
    assert r.engine == "amaranth" and r.returncode is None and r.build_seconds >= 0
    capsys.readouterr()
    cli = run_sim(small, "amaranth", False, 40, 2, None)
    assert type(cli) is SimResult and cli.passed and cli.vectors == r.vectors
    # the CLI's counter prints progress lines of counts on stderr
    assert "[cubispec] amaranth vectors: " in capsys.readouterr().err
