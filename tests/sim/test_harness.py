# amaranth: UnusedElaboratable=no
"""The bulk C++ Verilator harness: exhaustive proofs of the generated Verilog
against the golden model, and proofs that its checker can fail.

Builds are cached for the module in a temporary directory; the first one
compiles Verilator's runtime, the others reuse it. Verilator missing is a
failure here, not a skip.
"""

import json
import re
import subprocess
from dataclasses import replace

import numpy as np
import pytest

from cubispec.hw.verilog import verilog_text
from cubispec.model.fit import fit
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.fixedpoint import Format, Rounding
from cubispec.model.golden import evaluate
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.model.rom import Rom
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.engines import exhaustive_stimulus, expected_codes, simulate
from cubispec.sim.verilator import (HarnessError, HarnessLibrary, build_harness, run_harness, start_harness,
                                    write_stimulus)
from cubispec.model.unit import UnitSpec
from util import SEGMENTED_SCENE


CUBICS = {"n5": fit(5), "n45": fit(45), "n1000": fit(1000)}

# Two integer input bits (three quarters of the codes are above 1.0), a
# 12-bit output, mixed roundings.
MIXED = DatapathConfig(x=Format(False, 2, 10), x2=Step(24), x3=Step(16, Rounding.HALF_EVEN),
                       pa=Step(14, Rounding.FLOOR), pb=Step(30), pc=Step(26), out=Format(False, 0, 12),
                       out_rounding=Rounding.HALF_EVEN)


def scene(names, base=None):
    cfg = base or DatapathConfig()
    cubics = [CUBICS[n] for n in names]
    cfg = cfg.replace(**coefficient_formats(cubics, 12, cfg.coef_rounding))
    return cfg, build_rom(cfg, [(n, CUBICS[n]) for n in names])


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("verilator-cache")


@pytest.fixture(scope="module")
def three():
    return scene(["n5", "n45", "n1000"])


@pytest.fixture(scope="module")
def one():
    return scene(["n45"])


def _binary(cfg, rom, cache, tmp_path_factory, multiplier_stages=1, trace=False):
    src = tmp_path_factory.mktemp("rtl") / "specular.v"
    src.write_text(verilog_text(UnitSpec(cfg, rom, multiplier_stages)))
    return build_harness(src, len(rom), cfg.x.width, cfg.out.width, cache_dir=cache, trace=trace)


@pytest.fixture(scope="module")
def three_binary(three, cache, tmp_path_factory):
    return _binary(*three, cache, tmp_path_factory)


@pytest.fixture(scope="module")
def three_vectors(three):
    cfg, rom = three
    material, x = exhaustive_stimulus(cfg, rom, seed=7)
    return material, x, expected_codes(cfg, rom, material, x)


# -- the proofs ---------------------------------------------------------------

def test_exhaustive_three_materials(three, cache, three_binary):
    cfg, rom = three
    r = simulate(UnitSpec(cfg, rom, 1), engine="verilator", exhaustive=True, seed=1, cache_dir=cache)
    assert r.passed, r.describe()
    assert r.vectors == r.total == 3 * (cfg.x.max_code + 1)
    assert r.mismatches == 0 and r.first_mismatch is None and r.protocol_errors == 0
    assert r.min_latency == r.latency == 5
    assert r.max_latency > r.latency  # the back-pressure did stall the pipeline
    assert r.vectors_per_second > 0 and r.build_seconds >= 0


def test_exhaustive_one_material_full_rate_and_backpressure(one, cache):
    cfg, rom = one
    full = simulate(UnitSpec(cfg, rom, 1), exhaustive=True, backpressure=False, cache_dir=cache)
    assert full.passed, full.describe()
    assert full.vectors == cfg.x.max_code + 1
    # o_ready held high: one in and one out per cycle, each after exactly the latency.
    assert full.min_latency == full.max_latency == full.latency
    assert full.cycles == full.vectors + full.latency * full.runs  # every range starts empty
    stalled = simulate(UnitSpec(cfg, rom, 1), exhaustive=True, backpressure=True, valid_prob=0.7, seed=3, reset_at=[1000, 30000], cache_dir=cache)
    assert stalled.passed, stalled.describe()
    assert stalled.vectors == cfg.x.max_code + 1


@pytest.mark.parametrize("structure", ["direct", "shifted"])
def test_exhaustive_timing_driven_pipeline(structure, cache):
    """multiplier_stages = 4 (limb-split products, docs/pipeline.md): every code,
    back-pressure and a reset, and with ready high one result per cycle."""
    cfg, rom = scene(["n5", "n45", "n1000"], base=DatapathConfig(structure=structure))
    r = simulate(UnitSpec(cfg, rom, multiplier_stages=4), exhaustive=True, seed=9, valid_prob=0.9, reset_at=[5000], cache_dir=cache)
    assert r.passed, r.describe()
    assert r.vectors == 3 * (cfg.x.max_code + 1)
    assert r.latency > 2 + 3 * 3  # deeper than the plain ranks
    full = simulate(UnitSpec(cfg, rom, multiplier_stages=4), exhaustive=True, backpressure=False, cache_dir=cache)
    assert full.passed, full.describe()
    assert full.min_latency == full.max_latency == full.latency
    assert full.cycles == full.vectors + full.latency * full.runs  # every range starts empty


@pytest.mark.parametrize("depth, dsp", [(1, "inferred"), (4, "inferred"), (4, "ecp5")])
def test_exhaustive_segmented(depth, dsp, cache):
    """The segmented structure's table read (combinational at depth 1, a
    registered block-RAM read when timed): every code of every material,
    with back-pressure and a reset."""
    spec = plan(parse_scene(SEGMENTED_SCENE, "segmented.toml")).unit.replace(multiplier_stages=depth, dsp=dsp)
    r = simulate(spec, exhaustive=True, seed=4, valid_prob=0.8, reset_at=[3000], cache_dir=cache)
    assert r.passed and r.mismatches == 0, r.describe()
    assert r.vectors == 3 * (spec.cfg.x.max_code + 1)


def test_exhaustive_other_widths_and_depth(cache):
    """UQ2.10 in (codes up to 4.0), UQ0.12 out, mixed roundings, two ranks per multiplier."""
    cfg, rom = scene(["n5", "n45", "n1000"], base=MIXED)
    r = simulate(UnitSpec(cfg, rom, multiplier_stages=2), exhaustive=True, seed=5, valid_prob=0.9, cache_dir=cache)
    assert r.passed, r.describe()
    assert r.vectors == 3 * (cfg.x.max_code + 1) == 3 * 4096
    assert r.latency == 2 + 3 * 2 and r.min_latency == r.latency


def test_reset_mid_stream_resends_and_checks_everything(three_binary, three_vectors):
    material, x, expected = three_vectors
    r = run_harness(three_binary, material, x, expected, seed=11, valid_prob=0.8, latency=5,
                    reset_at=[50, 5000, 5001, 120000])
    assert r.passed, r.stderr
    assert r.vectors == x.size
    assert r.resets == 3  # 5000 and 5001 fall into one reset
    assert r.resent_after_reset > 0


def test_shuffled_stream_keeps_the_files_order(three_binary, three_vectors):
    """--shuffle: another streamed order (the first vector out is another
    one), the same outputs in the stimulus's order, and a flipped expected
    code named by its place in the stimulus, wherever it was streamed."""
    material, x, good = three_vectors
    plain = run_harness(three_binary, material, x, good, seed=3, outputs=True)
    mixed = run_harness(three_binary, material, x, good, seed=3, outputs=True, shuffle=9)
    assert plain.passed and mixed.passed, mixed.stderr
    assert np.array_equal(mixed.outputs, good) and np.array_equal(plain.outputs, good)
    k = x.size // 2 + 7
    bad = good.copy()
    bad[k] ^= 2
    r = run_harness(three_binary, material, x, bad, seed=3, shuffle=9)
    m = r.first_mismatch
    assert r.mismatches == 1 and m.position == k and m.index != k
    assert (m.material, m.x, m.expected, m.got) == (material[k], x[k], bad[k], good[k])


def _range_vectors(cfg, rom, lo, hi):
    """The vectors of codes lo .. hi - 1, x-major with the material fastest (a proof's range)."""
    nm = len(rom)
    x = np.repeat(np.arange(lo, hi, dtype=np.int64), nm)
    material = np.tile(np.arange(nm), hi - lo)
    return material, x, expected_codes(cfg, rom, material, x)


def test_a_range_stimulus_is_the_vectors_it_implies(three, three_binary, tmp_path):
    """CUBISIM2 (``first``): the harness streams the same vectors as the
    stimulus that names them, cycle for cycle, and a mismatch names the
    material and code of its place."""
    cfg, rom = three
    material, x, good = _range_vectors(cfg, rom, 300, 2300)
    opts = dict(seed=5, valid_prob=0.8, outputs=True, shuffle=3, reset_at=[700])
    named = run_harness(three_binary, material, x, good, **opts)
    implied = run_harness(three_binary, None, None, good, first=300, **opts)
    assert named.passed and implied.passed, implied.stderr
    assert implied.cycles == named.cycles and np.array_equal(implied.outputs, good)
    k = 3 * 1234 + 2
    bad = good.copy()
    bad[k] ^= 4
    for shuffle in (None, 3):
        m = run_harness(three_binary, None, None, bad, first=300, seed=5, shuffle=shuffle).first_mismatch
        assert (m.position, m.material, m.x, m.expected, m.got) == (k, 2, 300 + 1234, bad[k], good[k])
    top = cfg.x.max_code - 9                        # 10 codes of 3 materials would pass the top code
    write_stimulus(tmp_path / "over.bin", None, None, good[:33], first=top)
    proc = subprocess.run([str(three_binary), "--stim", str(tmp_path / "over.bin")], capture_output=True, text=True)
    assert proc.returncode == 2 and f"the range from x code {top} (33 vectors) does not fit" in proc.stderr
    with pytest.raises(ValueError, match="material and x must be None"):
        write_stimulus(tmp_path / "t.bin", material, x, good, first=300)


def test_loaded_jobs_are_the_runs_of_their_own_processes(three, three_binary):
    """The library in this process, job after job: each job's verdict,
    cycles, outputs and reports are those of the same run in a process of
    its own, a failing job does not spoil the next, and two jobs on two
    threads at once are each their own."""
    cfg, rom = three
    library = HarnessLibrary(three_binary)
    jobs = [(0, 1000, 1), (1000, 3000, 2), (3000, 3500, 3)]
    for lo, hi, seed in jobs:
        _, _, good = _range_vectors(cfg, rom, lo, hi)
        bad = good.copy()
        bad[7] ^= 1
        for want in (good, bad):
            opts = dict(first=lo, seed=seed, valid_prob=0.8, outputs=True, shuffle=seed, latency=5, reset_at=[99])
            alone = run_harness(three_binary, None, None, want, **opts)
            loaded = run_harness(library, None, None, want, **opts)
            assert (loaded.passed, loaded.mismatches, loaded.cycles, loaded.resets) == \
                   (alone.passed, alone.mismatches, alone.cycles, alone.resets)
            assert loaded.first_mismatch == alone.first_mismatch
            assert np.array_equal(loaded.outputs, alone.outputs)
            assert loaded.stderr == alone.stderr and (loaded.stderr == "") == loaded.passed
    _, _, good = _range_vectors(cfg, rom, 0, 3000)
    bad = good.copy()
    bad[-1] ^= 2
    runs = [start_harness(library, None, None, want, first=0, seed=4, outputs=True) for want in (good, bad)]
    first, second = (r.result() for r in runs)
    assert first.passed and np.array_equal(first.outputs, good)
    assert second.mismatches == 1 and second.first_mismatch.position == good.size - 1


def test_a_loaded_job_refuses_what_only_a_process_has(three, three_binary, tmp_path):
    """A loaded job is an exhaustive range with no waveform, timeout or
    progress; a range past the input width fails the job, not this process."""
    cfg, rom = three
    library = HarnessLibrary(three_binary)
    material, x, good = _range_vectors(cfg, rom, 0, 10)
    for extra in (dict(timeout=5), dict(vcd=tmp_path / "w.vcd"), dict(counter=print)):
        with pytest.raises(ValueError, match="a loaded job has no"):
            start_harness(library, None, None, good, first=0, **extra)
    with pytest.raises(ValueError, match="exhaustive range"):
        start_harness(library, material, x, good)
    with pytest.raises(HarnessError, match=f"does not fit {cfg.x.width} bits"):
        run_harness(library, None, None, good, first=cfg.x.max_code)
    with pytest.raises(HarnessError, match="no harness library"):
        HarnessLibrary(tmp_path / "harness")
    assert run_harness(library, None, None, good, first=0).passed


# A unit that stops: latency 1, and $fatal at the input code 5.
STOPPING = """module specular(input clk, input rst, input i_valid, output i_ready, input [9:0] i_x,
                input [1:0] i_material, output reg o_valid, input o_ready, output reg [11:0] o_y);
  assign i_ready = o_ready | ~o_valid;
  always @(posedge clk) begin
    if (rst) o_valid <= 0;
    else if (i_ready) begin
      o_valid <= i_valid;
      o_y <= {2'b0, i_x};
      if (i_valid && i_x == 10'd5) $fatal(1, "code five");
    end
  end
endmodule
"""


def test_a_model_that_stops_fails_its_job_not_the_process(cache, tmp_path, capfd):
    """$fatal in the model: the executable exits 2 with the model's words;
    loaded, the job fails with them and this process runs the next job."""
    src = tmp_path / "specular.v"
    src.write_text(STOPPING)
    binary = build_harness(src, 3, 10, 12, cache_dir=cache)
    codes = np.arange(4, dtype=np.uint64)
    below = np.repeat(codes, 3)                     # codes 0 .. 3 of 3 materials: passes
    library = HarnessLibrary(binary)
    assert run_harness(library, None, None, below, first=0).passed
    past = np.repeat(np.arange(8, dtype=np.uint64), 3)
    with pytest.raises(HarnessError, match=r"the model stopped: specular.v:9: Verilog \$stop"):
        run_harness(library, None, None, past, first=0)
    assert "code five" in capfd.readouterr().out
    assert run_harness(library, None, None, below, first=0).passed
    stim = write_stimulus(tmp_path / "s.bin", None, None, past, first=0)
    proc = subprocess.run([str(binary), "--stim", str(stim)], capture_output=True, text=True)
    assert proc.returncode == 2 and "the model stopped" in proc.stderr and "code five" in proc.stdout + proc.stderr


# -- the checker can fail -----------------------------------------------------

def test_corrupted_rom_word_is_caught(three, three_binary, three_vectors):
    """The golden side sees c of material 1 one ulp higher than the Verilog has it."""
    cfg, rom = three
    material, x, good = three_vectors
    bad_rom = Rom(cfg, [replace(m, c=m.c + 1) if i == 1 else m for i, m in enumerate(rom.materials)])
    bad = evaluate(cfg, bad_rom, material, x)
    differ = np.flatnonzero(bad != good)
    assert differ.size > 0
    r = run_harness(three_binary, material, x, bad, seed=2)
    # the harness's own "ok" agreed: run_harness refuses one that contradicts the counts
    assert not r.passed
    assert r.returncode == 1
    assert r.mismatches == differ.size  # the Verilog is the golden model of the true ROM
    first = differ[0]
    m = r.first_mismatch
    assert (m.position, m.index) == (first, first)
    assert (m.material, m.x, m.expected, m.got) == (1, x[first], bad[first], good[first])
    assert f"MISMATCH vector {first}" in r.stderr
    with pytest.raises(HarnessError, match="first mismatch: vector"):
        run_harness(three_binary, material, x, bad, seed=2, check=True)


def test_flipped_expected_bit_is_caught(three_binary, three_vectors, tmp_path):
    material, x, good = three_vectors
    k = x.size // 3
    bad = good.copy()
    bad[k] ^= 1
    r = run_harness(three_binary, material, x, bad, seed=4)
    assert r.mismatches == 1 and r.returncode == 1
    m = r.first_mismatch
    assert (m.position, m.material, m.x, m.expected, m.got) == (k, material[k], x[k], bad[k], good[k])
    # The executable on its own: non-zero exit, a readable line, the JSON verdict.
    stim = write_stimulus(tmp_path / "stim.bin", material, x, bad)
    proc = subprocess.run([str(three_binary), "--stim", str(stim), "--ready-prob", "0.6"],
                          capture_output=True, text=True)
    assert proc.returncode == 1
    assert f"expected {bad[k]} got {good[k]}" in proc.stderr
    verdict = json.loads(proc.stdout)
    assert verdict["ok"] is False and verdict["first_mismatch"]["position"] == k


def test_simulate_reports_a_mismatch(one, cache):
    """The golden side sees the cutoff one code higher than the RTL has it:
    the first code at the RTL's cutoff is expected 0 and comes out non-zero."""
    cfg, rom = one
    codes = rom.codes(0)
    wrong = Rom(cfg, [replace(codes, cutoff=codes.cutoff + 1)])
    material, x = exhaustive_stimulus(cfg, rom, shuffle=False)
    differ = np.flatnonzero(expected_codes(cfg, wrong, material, x) != expected_codes(cfg, rom, material, x))
    assert differ.size == 1 and x[differ[0]] == codes.cutoff
    r = simulate(UnitSpec(cfg, rom, 1), exhaustive=True, seed=0, cache_dir=cache, golden_rom=wrong)
    assert not r.passed
    assert r.mismatches == 1
    assert (r.first_mismatch.x, r.first_mismatch.expected) == (codes.cutoff, 0)
    assert r.first_mismatch.got == expected_codes(cfg, rom, 0, [codes.cutoff])[0] != 0
    with pytest.raises(ValueError, match="golden_rom"):
        simulate(UnitSpec(cfg, rom, 1), exhaustive=True, cache_dir=cache, expected=x)


def _fake_harness(tmp_path, summary, status):
    """An executable that prints ``summary`` as the harness's verdict and exits ``status``."""
    exe = tmp_path / "fake-harness"
    exe.write_text(f"#!/bin/sh\necho 'MISMATCH vector 1' >&2\necho '{json.dumps(summary)}'\nexit {status}\n")
    exe.chmod(0o755)
    return exe


@pytest.mark.parametrize("ok, status, message", [
    (True, 0, "is not that of its counts"),        # says ok over a mismatch
    (False, 0, "is not that of its counts"),       # exit 0 on a failure
    (False, 3, "failed to run [(]exit 3[)]")])
def test_a_harness_verdict_that_contradicts_itself_is_refused(tmp_path, ok, status, message):
    summary = {"ok": ok, "vectors": 3, "total": 3, "mismatches": 1, "cycles": 9, "seconds": 0.5,
               "vectors_per_second": 6.0, "min_latency": 1, "max_latency": 1, "resets": 0,
               "resent_after_reset": 0, "protocol_errors": 0, "protocol_error": None,
               "first_mismatch": {"index": 1, "position": 1, "material": 0, "x": 2, "expected": 4, "got": 5,
                                  "cycle": 3}}
    with pytest.raises(HarnessError, match=message):
        run_harness(_fake_harness(tmp_path, summary, status), 0, [1, 2, 3], [1, 4, 9])
    # the same verdict, told straight, is a failed run
    r = run_harness(_fake_harness(tmp_path, {**summary, "ok": False}, 1), 0, [1, 2, 3], [1, 4, 9])
    assert not r.passed and r.returncode == 1 and r.first_mismatch.got == 5 and "MISMATCH vector 1" in r.stderr


BROKEN = """
// Ignores o_ready: its register moves on whether or not the output was taken.
module specular(input clk, input rst, input i_valid, output i_ready, input [15:0] i_x,
                output o_valid, input o_ready, output [15:0] o_y);
  reg v = 1'b0;
  reg [15:0] y = 16'd0;
  assign i_ready = ~rst;
  assign o_valid = v;
  assign o_y = y;
  always @(posedge clk) begin
    v <= rst ? 1'b0 : i_valid;
    y <= i_x;
  end
endmodule
"""


def test_protocol_violation_is_caught(cache, tmp_path):
    src = tmp_path / "specular.v"
    src.write_text(BROKEN)
    binary = build_harness(src, 1, 16, 16, cache_dir=cache)
    x = np.arange(5000)
    ok = run_harness(binary, 0, x, x, backpressure=False, latency=1)
    assert ok.passed and ok.min_latency == ok.max_latency == 1  # fine while nothing stalls
    r = run_harness(binary, 0, x, x, backpressure=True, latency=1)
    assert not r.passed and r.returncode == 1
    assert r.protocol_errors > 0
    assert "o_ready was low" in r.protocol_error


def test_vcd_waveform(one, cache, tmp_path):
    cfg, rom = one
    vcd = tmp_path / "run.vcd"
    r = simulate(UnitSpec(cfg, rom, 1), exhaustive=False, vectors=200, vcd=vcd, cache_dir=cache, reset_at=[100])
    assert r.passed, r.describe()
    text = vcd.read_text()
    assert "$enddefinitions" in text and "o_y" in text and "i_ready" in text


def test_build_is_cached(one, cache, tmp_path_factory):
    cfg, rom = one
    first = _binary(cfg, rom, cache, tmp_path_factory)
    again = _binary(cfg, rom, cache, tmp_path_factory)
    assert first == again and first.is_file()
    facts = json.loads((first.parent / "build.json").read_text())
    assert facts["n_materials"] == 1 and facts["trace"] is False


def test_amaranth_engine(three):
    cfg, rom = three
    r = simulate(UnitSpec(cfg, rom, 1), engine="amaranth", exhaustive=False, vectors=300, seed=2, valid_prob=0.8, reset_at=[150])
    assert r.passed, r.describe()
    assert r.vectors == r.total > 300  # the edge codes of every material come first
    material, x = _amaranth_stimulus(cfg, rom, 300, 2)
    wrong = expected_codes(cfg, rom, material, x) + 1
    bad = simulate(UnitSpec(cfg, rom, 1), engine="amaranth", exhaustive=False, vectors=300, seed=2, expected=wrong)
    assert not bad.passed and bad.mismatches == bad.vectors
    assert bad.first_mismatch.index == 0


def _amaranth_stimulus(cfg, rom, vectors, seed):
    from cubispec.sim.stream import random_stimulus
    return random_stimulus(cfg, rom, vectors, seed)


def test_arguments_checked(three):
    cfg, rom = three
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate(UnitSpec(cfg, rom, 1), engine="iverilog")
    with pytest.raises(ValueError, match="vectors must be"):
        simulate(UnitSpec(cfg, rom, 1), exhaustive=False, vectors=0)


@pytest.mark.parametrize("k,user_bits", [(1, 12), (4, 64)])
def test_user_bits_ride_with_their_value(three, cache, tmp_path, k, user_bits):
    """Every input code of every material with user bits, random valid,
    back-pressure and two mid-stream resets: each output carries its own
    input's user bits (the harness sends a tag per vector and checks it)."""
    cfg, rom = three
    spec = UnitSpec(cfg, rom, k, user_bits=user_bits)
    src = tmp_path / "specular.v"
    src.write_text(verilog_text(spec))
    binary = build_harness(src, len(rom), cfg.x.width, cfg.out.width, cache_dir=cache, user_bits=user_bits)
    material, x = exhaustive_stimulus(cfg, rom)
    r = run_harness(binary, material, x, expected_codes(cfg, rom, material, x), backpressure=True, seed=4,
                    valid_prob=0.85, reset_at=[2000, 70000])
    assert r.passed, r.protocol_error
    assert r.vectors == len(rom) * (cfg.x.max_code + 1) and r.resets == 2 and r.resent_after_reset > 0


def test_user_bits_out_of_step_are_caught(three, cache, tmp_path):
    """A unit whose o_user register skips the pipeline (user bits of a later
    input) fails the proof, and the failure names the user bits."""
    cfg, rom = three
    spec = UnitSpec(cfg, rom, 1, user_bits=8)
    text = verilog_text(spec)
    broken, n = re.subn(r"(\n\s*o_user <= )[^;]+;", r"\1i_user;", text)
    assert n == 1
    src = tmp_path / "specular.v"
    src.write_text(broken)
    binary = build_harness(src, len(rom), cfg.x.width, cfg.out.width, cache_dir=cache, user_bits=8)
    material, x = exhaustive_stimulus(cfg, rom)
    r = run_harness(binary, material, x, expected_codes(cfg, rom, material, x), backpressure=True, seed=2)
    assert not r.passed and r.mismatches == 0
    assert "user bits" in r.protocol_error
