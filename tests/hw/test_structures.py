# amaranth: UnusedElaboratable=no
"""The structures horner, shifted and exact, and the pruning of the RTL.

* ``Doc`` (``tests/util.py``) is an independent model of the three structures written from
  ``docs/fixed-point.md`` alone: Fraction arithmetic, its own rounding, its
  own interval derivation of the formats and its own quantization (the change
  of basis of the shifted form, the shift ``K``, the full-scale adjust).
* numpy == exact on every 16-bit input code, several n per structure; the
  doc model == golden on edge and random codes, several configurations.
* The RTL against the golden model in Amaranth's simulator (stalls, every
  material) for every structure, ``multiplier_stages`` 0 and 1, pruned and
  generic; Verilator ``--lint-only -Wall``.
* The shifted basis at n = 10^4: 1e-3 of the float cubic in int64 with 12
  coefficient fractional bits, where the direct form needs 70-bit products.
* Pruning: what is proven idle, recorded, left out, and still bit-equal.
"""

import random
import re
import subprocess
from fractions import Fraction
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cubispec.hw.pipeline import pipeline
from cubispec.hw.unit import SpecularUnit
from cubispec.hw.verilog import VERILOG_NAME, emit, manifest, ports_of, verilog_text
from cubispec.model.datapath import ALL_STRUCTURES, STRUCTURES, DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fit import fit
from cubispec.model.fixedpoint import Format
from cubispec.model.golden import check_int64, evaluate, evaluate_exact, idle_steps
from cubispec.model.quantize import build_rom, coefficient_formats, resolve_structure, shifted_basis
from cubispec.model.rom import MaterialCodes, Rom
from cubispec.model.scene import parse_scene, plan
from cubispec.sim.toolchain import verilator_bin, verilator_env
from cubispec.model.unit import UnitSpec
from cubispec.model.codes import edge_codes
from util import Doc, check_protocol, doc_coef_formats, drive

UQ = lambda i, f: Format(False, i, f)  # noqa: E731
SQ = lambda i, f: Format(True, i, f)  # noqa: E731


# =============================================================================
# Materials and configurations
# =============================================================================

@cache
def cubic(n, variant="interp"):
    return fit(n, variant)


MATERIALS = {
    "horner": [(1, "interp"), (2, "interp"), (5, "interp"), (45, "interp"), (45, "minzero"), (1000, "interp")],
    "shifted": [(1, "interp"), (2, "interp"), (5, "interp"), (45, "interp"), (45, "minzero"), (1000, "interp"),
                (1e4, "interp")],
}


def _all(rounding, pa, pb, pc, **kw):
    return dict(pa=Step(pa, rounding), pb=Step(pb, rounding), pc=Step(pc, rounding), out_rounding=rounding, **kw)


CONFIGS = {
    # (DatapathConfig keywords, coefficient fractional bits)
    "default": (dict(), 12),
    # all floor, UQ1.15 output, products at different widths
    "floor": (_all("floor", 14, 16, 18, out=UQ(1, 15), coef_rounding="floor"), 12),
    # all half_even, products coarser than the coefficients, narrow output
    "even_coarse": (_all("half_even", 9, 10, 11, out=UQ(0, 12), coef_rounding="half_even"), 12),
    # every step a different mode; pa keeps more bits than a * t has (an exact left shift)
    "mixed": (dict(pa=Step(30, "half_even"), pb=Step(17, "floor"), pc=Step(19, "half_up"), out=UQ(1, 15),
                   out_rounding="half_even", coef_rounding="half_up"), 11),
    # two integer input bits: 3/4 of the codes are above 1.0
    "wide_x": (dict(x=UQ(2, 14), pa=Step(18, "half_up"), pb=Step(18, "half_even"), pc=Step(18, "floor"),
                    out=UQ(1, 12), out_rounding="floor"), 12),
    # every rounding step drops exactly one bit: half of the products are ties,
    # negative ones included; the output keeps all but one sum bit
    "ties_up": (_all("half_up", 11, 18, 25, x=UQ(1, 8), out=UQ(1, 24), coef_rounding="half_up"), 4),
    "ties_even": (_all("half_even", 11, 18, 25, x=UQ(1, 8), out=UQ(1, 24)), 4),
}


@cache
def setup(structure_name, config_name, materials=None):
    kw, coef_frac = CONFIGS[config_name]
    mats = MATERIALS[structure_name] if materials is None else materials
    named = [(f"n{n:g}{'' if v == 'interp' else '_' + v}", cubic(n, v)) for n, v in mats]
    base = DatapathConfig(structure=structure_name, **kw)
    cfg = base.replace(**coefficient_formats([cu for _, cu in named], coef_frac, base.coef_rounding,
                                             structure=structure_name, x=base.x))
    return cfg, build_rom(cfg, named), dict(named)


def numpy_ok(cfg):
    try:
        check_int64(cfg)
        return True
    except ConfigError:
        return False


def sample_codes(cfg, rom, index, k, seed):
    """Edge codes of one material plus ``k`` random ones (half near the top)."""
    one = cfg.x_sat.one
    T = rom.codes(index).cutoff
    edges = {0, 1, 2, T - 2, T - 1, T, T + 1, T + 2, one - 2, one - 1, one, one + 1, cfg.x.max_code, one // 2}
    rng = np.random.default_rng(seed)
    rand = rng.integers(0, cfg.x.max_code + 1, size=k).tolist()
    near = rng.integers(max(0, T - 64), one + 1, size=k // 2).tolist()
    return sorted(c for c in edges | set(rand) | set(near) if 0 <= c <= cfg.x.max_code)


STRUCT_CONFIGS = [(s, c) for s in ("horner", "shifted") for c in CONFIGS]


# =============================================================================
# Configuration and quantization against the doc
# =============================================================================

def test_structures_listed():
    assert STRUCTURES == ("direct", "horner", "shifted")
    assert ALL_STRUCTURES == STRUCTURES + ("exact", "segmented")
    for s in ALL_STRUCTURES:
        assert DatapathConfig(structure=s).structure == s
    with pytest.raises(ConfigError, match="structure must be one of"):
        DatapathConfig(structure="horner2")


@pytest.mark.parametrize("structure_name,config_name", STRUCT_CONFIGS)
def test_formats_and_codes_follow_doc(structure_name, config_name):
    cfg, rom, cubics = setup(structure_name, config_name)
    doc = Doc(cfg)
    # coefficient formats
    want = doc_coef_formats(list(cubics.values()), CONFIGS[config_name][1], cfg.coef_rounding.value,
                            structure_name, cfg.x.frac_bits)
    for n in "abc":
        assert (getattr(cfg, n).int_bits, getattr(cfg, n).frac_bits) == want[n], n
    # derived formats
    got = cfg.horner_formats()
    assert {k: (f.int_bits, f.frac_bits) for k, f in got.items()} == doc.formats
    assert all(f.signed for f in got.values())
    assert cfg.sum_format == got["sum"] and cfg.clamped_format == UQ(1, cfg.pc.frac_bits)
    for n in "abc":
        assert cfg.product_format(n) == got["p" + n]
    # codes
    for i, (name, cu) in enumerate(cubics.items()):
        m = rom.codes(i)
        assert (m.a, m.b, m.c, m.cutoff, m.adjust, m.shift) == doc.codes(cu), name
        if structure_name == "shifted":
            assert m.adjust == 0


def test_shifted_coefficients_match_the_paper_summary():
    # SUMMARY: n = 45: q = (-2.423, 1.569, -0.0889) at k = 4; O(1) at any n
    q = shifted_basis(cubic(45), DatapathConfig().x)
    assert q["shift"] == 4
    assert [round(float(q[k]), 3) for k in ("q1", "q2")] == [-2.423, 1.569]
    assert round(float(q["q3"]), 4) == -0.0889
    l45 = cubic(45).l
    assert q["shift"] == int(np.floor(np.log2(1 / (1 - l45))))
    for n in (5, 45, 100, 1000, 1e4):
        q = shifted_basis(cubic(n), DatapathConfig().x)
        assert all(abs(float(q[k])) < 6 for k in ("q1", "q2", "q3")), (n, q)
        T = q["cutoff"]
        assert (2 ** 15 - T) << q["shift"] <= 2 ** 15 < (2 ** 15 - T) << (q["shift"] + 1)
    # exact forms: k = 0 and integer coefficients
    for n, want in ((1, (-1, 0, 0)), (2, (-2, 1, 0)), (3, (-3, 3, -1))):
        q = shifted_basis(cubic(n), DatapathConfig().x)
        assert q["shift"] == 0 and (q["q1"], q["q2"], q["q3"]) == want


def test_shifted_exact_change_of_basis():
    # 1 + q1 z + q2 z^2 + q3 z^3 equals the cubic up to a + b + c - 1, exactly
    for n in (5, 45, 1000):
        cu = cubic(n)
        q = shifted_basis(cu, DatapathConfig().x)
        a, b, c = (Fraction(getattr(cu, k)) for k in "abc")
        for x in (Fraction(0), Fraction(1, 3), Fraction(9, 10), Fraction(1)):
            z = (1 - x) * 2 ** q["shift"]
            lhs = 1 + q["q1"] * z + q["q2"] * z ** 2 + q["q3"] * z ** 3
            assert lhs - (a * x ** 3 + b * x ** 2 + c * x) == 1 - (a + b + c)


def test_horner_formats_need_the_structure():
    with pytest.raises(ConfigError, match="horner_formats"):
        DatapathConfig().horner_formats()
    with pytest.raises(ConfigError, match="product name"):
        DatapathConfig().product_format("d")
    d = DatapathConfig(structure="shifted").describe()
    assert d["structure"] == "shifted" and d["sum_value"] == "1 + pc" and d["coefficients"]["a"] == "q3"
    assert DatapathConfig(structure="horner").describe()["pb"]["value"] == "ua * x"
    assert DatapathConfig(structure="exact").describe()["clamp"] is None


def test_rom_checks_structure_fields():
    cfg = DatapathConfig(structure="shifted", a=SQ(3, 12), b=SQ(3, 12), c=SQ(3, 12))
    one = cfg.x_sat.one
    Rom(cfg, [MaterialCodes("m", 5, 0, 0, -4096, one - one // 4, 0, 2)])
    with pytest.raises(ConfigError, match="exceed 1"):
        Rom(cfg, [MaterialCodes("m", 5, 0, 0, -4096, one - one // 4, 0, 3)])
    with pytest.raises(ConfigError, match="shift must be"):
        Rom(cfg, [MaterialCodes("m", 5, 0, 0, -4096, one, 0, 16)])
    with pytest.raises(ConfigError, match="only for the shifted"):
        Rom(DatapathConfig(), [MaterialCodes("m", 5, 0, 0, 4096, 0, 0, 1)])
    ex = DatapathConfig(structure="exact")
    with pytest.raises(ConfigError, match="exact structure holds only"):
        Rom(ex, [MaterialCodes("m", 3, 1 << 12, 0, 0, 0)])
    rom = Rom(ex, [MaterialCodes("x", 1, 0, 0, 1 << 12, 0), MaterialCodes("x2", 2, 0, 1 << 12, 0, 5)])
    assert list(rom.field_slices()) == ["square", "cutoff"] and rom.column("square").tolist() == [0, 1]
    assert rom.words() == [0, 1 | (5 << 1)]
    shifted_rom = setup("shifted", "default")[1]
    assert list(shifted_rom.field_slices()) == ["a", "b", "c", "cutoff", "shift"]
    assert "shift=11" in shifted_rom.dump()


def test_quantize_refusals():
    ex = DatapathConfig(structure="exact")
    with pytest.raises(ConfigError, match="material 'n5'.*exact structure"):
        build_rom(ex, [("n5", cubic(5))])
    with pytest.raises(ConfigError, match="need the input format"):
        coefficient_formats([cubic(5)], 12, "half_even", structure="shifted")
    cfg = DatapathConfig(structure="shifted", a=SQ(2, 12), b=SQ(2, 12), c=SQ(2, 12))
    with pytest.raises(ConfigError, match="material 'n45': coefficient c"):
        build_rom(cfg, [("n45", cubic(45))])     # q1 = -2.42 needs 3 integer bits


# =============================================================================
# numpy == exact == doc
# =============================================================================

ALL_16BIT = np.arange(1 << 16, dtype=np.int64)


@pytest.mark.parametrize("structure_name,config_name", [("horner", "default"), ("horner", "floor"),
                                                        ("shifted", "default"), ("shifted", "even_coarse")])
def test_numpy_equals_exact_exhaustive(structure_name, config_name):
    cfg, rom, _ = setup(structure_name, config_name)
    assert cfg.x.width == 16 and numpy_ok(cfg)
    for i in range(len(rom)):
        fast = evaluate(cfg, rom, i, ALL_16BIT)
        exact = np.array(evaluate_exact(cfg, rom, i, range(1 << 16)), dtype=np.int64)
        bad = np.flatnonzero(fast != exact)
        assert bad.size == 0, (rom.codes(i).name, int(bad[0]), int(fast[bad[0]]), int(exact[bad[0]]))


@pytest.mark.parametrize("structure_name,config_name", STRUCT_CONFIGS)
def test_doc_vs_golden_sampled(structure_name, config_name):
    cfg, rom, _ = setup(structure_name, config_name)
    doc = Doc(cfg)
    for i in range(len(rom)):
        m = rom.codes(i)
        codes = sample_codes(cfg, rom, i, 120, seed=i)
        want = [doc(x, m.a, m.b, m.c, m.cutoff, m.shift) for x in codes]
        assert evaluate_exact(cfg, rom, i, codes) == want, m.name
        if numpy_ok(cfg):
            assert evaluate(cfg, rom, np.full(len(codes), i), np.array(codes)).tolist() == want, m.name
        # full scale at 1.0 and above
        assert evaluate_exact(cfg, rom, i, [cfg.x_sat.one, cfg.x.max_code]) == [doc.full_scale] * 2


@pytest.mark.parametrize("structure_name,config_name", STRUCT_CONFIGS)
def test_numpy_equals_exact_random(structure_name, config_name):
    cfg, rom, _ = setup(structure_name, config_name)
    rng = np.random.default_rng(3)
    x = rng.integers(0, cfg.x.max_code + 1, size=3000)
    mat = rng.integers(0, len(rom), size=3000)
    if not numpy_ok(cfg):
        # too wide for int64: the numpy path must refuse, never wrap
        with pytest.raises(ConfigError, match="int64"):
            evaluate(cfg, rom, mat, x)
        return
    assert evaluate(cfg, rom, mat, x).tolist() == evaluate_exact(cfg, rom, mat.tolist(), x.tolist())


mode = st.sampled_from(["floor", "half_up", "half_even"])


@st.composite
def random_config(draw):
    structure_name = draw(st.sampled_from(["horner", "shifted"]))
    x = draw(st.sampled_from([UQ(1, 15), UQ(1, 12), UQ(2, 13), UQ(1, 9)]))
    out = UQ(draw(st.integers(0, 1)), draw(st.integers(6, 18)))
    kw = dict(structure=structure_name, x=x, out=out, out_rounding=draw(mode), coef_rounding=draw(mode))
    for step in ("pa", "pb", "pc"):
        kw[step] = Step(draw(st.integers(6, 30)), draw(mode))
    coef_frac = draw(st.integers(6, 14))
    mats = draw(st.lists(st.sampled_from(MATERIALS["shifted"]), min_size=1, max_size=4, unique=True))
    return kw, coef_frac, mats


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_config(), st.integers(0, 2 ** 32 - 1))
def test_random_configs(drawn, seed):
    kw, coef_frac, mats = drawn
    named = [(f"n{n:g}{v}", cubic(n, v)) for n, v in mats]
    cfg = DatapathConfig(**kw)
    cfg = cfg.replace(**coefficient_formats([cu for _, cu in named], coef_frac, cfg.coef_rounding,
                                            structure=cfg.structure, x=cfg.x))
    doc = Doc(cfg)
    try:
        rom = build_rom(cfg, named)
    except ConfigError as e:
        # only the horner form adjusts c, and it may need more than the cap
        assert cfg.structure == "horner" and "full scale" in str(e)
        return
    for i, (_, cu) in enumerate(named):
        m = rom.codes(i)
        assert (m.a, m.b, m.c, m.cutoff, m.adjust, m.shift) == doc.codes(cu)
        codes = sample_codes(cfg, rom, i, 30, seed)
        want = [doc(x, m.a, m.b, m.c, m.cutoff, m.shift) for x in codes]
        assert evaluate_exact(cfg, rom, i, codes) == want
        if numpy_ok(cfg):
            assert evaluate(cfg, rom, i, np.array(codes)).tolist() == want


@pytest.mark.parametrize("structure_name,kw,step,held", [
    ("horner", {}, "ua*x", True),                          # n = 10^4: 26-bit coefficients, ua SQ28.20: 65 bits
    ("horner", dict(coef_frac=24), "ua*x", False),          # ua SQ28.32 by a 32-bit x: 92 bits
    ("shifted", dict(a=SQ(36, 12)), "a*z", True),          # 48 + 17 bits
    ("shifted", dict(a=SQ(60, 12)), "a*z", False),         # 72 + 17 bits
    ("exact", dict(x=UQ(1, 31)), "x*x", True),             # 64 bits
    ("exact", dict(x=UQ(1, 41)), "x*x", False),            # 84 bits
])
def test_numpy_holds_or_refuses_wide_products(structure_name, kw, step, held):
    # Products up to 82 bits are held in int64 halves (mul_round); wider ones
    # are refused, naming the step, and the exact path alone follows the doc.
    if structure_name == "horner":
        x = UQ(1, 31) if "coef_frac" in kw else DatapathConfig().x
        base = DatapathConfig(structure="horner", x=x)
        cfg = base.replace(**coefficient_formats([cubic(1e4)], kw.get("coef_frac", 12), base.coef_rounding,
                                                 structure="horner", x=x))
        rom = build_rom(cfg, [("n1e4", cubic(1e4))])
    elif structure_name == "shifted":
        base = DatapathConfig(structure="shifted")
        f = coefficient_formats([cubic(45)], 12, base.coef_rounding, structure="shifted", x=base.x)
        cfg = base.replace(**{**f, **kw})
        rom = build_rom(cfg, [("n45", cubic(45))])
    else:
        cfg = DatapathConfig(structure="exact", **kw)
        rom = build_rom(cfg, [("n2", cubic(2))])
    assert cfg.raw_bits()[step] > 63
    doc = Doc(cfg)
    m = rom.codes(0)
    codes = sample_codes(cfg, rom, 0, 60, seed=1)
    want = [doc(x, m.a, m.b, m.c, m.cutoff, m.shift) for x in codes]
    if held:
        assert evaluate(cfg, rom, 0, np.array(codes)).tolist() == want
    else:
        with pytest.raises(ConfigError) as e:
            evaluate(cfg, rom, 0, np.arange(10))
        assert repr(step) in str(e.value) and "int64" in str(e.value) and cfg.structure in str(e.value)
    assert evaluate_exact(cfg, rom, 0, codes) == want


# -- the exact forms ------------------------------------------------------------

EXACT_SCENES = {"x": [1], "x2": [2], "mixed": [1, 2], "mixed3": [2, 1, 2]}


@cache
def exact_setup(name, out=None, rounding="half_up", x=None):
    ns = EXACT_SCENES[name]
    named = [(f"m{i}_n{n}", cubic(n)) for i, n in enumerate(ns)]
    base = DatapathConfig(out=out or UQ(0, 16), out_rounding=rounding, x=x or UQ(1, 15))
    base = resolve_structure(base, [cu for _, cu in named])
    assert base.structure == "exact"
    cfg = base.replace(**coefficient_formats([cu for _, cu in named], 12, base.coef_rounding))
    return cfg, build_rom(cfg, named)


def test_resolve_structure():
    base = DatapathConfig(structure="shifted")
    assert resolve_structure(base, [cubic(1), cubic(2)]).structure == "exact"
    assert resolve_structure(base, [cubic(1), cubic(3)]) is base
    assert resolve_structure(base, [cubic(2.0000001)]) is base
    assert resolve_structure(base, []) is base


@pytest.mark.parametrize("name", list(EXACT_SCENES))
@pytest.mark.parametrize("out,rounding,x", [(None, "half_up", None), (UQ(1, 15), "floor", None),
                                            (UQ(0, 8), "half_even", UQ(2, 14)), (UQ(1, 20), "half_up", None)])
def test_exact_forms_exhaustive(name, out, rounding, x):
    cfg, rom = exact_setup(name, out, rounding, x)
    doc = Doc(cfg)
    codes = np.arange(cfg.x.max_code + 1, dtype=np.int64)
    for i, m in enumerate(rom.materials):
        assert (m.a, m.b, m.c, m.cutoff, m.adjust, m.shift) == doc.codes(cubic(m.n))
        fast = evaluate(cfg, rom, i, codes).tolist()
        assert fast == evaluate_exact(cfg, rom, i, codes.tolist())
        sample = codes[::97].tolist() + [cfg.x_sat.one - 1, cfg.x_sat.one, cfg.x.max_code]
        assert [fast[c] for c in sample] == [doc(c, m.a, m.b, m.c, m.cutoff) for c in sample]
        assert fast[cfg.x_sat.one] == cfg.full_scale


# =============================================================================
# Accuracy: the shifted basis at large n
# =============================================================================

def _unit_error(cfg, rom, cu, lo_frac=0.0):
    """max |Y / full_scale - cubic.unit(x)| over every saturated code (from
    ``lo_frac`` of the range: codes below the cutoff give 0 on both sides)."""
    one = cfg.x_sat.one
    x = np.arange(int(one * lo_frac), one + 1, dtype=np.int64)
    y = evaluate(cfg, rom, 0, x) if numpy_ok(cfg) else np.array(evaluate_exact(cfg, rom, 0, x.tolist()))
    return float(np.max(np.abs(y / cfg.full_scale - cu.unit(x / one))))


def _best_direct_in_63_bits(cu, coef_frac, x_fmt):
    """The direct form at ``coef_frac`` with the widest x2, x3 whose products
    keep within 63 bits (one int64 product each)."""
    f = coefficient_formats([cu], coef_frac, DatapathConfig().coef_rounding)
    x3f = 63 - f["a"].width - 1
    x2f = min(63 - f["b"].width - 1, 63 - x_fmt.width - 1, 2 * x_fmt.frac_bits)
    cfg = DatapathConfig(x=x_fmt, x2=Step(x2f), x3=Step(x3f), **f)
    assert max(cfg.raw_bits().values()) <= 63
    return cfg, build_rom(cfg, [("n", cu)])


@pytest.mark.parametrize("x_bits", [15, 23])
def test_shifted_meets_1e3_at_n_1e4_where_direct_needs_70_bit_products(x_bits):
    cu = cubic(1e4)
    x_fmt = UQ(1, x_bits)
    lo = 0.9996   # below the cutoff 0.99971 both are 0
    assert cu.cutoff > lo
    base = DatapathConfig(x=x_fmt, structure="shifted")
    cfg = base.replace(**coefficient_formats([cu], 12, base.coef_rounding, structure="shifted", x=x_fmt))
    rom = build_rom(cfg, [("n1e4", cu)])
    assert numpy_ok(cfg) and max(cfg.raw_bits().values()) <= 50
    assert max(getattr(cfg, n).int_bits for n in "abc") <= 4
    err = _unit_error(cfg, rom, cu, lo)
    assert err < 1e-4                                   # measured: 3.5e-5 (16-bit), 4.7e-5 (24-bit)
    # on top of the float fit's error against x^n, over every code
    one = cfg.x_sat.one
    xv = np.arange(int(one * lo), one + 1) / one
    y = evaluate(cfg, rom, 0, np.arange(int(one * lo), one + 1)) / cfg.full_scale
    assert np.max(np.abs(y - xv ** 1e4)) <= np.max(np.abs(cu.unit(xv) - xv ** 1e4)) + 1e-3

    # The direct form at the same 12 coefficient fractional bits: 70-bit products.
    dbase = DatapathConfig(x=x_fmt)
    direct = dbase.replace(**coefficient_formats([cu], 12, dbase.coef_rounding))
    assert max(direct.raw_bits().values()) == direct.raw_bits()["b*x2"] == 70
    # The best direct configuration whose products keep within 63 bits misses by far.
    cfg_d, rom_d = _best_direct_in_63_bits(cu, 12, x_fmt)
    assert _unit_error(cfg_d, rom_d, cu, lo) > 0.5
    if x_bits == 23:
        # With a 24-bit input (what n = 10^4 needs, docs: log2(n) + 9 fractional
        # bits) only 1 coefficient fractional bit lets the direct form keep its
        # products within 63 bits and meet 1e-3 (measured: 9.0e-4); 2 .. 12 do not.
        for frac in (2, 4, 8, 12):
            cfg_d, rom_d = _best_direct_in_63_bits(cu, frac, x_fmt)
            assert _unit_error(cfg_d, rom_d, cu, lo) > 1e-3, frac


def test_structure_errors_default_widths():
    """Every structure close to the float cubic with the default widths at n = 45 and 1000."""
    for n in (45, 1000):
        cu = cubic(n)
        for s in STRUCTURES:
            base = DatapathConfig(structure=s)
            cfg = base.replace(**coefficient_formats([cu], 12, base.coef_rounding, structure=s, x=base.x))
            rom = build_rom(cfg, [("m", cu)])
            assert _unit_error(cfg, rom, cu) < 5e-4, (n, s)


# =============================================================================
# The RTL in Amaranth's simulator
# =============================================================================

def stream(unit, items, *, p_valid=0.8, p_ready=0.6, seed=0):
    """Drive ``items`` through ``unit`` with random valid and back-pressure
    (the shared driver); checks the handshake, that a stalled output holds,
    and the latency; returns the outputs in order."""
    trace = drive(unit, items, p_valid=p_valid, p_ready=p_ready, seed=seed)
    check_protocol(unit, trace)
    got = [y for _, _, y, _ in trace.taken]
    assert len(got) == len(items), f"{len(got)} of {len(items)} results"
    assert min(t[0] - a[0] for a, t in zip(trace.accepted, trace.taken)) == unit.latency
    return got


def stimulus(cfg, rom, count, seed):
    """Edge codes of every material, then ``count`` random ones."""
    rnd = random.Random(seed)
    one, top = cfg.x_sat.one, cfg.x.max_code
    items = [(m, x) for m in range(len(rom)) for x, _ in edge_codes(cfg, rom, m)]
    for _ in range(count):
        m = rnd.randrange(len(rom))
        t = rom.codes(m).cutoff
        kind = rnd.random()
        x = (rnd.randint(max(0, t - 4), one) if kind < 0.6 else rnd.randint(0, top))
        items.append((m, x))
    return items


def check_rtl(cfg, rom, k, prune, count=200, seed=0):
    unit = SpecularUnit(UnitSpec(cfg, rom, k, prune=prune))
    items = stimulus(cfg, rom, count, seed)
    got = stream(unit, items, seed=seed + k)
    want = evaluate_exact(cfg, rom, [m for m, _ in items], [x for _, x in items])
    bad = [(items[j], g, w) for j, (g, w) in enumerate(zip(got, want)) if g != w]
    assert not bad, f"{len(bad)} mismatches, first {bad[0]}"
    return unit


@pytest.mark.parametrize("prune", [True, False], ids=["pruned", "generic"])
@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("structure_name", ["horner", "shifted"])
def test_rtl_default(structure_name, k, prune):
    cfg, rom, _ = setup(structure_name, "default")
    unit = check_rtl(cfg, rom, k, prune, count=250, seed=k)
    assert unit.latency == 2 + 3 * k == len(unit.stages)
    assert [m.name for m in unit.multipliers] == [n for n in cfg.raw_bits() if "*" in n]
    assert len(unit.multipliers) == 3
    for mul in unit.multipliers:
        assert mul.product_width == cfg.raw_bits()[mul.name] == sum(mul.widths)
    if not prune:
        assert unit.pruned == ()


@pytest.mark.parametrize("structure_name,config_name,k", [
    ("horner", "floor", 1), ("horner", "mixed", 0), ("horner", "wide_x", 1), ("horner", "ties_even", 1),
    ("shifted", "floor", 0), ("shifted", "even_coarse", 1), ("shifted", "wide_x", 1),
    ("shifted", "ties_up", 0)])
def test_rtl_configurations(structure_name, config_name, k):
    cfg, rom, _ = setup(structure_name, config_name)
    check_rtl(cfg, rom, k, True, count=150, seed=3)


@pytest.mark.parametrize("structure_name", ["horner", "shifted"])
@pytest.mark.parametrize("n", [45, 1])
def test_rtl_one_material(structure_name, n):
    cfg, rom, _ = setup(structure_name, "default", ((n, "interp"),))
    unit = check_rtl(cfg, rom, 1, True, count=120, seed=5)
    assert not unit.has_rom and unit.rom_bits == 0
    assert all(m.constant for m in unit.multipliers if m.name.startswith("a*"))


@pytest.mark.parametrize("prune", [True, False], ids=["pruned", "generic"])
@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("name", list(EXACT_SCENES))
def test_rtl_exact(name, k, prune):
    cfg, rom = exact_setup(name)
    unit = check_rtl(cfg, rom, k, prune, count=120, seed=k)
    squares = {rom.field_value(m, "square") for m in rom.materials}
    if prune:
        assert len(unit.multipliers) == (0 if squares == {0} else 1)
        assert unit.latency == (2 if squares == {0} else 2 + k)
        assert "cutoff" in unit.pruned
        assert ("x*x" in unit.pruned) == (squares == {0})
        if len(rom) > 1:      # the mixed scenes: only the square bit is stored
            assert squares == {0, 1} and unit.pipeline.rom_fields == ("square",)
    else:
        assert len(unit.multipliers) == 1 and unit.latency == 2 + k and unit.pruned == ()


def test_rtl_exact_other_formats():
    cfg, rom = exact_setup("mixed", UQ(0, 8), "half_even", UQ(2, 14))
    check_rtl(cfg, rom, 1, True, count=150, seed=9)
    cfg, rom = exact_setup("mixed3", UQ(1, 20), "half_up")
    check_rtl(cfg, rom, 0, True, count=150, seed=9)


@pytest.mark.parametrize("structure_name", ALL_STRUCTURES)
def test_latency_formula(structure_name):
    if structure_name == "exact":
        cfg, rom = exact_setup("mixed")
        formula = lambda k: 2 + k  # noqa: E731
    elif structure_name == "direct":
        cfg, rom, _ = setup("horner", "default")
        cfg = cfg.replace(structure="direct")
        rom = build_rom(cfg, [(m.name, cubic(m.n)) for m in rom.materials])
        formula = lambda k: 2 + 3 * k  # noqa: E731
    elif structure_name == "segmented":
        # its codes are per segment: coded here (tests/model/test_segmented.py has its oracle)
        base = DatapathConfig(structure="segmented", segments=4)
        cfg = base.replace(**coefficient_formats([cubic(5), cubic(45)], 12, base.coef_rounding, structure="segmented",
                                                 x=base.x, segments=4, out=base.out))
        rom = build_rom(cfg, [("m5", cubic(5)), ("m45", cubic(45))])
        formula = lambda k: 2 + 3 * k  # noqa: E731   (the table read is combinational in levels)
    else:
        cfg, rom, _ = setup(structure_name, "default")
        formula = lambda k: 2 + 3 * k  # noqa: E731
    for k in range(4):
        for prune in (True, False):
            st_ = pipeline(UnitSpec(cfg, rom, k, prune=prune))
            assert st_.latency == formula(k) == len(st_.stages), (k, prune)
            assert st_.stages[0].name == "in" and st_.stages[-1].name == "out"
            assert st_.structure == structure_name


# =============================================================================
# Pruning
# =============================================================================

def hand_rom(cfg, materials):
    return Rom(cfg, [MaterialCodes(*m) for m in materials])


def test_idle_steps_proofs():
    # horner n = 45, 1000: the sum never goes below 0 at or above the cutoff
    # (it does below it: that is where the cutoff acts)
    cfg, rom, _ = setup("horner", "default", ((45, "interp"), (1000, "interp")))
    idle = idle_steps(cfg, rom)
    assert "clamp_low" in idle and "cutoff" not in idle
    # check the proof by brute force: the sum at every code >= T
    sums = [cfg.plugin.exact_sum(cfg, m, x) for m in rom.materials for x in range(m.cutoff, cfg.x_sat.one + 1)]
    assert min(sums) >= 0
    assert ("clamp_high" in idle) == (max(sums) <= 1 << cfg.sum_format.frac_bits)
    assert "clamp_high" not in idle    # n = 1000 goes above 1 near x = 1
    # all cutoffs 0 and f = x, x^2, x^3: nothing ever leaves [0, 1]
    cfg, rom, _ = setup("shifted", "default", ((1, "interp"), (2, "interp"), (3, "interp")))
    assert idle_steps(cfg, rom) == {"cutoff", "clamp_z", "clamp_low", "clamp_high"}
    with pytest.raises(ConfigError, match="same DatapathConfig"):
        idle_steps(DatapathConfig(), rom)


def test_cutoff_idle_below_a_nonzero_cutoff_keeps_clamp_low():
    # c = -1: the sum is -x <= 0 everywhere, so the output is 0 below the
    # cutoff without it: the cutoff is idle but the low clamp is not.
    cfg = DatapathConfig(a=SQ(4, 12), b=SQ(4, 12), c=SQ(4, 12))
    rom = hand_rom(cfg, [("neg", 1, 0, 0, -4096, 20000), ("pos", 1, 0, 0, 4096, 0)])
    idle = idle_steps(cfg, rom)
    assert "cutoff" in idle and "clamp_low" not in idle and "clamp_high" in idle
    for k in (0, 1):
        unit = check_rtl(cfg, rom, k, True, count=150, seed=k)
        assert unit.pruned == ("cutoff", "clamp_high", "rom.a", "rom.b")
        assert "cutoff" not in unit.pipeline.rom_fields


def test_shifted_cutoff_pruned_keeps_clamp_z():
    # q1 = -4, k = 2, T = 3/4: below T, z saturates to 1 and s = 1 - 4 < 0, so
    # the output is 0 there without the cutoff; but without the saturation of
    # z it would not be: clamp_z must stay when the cutoff goes.
    cfg = DatapathConfig(structure="shifted", a=SQ(4, 12), b=SQ(4, 12), c=SQ(4, 12))
    one = cfg.x_sat.one
    rom = hand_rom(cfg, [("m", 5, 0, 0, -4 * 4096, 3 * one // 4, 0, 2),
                         ("n", 5, 0, 0, -4 * 4096, 3 * one // 4 + 8, 0, 2)])
    idle = idle_steps(cfg, rom)
    assert "cutoff" in idle and "clamp_z" not in idle and "clamp_low" not in idle
    for k in (0, 1):
        unit = check_rtl(cfg, rom, k, True, count=150, seed=k)
        assert "cutoff" in unit.pruned and "clamp_z" not in unit.pruned
    # the same with the cutoff kept (prune=False) and a one-material unit
    check_rtl(cfg, rom, 1, False, count=100, seed=2)
    one_mat = hand_rom(cfg, [("m", 5, 0, 0, -4 * 4096, 3 * one // 4, 0, 2)])
    unit = check_rtl(cfg, one_mat, 0, True, count=100, seed=4)
    assert "clamp_z" not in unit.pruned


def test_pruned_units_are_smaller_and_equal():
    """n = 1, 2, 3 in the shifted form: every saturation idle, q3 = 0 and
    k = 0 for all three (constants, not stored)."""
    cfg, rom, _ = setup("shifted", "default", ((1, "interp"), (2, "interp"), (3, "interp")))
    for k in (0, 1):
        pruned = check_rtl(cfg, rom, k, True, count=150, seed=k)
        generic = check_rtl(cfg, rom, k, False, count=150, seed=k)
        assert pruned.pruned == ("cutoff", "clamp_z", "clamp_low", "clamp_high", "rom.shift")
        assert generic.pruned == () and generic.pipeline.rom_fields == ("a", "b", "c", "cutoff", "shift")
        assert pruned.pipeline.rom_fields == ("a", "b", "c")
        assert pruned.rom_bits < generic.rom_bits
        assert pruned.register_bits < generic.register_bits


def test_pruned_direct_modular_sum():
    # f = x, x^2, x^3 in the direct form: both clamps idle, the sum is kept
    # modulo 2 (only the bits of [0, 1]) in every register
    named = [(f"n{n}", cubic(n)) for n in (1, 2, 3)]
    base = DatapathConfig()
    cfg = base.replace(**coefficient_formats([cu for _, cu in named], 12, base.coef_rounding))
    rom = build_rom(cfg, named)
    for k in (0, 2):
        pruned = check_rtl(cfg, rom, k, True, count=150, seed=k)
        generic = check_rtl(cfg, rom, k, False, count=100, seed=k)
        assert pruned.pruned[:3] == ("cutoff", "clamp_low", "clamp_high")
        if k:
            assert pruned.register_bits < generic.register_bits
            cub = {s.name: dict(s.holds) for s in pruned.stages}["cub1"]
            assert cub["s_bc"] == cfg.clamped_format.width


def test_prune_argument_and_manifest(tmp_path):
    cfg, rom, _ = setup("shifted", "default", ((1, "interp"), (2, "interp")))
    with pytest.raises(TypeError, match="prune must be True or False"):
        SpecularUnit(UnitSpec(cfg, rom, 1, prune="yes"))
    data = emit(UnitSpec(cfg, rom, 1), tmp_path / "p")
    assert data == manifest(UnitSpec(cfg, rom, 1))
    assert data["pruned"] == list(pipeline(UnitSpec(cfg, rom, 1)).pruned) == data["cost"]["pruned"]
    assert data["structure"] == "shifted" and "rom.a" in data["pruned"]
    assert [m["shift"] for m in data["materials"]] == [0, 0]
    stored = data["rom"]["stored"]
    assert list(stored["fields"]) == data["cost"]["rom_fields"] == ["b", "c"]
    assert stored["word_width"] == cfg.b.width + cfg.c.width
    text = (tmp_path / "p" / VERILOG_NAME).read_text()
    assert "pruned: " in text and "shifted basis" in text
    generic = emit(UnitSpec(cfg, rom, 1, prune=False), tmp_path / "g")
    assert generic["pruned"] == [] and list(generic["rom"]["stored"]["fields"]) == list(rom.field_slices())
    assert (tmp_path / "g" / VERILOG_NAME).read_text() == verilog_text(UnitSpec(cfg, rom, 1, prune=False))
    assert verilog_text(UnitSpec(cfg, rom, 1, prune=False)) != verilog_text(UnitSpec(cfg, rom, 1))


# =============================================================================
# Verilator lint
# =============================================================================

def lint(path):
    proc = subprocess.run([verilator_bin(), "--lint-only", "-Wall", str(path)], env=verilator_env(),
                          capture_output=True, text=True, cwd=path.parent)
    return proc.returncode, proc.stdout + proc.stderr


def _lint_case(case):
    if case in EXACT_SCENES:
        return exact_setup(case)
    structure_name, mats = case
    cfg, rom, _ = setup(structure_name, "default", mats)
    return cfg, rom


EXACT_CUBICS = ((1, "interp"), (2, "interp"), (3, "interp"))
LINT_CASES = [("horner", None), ("shifted", None), ("horner", ((45, "interp"),)),
              ("shifted", EXACT_CUBICS), ("direct", EXACT_CUBICS), "mixed", "x"]


@pytest.mark.parametrize("prune", [True, False], ids=["pruned", "generic"])
@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("case", LINT_CASES, ids=lambda c: c if isinstance(c, str) else
                         f"{c[0]}-{'all' if c[1] is None else len(c[1])}")
def test_verilator_lint_clean(tmp_path, case, k, prune):
    cfg, rom = _lint_case(case)
    emit(UnitSpec(cfg, rom, k, prune=prune), tmp_path / "rtl")
    code, output = lint(tmp_path / "rtl" / VERILOG_NAME)
    assert code == 0, output
    assert "%Warning" not in output and "%Error" not in output, output


_REG_RE = re.compile(r"^\s*reg\s+(?:signed\s+)?(?:\[\d+:\d+\]\s*)?(\\\S+|\w+)", re.MULTILINE)


@pytest.mark.parametrize("case", [("horner", None), ("shifted", None), ("shifted", EXACT_CUBICS),
                                  ("direct", EXACT_CUBICS), "mixed"],
                         ids=["horner", "shifted", "shifted-modular", "direct-modular", "exact-mixed"])
def test_lint_waivers_hide_only_writer_artefacts(tmp_path, case):
    """Without the waivers, only the three waived kinds appear, and no
    unused-signal warning names a register or a port (pruned units included)."""
    cfg, rom = _lint_case(case)
    text = verilog_text(UnitSpec(cfg, rom, 1))
    bare = re.sub(r"/\* verilator lint_o(?:ff|n) \w+ \*/\n", "", text)
    path = tmp_path / VERILOG_NAME
    path.write_text(bare)
    _, output = lint(path)
    warnings = re.findall(r"^%(Warning|Error)-?(\w*): .*?: (.*)$", output, re.MULTILINE)
    assert {kind for level, kind, _ in warnings if level == "Warning"} <= {"WIDTHEXPAND", "PROCASSINIT",
                                                                          "UNUSEDSIGNAL"}, output
    regs, ports = set(_REG_RE.findall(text)), set(ports_of(text))
    for level, kind, message in warnings:
        if kind == "UNUSEDSIGNAL":
            name = re.search(r"'([^']+)'", message).group(1)
            assert name not in regs and name not in ports, message


# =============================================================================
# Scenes
# =============================================================================

GOOD = '[[material]]\nname = "a"\nn = {n}\n'


@pytest.mark.parametrize("structure_name", STRUCTURES)
def test_scene_structures(structure_name):
    text = f'[datapath]\nstructure = "{structure_name}"\n' + GOOD.format(n=45) + GOOD.format(n=1000).replace('"a"', '"b"')
    p = plan(parse_scene(text, "s.toml"))
    assert p.cfg.structure == structure_name and p.prune is True
    assert _unit_error(p.cfg, p.rom, p.cubics[0][1]) < 5e-4
    if structure_name == "shifted":
        assert max(getattr(p.cfg, n).int_bits for n in "abc") <= 3
        assert [m.shift for m in p.rom.materials] == [4, 8]


def test_scene_exact_forms():
    text = GOOD.format(n=1) + GOOD.format(n=2).replace('"a"', '"b"')
    assert plan(parse_scene(text, "s.toml")).cfg.structure == "exact"
    assert plan(parse_scene('[datapath]\nstructure = "horner"\n' + text, "s.toml")).cfg.structure == "exact"
    off = plan(parse_scene("[datapath]\nexact_forms = false\n" + text, "s.toml"))
    assert off.cfg.structure == "direct"
    assert plan(parse_scene("[hardware]\nprune = false\n" + text, "s.toml")).prune is False
    from cubispec.model.scene import SceneError
    for key, section in (("exact_forms", "datapath"), ("prune", "hardware")):
        with pytest.raises(SceneError, match=f"{section}.{key}: must be true or false"):
            parse_scene(f"[{section}]\n{key} = 1\n" + text, "s.toml")
    with pytest.raises(SceneError, match="datapath.structure: must be one of"):
        parse_scene('[datapath]\nstructure = "exact"\n' + text, "s.toml")


def test_identical_materials_keep_one_stored_field(tmp_path):
    """Two materials with equal codes: every field is constant, yet
    i_material must still select a word: one field stays in the ROM."""
    cfg, rom, _ = setup("horner", "default", ((45, "interp"), (45, "interp")))
    unit = check_rtl(cfg, rom, 1, True, count=60, seed=1)
    assert unit.has_rom and unit.pipeline.rom_fields == ("a",)
    assert {"rom.b", "rom.c", "rom.cutoff"} <= set(unit.pruned)
    emit(UnitSpec(cfg, rom, 1), tmp_path / "rtl")
    code, output = lint(tmp_path / "rtl" / VERILOG_NAME)
    assert code == 0 and "%Warning" not in output, output
