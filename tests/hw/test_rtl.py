# amaranth: UnusedElaboratable=no
"""The Amaranth unit against the golden model, in Amaranth's simulator.

Small, targeted runs (a few hundred vectors each): edge codes, several
configurations and roundings, random valid and back-pressure, reset in
mid-stream, the latency and the one-result-per-cycle throughput. Exhaustive
checks are Verilator's job (``sim/``).
"""

import itertools
import random

import numpy as np
import pytest
from amaranth.hdl import Module, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.sim import Simulator

from cubispec.hw.arith import clamp, round_to, round_window, shift_round
from cubispec.hw.pipeline import material_width
from cubispec.hw.unit import SpecularUnit
from cubispec.model.cubic import Cubic
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fixedpoint import Format, Rounding
from cubispec.model.fixedpoint import shift_round as model_shift_round
from cubispec.model.golden import check_int64, evaluate, evaluate_exact
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.model.unit import UnitSpec
from cubispec.model.codes import edge_codes as model_edge_codes
from cubispec.sim.stream import user_tag
from util import check_protocol, drive

# Hand-made cubics (the fitting module is tested elsewhere).
CUBICS = {
    "n1": Cubic(1, "exact", 0.0, 0.0, 1.0, 0.0, None, None, 0.0, 0.0),
    "n5": Cubic(5, "interp", 3.992, -4.180, 1.187, 0.56, 0.5, 1 / 18, 0.87, 0.56),
    "n45": Cubic(45, "interp", 364.0, -690.3, 327.3, 0.93, 0.5, 1 / 18, 0.985, 0.93),
    "n1000": Cubic(1000, "interp", 1.796e5, -3.584e5, 178801.0, 0.9971, 0.5, 1 / 18, 0.9993, 0.9971),
}

FLOOR, HALF_UP, HALF_EVEN = Rounding.FLOOR, Rounding.HALF_UP, Rounding.HALF_EVEN


def _all_steps(rounding, x2=24, x3=22, p=18):
    return dict(x2=Step(x2, rounding), x3=Step(x3, rounding), pa=Step(p, rounding),
                pb=Step(p, rounding), pc=Step(p, rounding), out_rounding=rounding)


CONFIGS = {
    "default": DatapathConfig(),
    "floor": DatapathConfig(**_all_steps(FLOOR)),
    "half_even": DatapathConfig(**_all_steps(HALF_EVEN)),
    "uq1_15_out": DatapathConfig(out=Format(False, 1, 15)),
    # Two integer input bits (many codes above 1.0); x2 and pc keep more bits
    # than their operands have (exact left shifts); mixed roundings.
    "mixed": DatapathConfig(x=Format(False, 2, 10), x2=Step(24), x3=Step(16, HALF_EVEN),
                            pa=Step(14, FLOOR), pb=Step(30), pc=Step(26), out=Format(False, 0, 12),
                            out_rounding=HALF_EVEN),
}


def scene(names, base=None, frac=12):
    """``(cfg, rom)`` for the named hand-made cubics."""
    base = base or DatapathConfig()
    cubics = [CUBICS[n] for n in names]
    cfg = base.replace(**coefficient_formats(cubics, frac, base.coef_rounding))
    return cfg, build_rom(cfg, [(n, CUBICS[n]) for n in names])


def golden(cfg, rom, items):
    """Expected outputs of ``[(material, x), ...]``: the exact model, checked
    against the numpy model where int64 holds the configuration."""
    if not items:
        return []
    mats = [m for m, _ in items]
    xs = [x for _, x in items]
    exact = evaluate_exact(cfg, rom, mats, xs)
    try:
        check_int64(cfg)
    except ConfigError:
        return exact
    assert list(evaluate(cfg, rom, mats, xs)) == exact
    return exact


def edge_codes(cfg, rom):
    """Every material's edge codes (the model's one definition), as ``(material, x)`` items."""
    return [(m, x) for m in range(len(rom)) for x, _ in model_edge_codes(cfg, rom, m)]


def random_items(cfg, rom, count, seed):
    """Inputs weighted towards the interesting part of the range."""
    rnd = random.Random(seed)
    one, top = cfg.x_sat.one, cfg.x.max_code
    items = []
    for _ in range(count):
        m = rnd.randrange(len(rom))
        t = rom.codes(m).cutoff
        kind = rnd.random()
        if kind < 0.5:
            x = rnd.randint(max(0, t - 4), one)           # blooming zone and epicentre
        elif kind < 0.8:
            x = rnd.randint(0, top)
        else:
            x = min(top, max(0, t + rnd.randint(-3, 3)))
        items.append((m, x))
    return items


# -- the simulation harness ---------------------------------------------------

def check_results(unit, items, trace, *, final_complete=True):
    """Per reset segment, the results are the golden outputs of the inputs
    accepted in that segment, in order, none dropped or duplicated, each with
    the user bits its own input carried."""
    cfg, rom = unit.cfg, unit.rom
    segments = sorted({a[1] for a in trace.accepted} | {t[1] for t in trace.taken})
    last = max(segments, default=0)
    for seg in segments:
        ins = [items[a[2]] for a in trace.accepted if a[1] == seg]
        outs = [t[2] for t in trace.taken if t[1] == seg]
        sent = [user_tag(a[2], unit.user_bits) for a in trace.accepted if a[1] == seg]
        users = [t[3] for t in trace.taken if t[1] == seg]
        assert users == sent[:len(users)], f"segment {seg}: user bits {users} for inputs that carried {sent}"
        expected = golden(cfg, rom, ins)
        assert len(outs) <= len(ins)
        if seg == last and final_complete:
            assert len(outs) == len(ins), f"segment {seg}: {len(ins)} in, {len(outs)} out"
        for j, (got, want) in enumerate(zip(outs, expected)):
            assert got == want, (f"segment {seg}, result {j}: material {ins[j][0]} x {ins[j][1]}: "
                                 f"got {got}, golden {want}")
    assert sorted(a[2] for a in trace.accepted) == list(range(len(trace.accepted)))


def check_timing(unit, trace):
    """With o_ready always high, every result leaves exactly ``latency``
    cycles after its input was accepted."""
    assert len(trace.accepted) == len(trace.taken)
    for (c_in, _, _), (c_out, *_) in zip(trace.accepted, trace.taken):
        assert c_out - c_in == unit.latency


# -- arithmetic helpers ---------------------------------------------------------

def _wrap(code, fmt):
    code &= (1 << fmt.width) - 1
    if fmt.signed and code >> (fmt.width - 1):
        code -= 1 << fmt.width
    return code


@pytest.mark.parametrize("value_signed", [False, True])
def test_arith_rounding_matches_model(value_signed):
    """shift_round / round_to / round_window give the model's codes, for
    every 7-bit input, every mode, right and left shifts, narrow and wide
    targets."""
    width, frac = 7, 6
    v = Signal(signed(width) if value_signed else unsigned(width))
    m = Module()
    cases = []
    for shift, rounding, (fsigned, int_bits) in itertools.product(
            range(-2, 7), Rounding, [(True, 2), (True, 4), (False, 1), (False, 4)]):
        fmt = Format(fsigned, int_bits, frac - shift)
        direct = Signal(signed(fmt.width) if fmt.signed else unsigned(fmt.width))
        windowed = Signal.like(direct)
        natural = shift_round(v, shift, rounding)
        raw = Signal(natural.shape())
        window, wfrac = round_window(v, frac, fmt, rounding)
        m.d.comb += [direct.eq(round_to(v, frac, fmt, rounding)),
                     windowed.eq(round_to(window, wfrac, fmt, rounding)),
                     raw.eq(natural)]
        cases.append((shift, rounding, fmt, direct, windowed, raw))
    lo_hi = Signal(signed(6))
    m.d.comb += lo_hi.eq(clamp(v, -5, 9, Format(True, 6, 0)))
    sim = Simulator(m)
    codes = range(-(1 << width - 1), 1 << width - 1) if value_signed else range(1 << width)

    async def bench(ctx):
        for code in codes:
            ctx.set(v, code)
            for shift, rounding, fmt, direct, windowed, raw in cases:
                want = model_shift_round(code, shift, rounding)
                assert ctx.get(raw) == want, (code, shift, rounding, "natural width")
                assert ctx.get(direct) == _wrap(want, fmt), (code, shift, rounding, fmt)
                assert ctx.get(windowed) == _wrap(want, fmt), (code, shift, rounding, fmt, "window")
            assert ctx.get(lo_hi) == min(max(code, -5), 9)

    sim.add_testbench(bench)
    sim.run()


def test_arith_argument_checks():
    v = Signal(8)
    with pytest.raises(ConfigError, match="shift must be an integer"):
        shift_round(v, 1.5, FLOOR)
    with pytest.raises(ConfigError, match="rounding must be one of"):
        shift_round(v, 1, "nearest")
    with pytest.raises(ConfigError, match="fmt must be a Format"):
        round_to(v, 4, "UQ1.3", FLOOR)
    with pytest.raises(ConfigError, match="clamp bounds"):
        clamp(v, 3, 2, Format(False, 8, 0))


# -- the component --------------------------------------------------------------

def test_signature_and_structure():
    cfg, rom = scene(["n45", "n1000", "n5"])
    unit = SpecularUnit(UnitSpec(cfg, rom, 1))
    members = dict(unit.signature.members.items())
    assert list(members) == ["i", "o"]
    assert members["i"].flow == wiring.In and members["o"].flow == wiring.Out
    assert members["i"].signature.flip() == stream.Signature(data.StructLayout(
        {"x": unsigned(cfg.x.width), "material": unsigned(material_width(rom))}))
    assert members["o"].signature == stream.Signature(data.StructLayout({"y": unsigned(cfg.out.width)}))
    assert material_width(rom) == 2

    cfg1, rom1 = scene(["n45"])
    single = SpecularUnit(UnitSpec(cfg1, rom1, user_bits=7))
    assert single.i.payload.shape() == data.StructLayout({"x": unsigned(cfg1.x.width), "user": unsigned(7)})
    assert single.o.payload.shape() == data.StructLayout({"y": unsigned(cfg1.out.width), "user": unsigned(7)})
    assert not single.has_rom and single.rom_bits == 0

    raw = cfg.raw_bits()
    assert sorted(m.name for m in unit.multipliers) == sorted(k for k in raw if k != "sum")
    for mul in unit.multipliers:
        assert mul.product_width == raw[mul.name] == sum(mul.widths)
        assert not mul.constant
    assert all(m.constant for m in single.multipliers if m.name in ("a*x3", "b*x2", "c*x"))
    for k in (0, 1, 2, 3):
        u = SpecularUnit(UnitSpec(cfg, rom, k))
        assert u.latency == 2 + 3 * k == len(u.stages)
        assert u.stages[0].name == "in" and u.stages[-1].name == "out"
        assert u.register_bits == sum(s.bits for s in u.stages)
    assert SpecularUnit(UnitSpec(cfg, rom, 2)).register_bits > SpecularUnit(UnitSpec(cfg, rom, 1)).register_bits


@pytest.mark.parametrize("bad", [-1, 5, 1.5, True, "1", None])
def test_multiplier_stages_checked(bad):
    cfg, rom = scene(["n45"])
    # a bad UnitSpec is a caller's bug (TypeError/ValueError), not the user's ConfigError (exit 2)
    with pytest.raises((TypeError, ValueError), match=r"multiplier_stages must be an integer in 0 \.\. 4, not") as e:
        UnitSpec(cfg, rom, bad)
    assert not isinstance(e.value, ConfigError)


def test_arguments_checked():
    cfg, rom = scene(["n45"])
    with pytest.raises(TypeError, match="cfg must be a DatapathConfig"):
        UnitSpec("cfg", rom)
    with pytest.raises(TypeError, match="rom must be a Rom"):
        UnitSpec(cfg, [1, 2])
    other, _ = scene(["n45"], frac=10)
    with pytest.raises(ValueError, match="same DatapathConfig") as e:
        UnitSpec(other, rom)
    assert not isinstance(e.value, ConfigError)
    with pytest.raises(TypeError, match="a unit must be described by a UnitSpec, not"):
        SpecularUnit(cfg)


def test_unit_spec_is_one_comparable_value():
    cfg, rom = scene(["n45", "n5"])
    spec = UnitSpec(cfg, rom, 4, prune=False)
    assert spec == UnitSpec(cfg, rom, 4, prune=False) and hash(spec) == hash(UnitSpec(cfg, rom, 4, prune=False))
    assert spec != spec.replace(prune=True) and spec.replace(prune=True).prune
    assert spec.schedule == "timed" and spec.replace(multiplier_stages=3).schedule == "levels"
    unit = SpecularUnit(spec)
    assert unit.spec is spec and unit.prune is False and unit.pruned == ()


@pytest.mark.parametrize("k", [0, 1, 2])
@pytest.mark.parametrize("names", [["n45"], ["n1"], ["n45", "n1000", "n5", "n1"]],
                         ids=["one-material", "n1-constant", "four-materials"])
def test_edge_codes_back_to_back(names, k):
    """Edge codes streamed with valid and ready always high: one result per
    cycle, each exactly ``latency`` cycles after its input, all golden."""
    cfg, rom = scene(names)
    unit = SpecularUnit(UnitSpec(cfg, rom, k))
    items = edge_codes(cfg, rom)
    trace = drive(unit, items)
    check_protocol(unit, trace)
    check_results(unit, items, trace)
    check_timing(unit, trace)
    accepted = [a[0] for a in trace.accepted]
    taken = [t[0] for t in trace.taken]
    assert accepted == list(range(len(items)))          # never back-pressured
    assert taken == list(range(unit.latency, unit.latency + len(items)))


@pytest.mark.parametrize("name,k", [("default", 1), ("floor", 0), ("floor", 2), ("half_even", 1),
                                    ("half_even", 2), ("uq1_15_out", 1), ("mixed", 0), ("mixed", 2)])
def test_configurations_random_stalls(name, k):
    """Each configuration, random valid and random back-pressure."""
    frac = 10 if name == "mixed" else 12
    cfg, rom = scene(["n5", "n45", "n1000"], CONFIGS[name], frac=frac)
    unit = SpecularUnit(UnitSpec(cfg, rom, k))
    items = edge_codes(cfg, rom) + random_items(cfg, rom, 250, seed=k)
    trace = drive(unit, items, p_valid=0.75, p_ready=0.6, seed=17 + k)
    check_protocol(unit, trace)
    check_results(unit, items, trace)
    assert any(not c[4] and c[3] for c in trace.cycles)   # the output really stalled


@pytest.mark.parametrize("k", [0, 1, 2])
def test_random_valid_ready_high(k):
    """Bubbles in the input and o_ready high: the latency holds exactly."""
    cfg, rom = scene(["n45", "n5"], CONFIGS["half_even"])
    unit = SpecularUnit(UnitSpec(cfg, rom, k))
    items = random_items(cfg, rom, 200, seed=100 + k)
    trace = drive(unit, items, p_valid=0.5, seed=k)
    check_protocol(unit, trace)
    check_results(unit, items, trace)
    check_timing(unit, trace)


@pytest.mark.parametrize("k,user_bits", [(0, 0), (1, 0), (2, 0), (0, 1), (2, 9), (4, 33)])
def test_reset_mid_stream(k, user_bits):
    """Resets with results in flight and the output stalled: nothing accepted
    before a reset comes out after it, nothing transfers during it, and the
    stream afterwards is golden; user bits come out with their own value."""
    cfg, rom = scene(["n45", "n1000"])
    unit = SpecularUnit(UnitSpec(cfg, rom, k, user_bits=user_bits))
    items = random_items(cfg, rom, 300, seed=7 + k)
    resets = [(40, 1), (95, 3), (180, 2)]
    trace = drive(unit, items, p_valid=0.8, p_ready=0.7, resets=resets, seed=3 + k)
    check_protocol(unit, trace)
    check_results(unit, items, trace)
    if user_bits:
        assert len({t[3] for t in trace.taken}) > min(len(trace.taken) // 2, 1 << user_bits) // 2
    # Results were in flight at some reset: some accepted inputs never came out.
    assert len(trace.taken) < len(trace.accepted)
    for c, n in resets:
        after = trace.cycles[c + n]
        assert after[5] == 0 and not after[3]          # o_y cleared, nothing valid
        assert not any(a[0] in range(c, c + n) for a in trace.accepted)


def test_stall_holds_every_stage():
    """A long stall with a full pipeline, then release: every result comes
    out once, in order."""
    cfg, rom = scene(["n45", "n5"])
    unit = SpecularUnit(UnitSpec(cfg, rom, 2))
    items = random_items(cfg, rom, 40, seed=5)
    rnd_ready = iter([1] * 5 + [0] * 60 + [1] * 10 + [0, 1] * 200)

    top = Module()
    top.submodules.dut = unit
    sim = Simulator(top)
    sim.add_clock(1e-6)
    out = []

    async def bench(ctx):
        i = 0
        for _ in range(500):
            ctx.set(unit.i.valid, i < len(items))
            if i < len(items):
                ctx.set(unit.i.payload.material, items[i][0])
                ctx.set(unit.i.payload.x, items[i][1])
            ready = next(rnd_ready, 1)
            ctx.set(unit.o.ready, ready)
            if i < len(items) and ctx.get(unit.i.ready):
                i += 1
            if ready and ctx.get(unit.o.valid):
                out.append(ctx.get(unit.o.payload.y))
            await ctx.tick()
            if len(out) == len(items):
                break

    sim.add_testbench(bench)
    sim.run()
    assert out == golden(cfg, rom, items)


def test_golden_edge_values():
    """Sanity of the scenes the tests use: 1.0 gives full scale, below the
    cutoff gives 0, codes above 1.0 give the same as 1.0."""
    for name in ("default", "uq1_15_out", "mixed"):
        cfg, rom = scene(["n5", "n45"], CONFIGS[name], frac=10 if name == "mixed" else 12)
        one = cfg.x_sat.one
        for m, codes in enumerate(rom.materials):
            assert evaluate_exact(cfg, rom, m, one) == cfg.full_scale
            assert evaluate_exact(cfg, rom, m, cfg.x.max_code) == cfg.full_scale
            assert evaluate_exact(cfg, rom, m, codes.cutoff - 1) == 0
    assert np.all(np.asarray(golden(cfg, rom, [(0, 0), (1, 0)])) == 0)


def test_csd_digits_are_signed_nonadjacent_and_exact():
    from cubispec.hw.schedule import csd_digits
    rnd = random.Random(5)
    for c in [0, 1, -1, 3, 45, -45, (1 << 40) - 1, -(1 << 33)] + [rnd.randint(-(1 << 70), 1 << 70) for _ in range(300)]:
        d = csd_digits(c)
        assert sum(s << p for s, p in d) == c and all(s in (1, -1) for s, _ in d)
        assert all(b - a >= 2 for (_, a), (_, b) in zip(d, d[1:]))
        # never more nonzero digits than binary has ones (of |c|), plus one
        assert len(d) <= bin(abs(c)).count("1") + 1
    assert csd_digits(7) == [(-1, 0), (1, 3)]       # 8 - 1


@pytest.mark.parametrize("structure_name", ["direct", "horner", "shifted"])
def test_constant_coefficients_at_depth_4_random_stalls(structure_name):
    """One material: the coefficients are constants, and the timed schedule
    builds their products from signed digits in an adder tree (no DSP)."""
    from cubispec.hw.pipeline import pipeline
    cfg, rom = scene(["n45"], DatapathConfig(structure=structure_name))
    spec = UnitSpec(cfg, rom, 4)
    consts = [m for m in pipeline(spec).multipliers if m.constant]
    assert consts, "a one-material unit multiplies by constants"
    unit = SpecularUnit(spec)
    items = edge_codes(cfg, rom) + random_items(cfg, rom, 200, seed=4)
    trace = drive(unit, items, p_valid=0.8, p_ready=0.6, seed=29)
    check_protocol(unit, trace)
    check_results(unit, items, trace)
    assert any(not c[4] and c[3] for c in trace.cycles)   # the output really stalled
