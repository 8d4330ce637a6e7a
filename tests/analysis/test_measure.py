"""The accuracy of the simulated RTL, measured on the outputs it delivered
(analysis/measure.py, the exhaustive Verilator proof), not inferred from the
golden model: equal to the prediction for the unit as generated, different
(and a failed run) for a unit with one corrupted ROM word."""

from dataclasses import replace

import pytest

from cubispec.analysis.measure import material_rows, rtl_accuracy
from cubispec.cli.sim import verdict
from cubispec.model.rom import Rom
from cubispec.model.scene import parse_scene, plan
from cubispec.model.unit import UnitSpec
from cubispec.sim.engines import simulate

SCENE = ('[datapath]\ninput_bits = 10\noutput_bits = 10\n[hardware]\nmultiplier_stages = {k}\n'
         '[[material]]\nname = "a"\nn = 45\n[[material]]\nname = "b"\nn = 5\n')


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("verilator")


def _zones(p):
    return [(c.n, c.r, c.l) for _, c in p.cubics]


@pytest.mark.parametrize("k", [1, 4])
def test_measured_on_the_rtl_equals_the_prediction(k, cache):
    p = plan(parse_scene(SCENE.format(k=k), "m.toml"))
    res = simulate(p.unit, exhaustive=True, seed=2, cache_dir=cache, zones=_zones(p), workers=1)
    assert res.passed and res.measured is not None and len(res.measured) == 2
    acc = rtl_accuracy(p, res.measured, res.predicted)
    assert acc["equal"] and verdict(res, acc) == 0
    rows = material_rows(p)
    for m, r in zip(acc["materials"], rows):
        assert m["measured"] == r["errors"] == m["predicted"]
        assert m["measured"]["total_abs"] > 0


def test_a_corrupted_rom_word_changes_the_measured_errors_and_fails(cache):
    p = plan(parse_scene(SCENE.format(k=1), "m.toml"))
    good = p.rom
    bad_codes = list(good.materials)
    bad_codes[1] = replace(bad_codes[1], c=bad_codes[1].c + 40)           # material "b": one ROM word changed
    bad = Rom(good.cfg, tuple(bad_codes))
    # The RTL holds the corrupted word; the proof expects the true ROM's codes.
    res = simulate(UnitSpec(p.cfg, bad, 1), exhaustive=True, seed=2, cache_dir=cache, zones=_zones(p),
                   golden_rom=good, workers=2)
    assert not res.passed and res.mismatches > 0
    assert res.first_mismatch.material == 1
    acc = rtl_accuracy(p, res.measured, res.predicted)
    a, b = acc["materials"]
    assert a["equal"] and not b["equal"] and not acc["equal"]
    assert b["measured"]["mean_abs"] != b["predicted"]["mean_abs"]      # every code above the cutoff moved
    assert b["predicted"] == material_rows(p)[1]["errors"]
    assert verdict(res, acc) == 1
