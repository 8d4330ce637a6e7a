"""The segmented structure's RTL against its golden model, on every input
code of small units, on both schedules (Amaranth's simulator)."""

import numpy as np
import pytest

from cubispec.hw.pipeline import pipeline
from cubispec.hw.unit import SpecularUnit
from cubispec.hw.verilog import verilog_text
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.fit import fit
from cubispec.model.fixedpoint import Format
from cubispec.model.golden import evaluate_exact
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.model.unit import UnitSpec
from util import check_protocol, drive


def unit_spec(ns, segments, stages, xb=9, ob=7, t_step=Step(30)):
    x, out = Format(False, 1, xb - 1), Format(False, 0, ob)
    cubics = [fit(n, "interp") for n in ns]
    base = DatapathConfig(x=x, out=out, structure="segmented", segments=segments, pa=Step(11), pb=Step(11),
                          pc=Step(11), x2=t_step)
    cfg = base.replace(**coefficient_formats(cubics, 11, base.coef_rounding, structure="segmented", x=x,
                                             segments=segments, out=out))
    rom = build_rom(cfg, [(f"n{n:g}", cu) for n, cu in zip(ns, cubics)])
    return UnitSpec(cfg, rom, stages)


@pytest.mark.parametrize("ns,segments,stages,t_step", [((5, 45, 120.5), 4, 4, Step(30)), ((5, 45, 120.5), 4, 1, Step(30)),
                                                       ((45,), 8, 4, Step(30)), ((5, 45), 1, 0, Step(30)),
                                                       ((5, 200), 4, 4, Step(3)), ((5, 200), 4, 2, Step(4, "floor"))])
def test_rtl_every_code(ns, segments, stages, t_step):
    spec = unit_spec(ns, segments, stages, t_step=t_step)
    unit = SpecularUnit(spec)
    codes = range(spec.cfg.x.max_code + 1)
    items = [(m, x) for m in range(len(ns)) for x in codes]
    trace = drive(unit, items, p_valid=0.9, p_ready=0.8, seed=1)
    check_protocol(unit, trace)
    got = [y for _, _, y, _ in trace.taken]
    want = [evaluate_exact(spec.cfg, spec.rom, m, x) for m, x in items]
    assert got == want
    assert min(t[0] - a[0] for a, t in zip(trace.accepted, trace.taken)) == unit.latency


def test_table_counted_and_registered_in_timed():
    spec = unit_spec((5, 45, 120.5), 4, 4)
    p = pipeline(spec)
    table = 3 * 4 * sum(spec.cfg.plugin.table_fields(spec.cfg).values())
    material_word = 3 * sum(spec.rom.field_widths()[f] for f in p.rom_fields)
    assert p.rom_bits == table + material_word
    assert any(name == "table" for s in p.stages for name, _ in s.holds)
    levels = pipeline(spec.at_depth(1))
    assert not any(name == "table" for s in levels.stages for name, _ in s.holds)
    # the timed schedule's table read is a registered memory read (block RAM can absorb it)
    assert "table" in verilog_text(spec)


def test_one_material_one_segment_is_constant_word():
    spec = unit_spec((45,), 1, 4)
    assert pipeline(spec).rom_bits == sum(spec.cfg.plugin.table_fields(spec.cfg).values())
    x = np.arange(spec.cfg.x.max_code + 1)
    unit = SpecularUnit(spec)
    trace = drive(unit, [(0, int(v)) for v in x], seed=2)
    assert [y for _, _, y, _ in trace.taken] == evaluate_exact(spec.cfg, spec.rom, 0, x.tolist())


@pytest.mark.parametrize("ns,segments", [((45,), 8), ((5, 20, 45, 120.5), 64)])
def test_table_in_luts_when_small(ns, segments):
    """The timed schedule's table goes to block RAM only when it fills at
    least half a DP16KD (18 Kbit, the ECP5 target's block RAM); else the
    memory asks Yosys for logic. The levels schedule's read is combinational."""
    spec = unit_spec(ns, segments, 4)
    bits = len(ns) * segments * sum(spec.cfg.plugin.table_fields(spec.cfg).values())
    assert ('rom_style = "logic"' in verilog_text(spec)) == (2 * bits < 18 * 1024)
    assert 'rom_style' not in verilog_text(spec.at_depth(2))
