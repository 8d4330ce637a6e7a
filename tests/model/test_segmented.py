"""The segmented structure's golden model against exact rational arithmetic.

The reference here is written from ``docs/fixed-point.md`` ("The segmented
structure, step by step") alone, in Fractions with its own rounding; it
shares no arithmetic with ``model/structures/segmented.py``."""

from fractions import Fraction
from math import floor

import numpy as np
import pytest

from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fit import fit
from cubispec.model.fixedpoint import Format
from cubispec.model.golden import evaluate, evaluate_exact
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.model.scene import parse_scene, plan
from cubispec.model.structures.segmented import segment_fit

HALF = Fraction(1, 2)


def rnd(v, frac, mode):
    """``v`` (a Fraction) to ``frac`` bits, as a Fraction."""
    s = v * (1 << frac)
    q = floor(s)
    if mode == "half_up":
        q = floor(s + HALF)
    elif mode == "half_even":
        r = s - q
        q = q + (1 if r > HALF or (r == HALF and q % 2) else 0)
    return Fraction(q, 1 << frac)


def reference(cfg, m, x):
    """The output code of material codes ``m`` at input code ``x``."""
    one = Fraction(1)
    xv = min(Fraction(x, 1 << cfg.x.frac_bits), one)
    if xv < Fraction(m.cutoff, 1 << cfg.x.frac_bits):
        return 0
    S = cfg.segments
    scale = max(0, S.bit_length() - 1 - 4)
    z = min((one - xv) * (1 << m.shift), one)
    j = min(floor(z * S), S - 1)
    tb = min(cfg.x.frac_bits - (S.bit_length() - 1), cfg.x2.frac_bits)
    u = rnd(z * S - j, tb, cfg.x2.rounding.value) / (1 << scale)
    a, b, c, d = m.table[j]
    A, B, C = (Fraction(code, 1 << getattr(cfg, n).frac_bits) for code, n in ((a, "a"), (b, "b"), (c, "c")))
    D = Fraction(d, 1 << (cfg.c.frac_bits + scale))
    pa = rnd(A * u, cfg.pa.frac_bits, cfg.pa.rounding.value)
    pb = rnd((pa + B) * u, cfg.pb.frac_bits, cfg.pb.rounding.value)
    pc = rnd((pb + C) * u, cfg.pc.frac_bits, cfg.pc.rounding.value)
    s = min(max(pc + D, 0), one)
    y = rnd(s, cfg.out.frac_bits, cfg.out_rounding.value) * (1 << cfg.out.frac_bits)
    return min(int(y), cfg.out.max_code)


def small(ns, segments=8, xb=11, ob=8, coef_frac=13, prod=13, rounding="half_up", t_step=Step(30)):
    x, out = Format(False, 1, xb - 1), Format(False, 0, ob)
    cubics = [fit(n, "interp") for n in ns]
    base = DatapathConfig(x=x, out=out, structure="segmented", segments=segments, pa=Step(prod, rounding),
                          pb=Step(prod, rounding), pc=Step(prod, "floor"), out_rounding=rounding, x2=t_step)
    cfg = base.replace(**coefficient_formats(cubics, coef_frac, base.coef_rounding, structure="segmented", x=x,
                                             segments=segments, out=out))
    return cfg, build_rom(cfg, [(f"n{n:g}", cu) for n, cu in zip(ns, cubics)])


@pytest.mark.parametrize("segments,t_step,rounding", [(1, Step(30), "half_up"), (8, Step(30), "half_even"),
                                                     (32, Step(30), "floor"), (8, Step(4, "half_up"), "half_up"),
                                                     (4, Step(5, "floor"), "half_even")])
def test_golden_paths_against_fractions_on_every_code(segments, t_step, rounding):
    cfg, rom = small((1.5, 5, 45), segments=segments, t_step=t_step, rounding=rounding)
    codes = np.arange(cfg.x.max_code + 1)
    for i, m in enumerate(rom.materials):
        want = [reference(cfg, m, int(x)) for x in codes]
        assert evaluate(cfg, rom, i, codes).tolist() == want
        assert evaluate_exact(cfg, rom, i, codes.tolist()) == want


def test_one_ulp_against_x_to_the_n():
    """The issue's accuracy: at every input code |y - x^n| <= one output ulp
    (x^n in Fractions' float, far finer than the 8-bit output)."""
    cfg, rom = small((1, 5, 45, 120.5), segments=16, xb=14, ob=8, coef_frac=12, prod=12)
    codes = np.arange(cfg.x_sat.one + 1)
    xv = codes / cfg.x_sat.one
    for i, m in enumerate(rom.materials):
        y = evaluate(cfg, rom, i, codes) / (1 << cfg.out.frac_bits)
        err = np.abs(y - xv ** m.n).max() * (1 << cfg.out.frac_bits)
        assert err <= 1.0, (m.n, err)


def test_segment_fit_is_minimax():
    """The fit's error equioscillates: the error at five points alternates in
    sign with the magnitude of the maximum (a cubic's minimax property)."""
    (c0, c1, c2, c3), emax = segment_fit(45.0, 2, 8, 3)
    t = np.linspace(0, 1, 20001)
    g = (1 - (3 + t) / (8 * 4.0)) ** 45
    e = g - (c0 + c1 * t + c2 * t * t + c3 * t ** 3)
    assert abs(np.abs(e).max() - emax) <= 1e-3 * emax
    near = np.abs(np.abs(e) - emax) < 0.02 * emax
    signs = np.sign(e[near])
    changes = int(np.count_nonzero(np.diff(signs)))
    assert changes >= 4


def test_table_holds_one_entry_per_segment_and_the_shift():
    cfg, rom = small((5, 45), segments=8)
    for m in rom.materials:
        assert len(m.table) == 8
        one = cfg.x_sat.one
        assert (one - m.cutoff) << m.shift <= one < (one - m.cutoff) << (m.shift + 1) or m.shift == cfg.x.frac_bits
        assert m.n ** 0 == 1 and (m.cutoff / one) ** m.n >= 2.0 ** -(cfg.out.frac_bits + 1)
        assert ((m.cutoff - 1) / one) ** m.n < 2.0 ** -(cfg.out.frac_bits + 1)


def test_segments_checked():
    with pytest.raises(ConfigError, match="power of two"):
        DatapathConfig(structure="segmented", segments=3)
    with pytest.raises(ConfigError, match="only for the segmented"):
        DatapathConfig(structure="horner", segments=4)
    with pytest.raises(ConfigError, match="segments"):
        parse_scene('[datapath]\nstructure = "segmented"\nsegments = 6\n[[material]]\nname = "a"\nn = 5\n')


def test_scene_plans_segmented():
    p = plan(parse_scene('[datapath]\nstructure = "segmented"\nsegments = 8\ninput_bits = 12\noutput_bits = 8\n'
                         'coef_frac = 12\nproduct_frac = 12\n[[material]]\nname = "a"\nn = 5\n'
                         '[[material]]\nname = "b"\nn = 45\n'))
    assert p.cfg.structure == "segmented" and p.cfg.segments == 8
    assert all(len(m.table) == 8 for m in p.rom.materials)
