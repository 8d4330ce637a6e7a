"""``cubispec targets [--json]`` and ``--target`` on every command that takes one: the list holds
the issue's timed and estimate targets with their capacity, a bad target is one line (exit 2)
on every command, the fit refusal is one line, and an estimate target's output shows no Fmax."""

import json
import re

import pytest

from cubispec.tools.targets import ESTIMATE, TARGETS, target_names

from tests.util import ROOT, TINY_SYNTH_SCENE, run_main

TIMED = {"ecp5-25k", "ecp5-45k", "ecp5-85k", "nexus-LIFCL-40", "ice40-up5k", "ice40-hx8k", "gatemate-CCGM1A1"}
ESTIMATES = {"gowin-GW1N-9C", "gowin-GW2A-18", "xilinx-xc7a35t", "xilinx-xczu3eg", "intel-5CEBA4"}


def one_line(res):
    assert res.escaped is None, res.escaped
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    return lines[0]


def test_targets_json_lists_every_target():
    res = run_main(["targets", "--json"])
    assert res.returncode == 0 and res.escaped is None
    rows = json.loads(res.stdout)["targets"]
    by = {r["name"]: r for r in rows}
    assert [r["name"] for r in rows] == list(target_names())
    assert TIMED | ESTIMATES <= set(by)
    for name in TIMED:
        assert by[name]["timed"] is True and by[name]["estimate"] is None
    for name in ESTIMATES:
        assert by[name]["timed"] is False and by[name]["estimate"] == ESTIMATE
    assert [r["name"] for r in rows if r["default"]] == ["ecp5-25k"]
    # the data sheets' numbers the issue names
    assert by["ice40-up5k"]["dsp"] == {"cell": "SB_MAC16", "a_bits": 16, "b_bits": 16, "signed": False, "count": 8}
    assert by["ecp5-25k"]["dsp"]["count"] == 28 and by["ecp5-25k"]["lut"] == 24288 and by["ecp5-25k"]["bram"] == 56
    assert by["xilinx-xc7a35t"]["dsp"]["a_bits"] == 25 and by["xilinx-xc7a35t"]["dsp"]["count"] == 90
    assert by["gatemate-CCGM1A1"]["dsp"]["count"] == 0
    # Where the device has the block, the unit's limbs are its ports; the HX8K has none: soft 12 x 12.
    assert by["ice40-up5k"]["limbs"] == {"a_bits": 16, "b_bits": 16, "signed": False, "soft": False}
    assert by["ice40-hx8k"]["limbs"] == {"a_bits": 12, "b_bits": 12, "signed": False, "soft": True}
    assert by["gatemate-CCGM1A1"]["limbs"]["soft"] and by["ecp5-25k"]["limbs"]["a_bits"] == 18
    # nextpnr-ice40 does not time an SB_MAC16; the HX8K's products are fabric, timed like the rest.
    assert by["ice40-up5k"]["dsp_timed"] is False and by["ice40-hx8k"]["dsp_timed"] is True
    assert by["ecp5-25k"]["dsp_timed"] is True and by["xilinx-xc7a35t"]["dsp_timed"] is False
    for r in rows:
        t = TARGETS[r["family"]]
        assert r["package"] in r["packages"] and r["device"] in t.devices
        assert set(r) >= {"name", "family", "device", "package", "timed", "dsp", "lut", "ff", "bram"}


def test_targets_text_has_one_row_per_target():
    res = run_main(["targets"])
    assert res.returncode == 0
    lines = res.stdout.splitlines()
    for name in target_names():
        (row,) = [line for line in lines if line.split()[0] == name]
        assert (ESTIMATE in row) == (not TARGETS[name.split("-")[0]].timed)


@pytest.mark.parametrize("argv", [
    ["synth", "{scene}"], ["verilog", "{scene}", "-o", "{out}"], ["generate", "--n", "5", "-o", "{out}"],
    ["report", "{scene}", "-o", "{out}"], ["sweep", "{scene}", "--vary", "input_bits=8", "-o", "{out}"],
    ["widths", "{scene}"],
])
def test_a_bad_target_is_one_line_on_every_command(argv, tmp_path):
    out = tmp_path / "out"
    args = [a.format(scene=ROOT / "scenes/default.toml", out=out) for a in argv] + ["--target", "ice40-up9k"]
    line = one_line(run_main(args))
    assert "--target must be one of " in line and "not 'ice40-up9k'" in line and "ice40-up5k" in line
    assert not out.exists()


@pytest.mark.parametrize("command", [["synth"], ["verilog", "-o", "OUT"], ["report", "-o", "OUT"]])
def test_the_default_scene_is_refused_on_the_up5k(command, tmp_path):
    out = tmp_path / "out"
    args = [a.replace("OUT", str(out)) for a in command]
    line = one_line(run_main([args[0], ROOT / "scenes/default.toml", *args[1:], "--target", "ice40-up5k"]))
    assert line.endswith('SB_MAC16 against 8 on ice40-up5k; try structure = "shifted" or fewer materials'), line
    assert not out.exists()


def test_an_estimate_shows_no_fmax(tmp_path, monkeypatch):
    monkeypatch.setenv("CUBISPEC_CACHE", str(tmp_path / "cache"))
    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY_SYNTH_SCENE)
    res = run_main(["synth", scene, "--target", "gowin-GW1N-9C", "--seeds", "1"])
    assert res.returncode == 0 and res.escaped is None, res.stderr
    assert ESTIMATE in res.stdout and not re.search(r"\d MHz", res.stdout + res.stderr) and "Fmax:" not in res.stdout
    assert "MULT18X18" in res.stdout
    res = run_main(["synth", scene, "--target", "gowin-GW1N-9C", "--seeds", "1", "--json"])
    data = json.loads(res.stdout)
    assert data["estimate"] == ESTIMATE and data["unit"]["fmax_mhz"] is None
    assert data["fmax_ratio_to_baseline"] is None and data["unit"]["resources"]["dsp"] >= 1
    line = one_line(run_main(["synth", scene, "--target", "gowin-GW1N-9C", "--clock", "100"]))
    assert "--clock needs a timed target" in line and ESTIMATE in line


def test_generate_with_a_target_writes_it_or_refuses_in_one_line(tmp_path):
    out = tmp_path / "gen"
    res = run_main(["generate", "--n", "5", "--n", "45", "--structure", "shifted", "--target", "ice40-up5k",
                    "-o", out])
    assert res.returncode == 0 and res.escaped is None, res.stderr
    from cubispec.hw.cost import plan_scene, unit_fit
    p = plan_scene(out / "scene.toml")
    assert p.scene.hardware["target"] == "ice40-up5k" and p.unit.target == "ice40-up5k" and unit_fit(p.unit) is None
    again = tmp_path / "again"
    assert run_main(["verilog", out / "scene.toml", "-o", again]).returncode == 0
    assert (again / "specular.v").read_text() == (out / "specular.v").read_text()
    refused = tmp_path / "refused"
    line = one_line(run_main(["generate", "--n", "5", "--n", "45", "--n", "200", "--n", "1000", "--n", "10",
                              "--structure", "direct", "--target", "ice40-up5k", "-o", refused]))
    assert re.search(r"\d+ SB_MAC16 against 8 on ice40-up5k; try structure = \"shifted\"", line), line
    assert not refused.exists()
