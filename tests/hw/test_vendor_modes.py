# amaranth: UnusedElaboratable=no
"""The vendor modes of iCE40 (``dsp = "ice40"``, SB_MAC16) and Nexus (``dsp =
"nexus"``, MULT18X18), each on its own target: the unit with the
primitives' Amaranth behaviour against the golden model, the Verilog's
instances, the exhaustive Verilator proof with the primitive's simulation
model (and its failure when the model's input registers are bypassed), and
the formal proof (and its failure when the model ignores the clock enable).
ECP5's mode has the same checks in tests/hw/test_mult18x18d.py and
tests/sim/test_formal.py; the models themselves are checked against Yosys'
cells in tests/tools/test_vendor_models.py."""

import re

import pytest

from cubispec.hw.cost import unit_cost
from cubispec.hw.pipeline import pipeline
from cubispec.hw.schedule import register_name
from cubispec.hw.unit import SpecularUnit
from cubispec.hw.verilog import manifest, verilog_text
from cubispec.model.datapath import DatapathConfig
from cubispec.model.scene import parse_scene, plan
from cubispec.model.unit import UnitSpec
from cubispec.sim.engines import simulate
from cubispec.sim.formal import harness_text, prove_formal
from cubispec.tools.targets import TARGETS
from cubispec.tools.targets.flow import unit_netlist
from test_rtl import check_results, edge_codes, random_items, scene
from util import check_protocol, drive

#: family -> (the primitive's register parameters as the Verilog writes them, the model's clock-enable test).
MODES = {"ice40": ((".A_REG(1'h1)", ".B_REG(1'h1)"), "if (CE) begin"),
         "nexus": ((".REGINPUTA(\"REGISTER\")", ".REGINPUTB(\"REGISTER\")", ".REGOUTPUT(\"REGISTER\")"),
                   "if (CEA)")}

SHIFTED = ('[datapath]\nstructure = "shifted"\ninput_bits = 12\noutput_bits = 10\n[[material]]\nname = "a"\n'
           'n = 10\n[[material]]\nname = "b"\nn = 200\n')


def _spec(family, structure_name="direct", names=("n5", "n45", "n1000"), **kw):
    cfg, rom = scene(list(names), DatapathConfig(structure=structure_name))
    return UnitSpec(cfg, rom, 4, dsp=family, target=TARGETS[family].name(), **kw)


@pytest.mark.parametrize("family", list(MODES))
@pytest.mark.parametrize("structure_name", ["direct", "shifted"])
def test_amaranth_behaviour_random_stalls_and_resets(family, structure_name):
    spec = _spec(family, structure_name, user_bits=2)
    unit = SpecularUnit(spec)
    items = edge_codes(spec.cfg, spec.rom) + random_items(spec.cfg, spec.rom, 200, seed=3)
    trace = drive(unit, items, p_valid=0.8, p_ready=0.6, resets=[(50, 2)], seed=17)
    check_protocol(unit, trace)
    check_results(unit, items, trace)


@pytest.mark.parametrize("family", list(MODES))
def test_the_verilog_instantiates_one_registered_primitive_per_product(family):
    mult = TARGETS[family].vendor_dsp
    spec = _spec(family)
    text = verilog_text(spec)
    instances = re.findall(rf"\b{mult.name} #\((.*?)\)\s*(\w+)\s*\(", text, re.S)
    assert len(instances) == unit_cost(spec)["dsp18"] > 0
    for params, _ in instances:
        for p in MODES[family][0]:
            assert p in params, (p, params)
    assert f"module {mult.name}" not in text           # the vendor's cell is synthesised, not the model
    assert mult.name not in verilog_text(spec.replace(dsp="inferred"))
    st = pipeline(spec)
    inside = [w for s in st.stages for _, w in s.inside]
    # the operand registers of every primitive, and its product register where it has one
    out = [mult.product_bits] if mult.output_register else []
    assert sorted(inside) == sorted(([mult.operand_bits] * 2 + out) * len(instances))
    assert st.register_bits < pipeline(spec.replace(dsp="inferred")).register_bits


@pytest.mark.parametrize("family", list(MODES))
def test_each_primitive_with_enables_of_its_own_has_its_own_copies(family):
    """With ``own_enables`` (Nexus), no two primitives share a clock-enable
    net, each primitive's enable (and the input register's) is made from a
    copy of the output's valid register of its own, and the formal harness
    checks every copy; else every primitive of a rank shares the rank's
    enable."""
    mult = TARGETS[family].vendor_dsp
    spec = _spec(family)
    text = verilog_text(spec)
    pins = ("CEA", "CEOUT") if family == "nexus" else ("CE",)
    nets = {pin: re.findall(rf"\.{pin}\((\w+)\)", text) for pin in pins}
    n = unit_cost(spec)["dsp18"]
    for pin, found in nets.items():
        assert len(found) == n
        assert (len(set(found)) == n) == mult.own_enables, (pin, found)
    stages = pipeline(spec).stages
    shared = [register_name(s.name, h) for s in stages for h, _ in s.holds if h == "ce_valid"]
    own = [register_name(s.name, h) for s in stages for h, _ in s.holds if h.startswith("ce_valid_")]
    # one copy per primitive, for its operand and product registers alike, and the input register's
    assert len(own) == (n + 1 if mult.own_enables else 0) and len(set(own)) == len(own)
    assert not mult.own_enables or sum(h.endswith("_ce_valid_in_xs") for h in own) == 1
    _, connects = harness_text(manifest(spec))
    copies = {c.split(" dut.")[-1] for c in connects if " dut_copies[" in c}
    assert copies == set(shared) | set(own)


@pytest.mark.parametrize("family", [f for f in MODES if TARGETS[f].vendor_dsp.own_enables])
def test_synthesis_keeps_each_primitives_enables_apart(family, tmp_path):
    """Yosys merges equal flip-flops whatever their ``keep``: each copy is
    loaded under the enable it feeds, so that the netlist still has one
    clock-enable net per primitive and pin."""
    spec = _spec(family)
    net = unit_netlist(verilog_text(spec), "specular", target=spec.target, cache_dir=tmp_path).read_text()
    n = unit_cost(spec)["dsp18"]
    for pin in ("CEA", "CEOUT"):
        found = re.findall(rf"\.{pin}\(([^)]*)\)", net)
        assert len(found) == n and len(set(found)) == n, (pin, found)


@pytest.mark.parametrize("family", list(MODES))
def test_verilator_proof_with_the_model(family, tmp_path):
    """Every code of every material through the primitives' Verilog and the
    model, with back-pressure, input gaps and resets in mid-stream."""
    spec = _spec(family, "shifted", names=("n5", "n1000"))
    res = simulate(spec, engine="verilator", exhaustive=True, valid_prob=0.8, reset_at=(300, 5000),
                   workers=1, cache_dir=tmp_path)
    assert res.passed and res.mismatches == 0 and res.vectors == res.total == 2 * (spec.cfg.x.max_code + 1)


@pytest.mark.parametrize("family, register", [("ice40", "input"), ("nexus", "input"), ("nexus", "output")])
def test_the_proof_fails_when_the_models_registers_are_bypassed(family, register, tmp_path, monkeypatch):
    mult = TARGETS[family].vendor_dsp
    if register == "input":
        broken = re.sub(rf"\? {mult.input_registers[0]} :", "? A :", mult.sim_model)
    else:
        broken = re.sub(rf"\? {mult.output_register} :", "? prod[35:0] :", mult.sim_model)
    assert broken != mult.sim_model
    monkeypatch.setattr(mult, "sim_model", broken)
    res = simulate(_spec(family, "direct", names=("n5", "n45")), engine="verilator", exhaustive=True, workers=1,
                   cache_dir=tmp_path)
    assert not res.passed and res.mismatches > 0


# The broken model on iCE40 alone: Nexus' timed unit is the deeper (its BMC
# and cover take a minute per run here), and the failure it would show is
# the same property's. Nexus' model's registers fail its Verilator proof above.
@pytest.mark.parametrize("family, broken", [("ice40", False), ("ice40", True), ("nexus", False)],
                         ids=["ice40-model", "ice40-model-ignoring-ce", "nexus-model"])
def test_the_formal_proof_with_the_model(family, broken, tmp_path, monkeypatch):
    mult = TARGETS[family].vendor_dsp
    spec = plan(parse_scene(SHIFTED, "formal.toml")).unit.replace(multiplier_stages=4, dsp=family,
                                                                  target=TARGETS[family].name())
    if broken:
        test = MODES[family][1]
        assert test in mult.sim_model
        monkeypatch.setattr(mult, "sim_model", mult.sim_model.replace(test, test.replace("(C", "(1'b1 || C")))
    res = prove_formal(spec, tmp_path, reach=False)
    assert res.passed != broken, res.describe()
    if broken:
        assert "p_tracked" in res.failure.failed, res.describe()
