# amaranth: UnusedElaboratable=no
"""specular.v and specular.json: files, ports, manifest, refusal, Verilator lint."""

import json
import re
import subprocess

import pytest

from cubispec.hw.pipeline import pipeline
from cubispec.hw.verilog import (GENERATOR, MANIFEST_NAME, PORTS, TOP, VERILOG_NAME, emit, manifest,
                                 ports_of, verilog_text)
from cubispec.model.cubic import Cubic
from cubispec.model.datapath import DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fixedpoint import Format
from cubispec.model.quantize import build_rom, coefficient_formats
from cubispec.sim.toolchain import verilator_bin, verilator_env
from cubispec.model.unit import UnitSpec

CUBICS = {
    "n1": Cubic(1, "exact", 0.0, 0.0, 1.0, 0.0, None, None, 0.0, 0.0),
    "n5": Cubic(5, "interp", 3.992, -4.180, 1.187, 0.56, 0.5, 1 / 18, 0.87, 0.56),
    "n45": Cubic(45, "interp", 364.0, -690.3, 327.3, 0.93, 0.5, 1 / 18, 0.985, 0.93),
    "n1000": Cubic(1000, "interp", 1.796e5, -3.584e5, 178801.0, 0.9971, 0.5, 1 / 18, 0.9993, 0.9971),
}


def scene(names, base=None, frac=12):
    base = base or DatapathConfig()
    cubics = [CUBICS[n] for n in names]
    cfg = base.replace(**coefficient_formats(cubics, frac, base.coef_rounding))
    return cfg, build_rom(cfg, [(n, CUBICS[n]) for n in names])


_DECL_RE = re.compile(r"^\s*(input|output)\s+(?:\[(\d+):(\d+)\]\s*)?(\w+)\s*;", re.MULTILINE)
_REG_RE = re.compile(r"^\s*reg\s+(?:signed\s+)?(?:\[\d+:\d+\]\s*)?(\\\S+|\w+)", re.MULTILINE)


def port_decls(text):
    """``{name: (direction, width)}`` from the port declarations."""
    return {name: (d + "put" if d == "in" else d, int(hi) - int(lo) + 1 if hi else 1)
            for d, hi, lo, name in _DECL_RE.findall(text)}


def lint(path):
    proc = subprocess.run([verilator_bin(), "--lint-only", "-Wall", str(path)], env=verilator_env(),
                          capture_output=True, text=True, cwd=path.parent)
    return proc.returncode, proc.stdout + proc.stderr


def test_emit_writes_both_files(tmp_path):
    cfg, rom = scene(["n45", "n1000"])
    out = tmp_path / "deep" / "rtl"
    data = emit(UnitSpec(cfg, rom, multiplier_stages=1), out)
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST_NAME, VERILOG_NAME]
    assert json.loads((out / MANIFEST_NAME).read_text()) == data
    assert (out / VERILOG_NAME).read_text() == verilog_text(UnitSpec(cfg, rom, 1))
    assert data == manifest(UnitSpec(cfg, rom, 1))
    # No temporary directory left beside it.
    assert [p.name for p in out.parent.iterdir()] == ["rtl"]


def test_verilog_text_is_deterministic():
    cfg, rom = scene(["n45", "n5"])
    assert verilog_text(UnitSpec(cfg, rom, 2)) == verilog_text(UnitSpec(cfg, rom, 2))
    assert verilog_text(UnitSpec(cfg, rom, 2)) != verilog_text(UnitSpec(cfg, rom, 1))


@pytest.mark.parametrize("user_bits", [0, 5])
@pytest.mark.parametrize("names", [["n45"], ["n45", "n1000", "n5"]], ids=["one", "three"])
def test_ports_exactly(names, user_bits):
    cfg, rom = scene(names)
    spec = UnitSpec(cfg, rom, 1, user_bits=user_bits)
    text = verilog_text(spec)
    assert len(re.findall(r"^module\s", text, re.MULTILINE)) == 1
    expected = ["clk", "rst", "i_valid", "i_ready", "i_x"] + (["i_material"] if len(rom) > 1 else []) \
        + (["i_user"] if user_bits else []) + ["o_valid", "o_ready", "o_y"] + (["o_user"] if user_bits else [])
    assert ports_of(text, TOP) == expected
    assert [p for p in PORTS if p in expected] == expected
    widths = {"clk": 1, "rst": 1, "i_valid": 1, "i_ready": 1, "i_x": cfg.x.width, "i_material": 2,
              "i_user": user_bits, "o_valid": 1, "o_ready": 1, "o_y": cfg.out.width, "o_user": user_bits}
    outputs = {"i_ready", "o_valid", "o_y", "o_user"}
    decls = port_decls(text)
    assert decls == {p: ("output" if p in outputs else "input", widths[p]) for p in expected}
    data = manifest(spec)
    assert list(data["ports"]) == expected == data["port_order"]
    assert {p: (v["direction"], v["width"]) for p, v in data["ports"].items()} == decls


@pytest.mark.parametrize("user_bits", [0, 3])
@pytest.mark.parametrize("names", [["n45"], ["n45", "n1000", "n5"]], ids=["one", "three"])
def test_axis_ports(names, user_bits):
    """AXI4-Stream naming: the ports, their widths (whole bytes of tdata) and
    the manifest's tdata layout, fields on byte boundaries."""
    cfg, rom = scene(names)          # x: 16 bits, y: 16 bits
    spec = UnitSpec(cfg, rom, 1, user_bits=user_bits)
    text = verilog_text(spec, name="shade", ports="axis")
    user = ["s_axis_tuser"] if user_bits else []
    expected = ["aclk", "aresetn", "s_axis_tvalid", "s_axis_tready", "s_axis_tdata", *user,
                "m_axis_tvalid", "m_axis_tready", "m_axis_tdata", *(["m_axis_tuser"] if user_bits else [])]
    assert ports_of(text, "shade") == expected
    s_width = 24 if len(rom) > 1 else 16      # x in bytes 0-1, material (2 bits) in byte 2
    widths = {"aclk": 1, "aresetn": 1, "s_axis_tvalid": 1, "s_axis_tready": 1, "s_axis_tdata": s_width,
              "s_axis_tuser": user_bits, "m_axis_tvalid": 1, "m_axis_tready": 1, "m_axis_tdata": 16,
              "m_axis_tuser": user_bits}
    outputs = {"s_axis_tready", "m_axis_tvalid", "m_axis_tdata", "m_axis_tuser"}
    assert port_decls(text) == {p: ("output" if p in outputs else "input", widths[p]) for p in expected}
    data = manifest(spec, name="shade", ports="axis")
    assert data["port_style"] == "axis" and data["top"] == "shade" and data["verilog"] == "shade.v"
    assert list(data["ports"]) == expected
    fields = data["ports"]["s_axis_tdata"]["fields"]
    assert fields["x"] == {"lsb": 0, "width": 16}
    assert fields.get("material") == ({"lsb": 16, "width": 2} if len(rom) > 1 else None)
    assert data["ports"]["m_axis_tdata"]["fields"] == {"y": {"lsb": 0, "width": 16}}


@pytest.mark.parametrize("bad", ["", "1unit", "module", "a-b", "x" * 65, 3, None])
def test_bad_module_name(bad):
    cfg, rom = scene(["n45"])
    with pytest.raises(ConfigError, match="module name must be a Verilog identifier"):
        verilog_text(UnitSpec(cfg, rom, 1), name=bad)


def test_bad_port_style():
    cfg, rom = scene(["n45"])
    with pytest.raises(ConfigError, match="port style must be one of native, axis, not 'avalon'"):
        verilog_text(UnitSpec(cfg, rom, 1), ports="avalon")


def test_manifest_consistent_with_rom_and_config():
    cfg, rom = scene(["n5", "n45", "n1000"], DatapathConfig(out=Format(False, 1, 15)))
    meta = {"n45": {"variant": "interp", "q": 0.5}}
    data = manifest(UnitSpec(cfg, rom, 2), materials_meta=meta)
    assert data["generator"] == GENERATOR and data["top"] == TOP and data["verilog"] == VERILOG_NAME
    st = pipeline(UnitSpec(cfg, rom, 2))
    assert data["latency"] == st.latency == 8
    assert data["multiplier_stages"] == 2 and data["initiation_interval"] == 1
    assert data["datapath"] == json.loads(json.dumps(cfg.describe()))
    assert data["ports"]["i_x"]["format"] == "UQ1.15" and data["ports"]["o_y"]["format"] == "UQ1.15"
    assert data["ports"]["o_y"]["full_scale"] == cfg.full_scale == 1 << 15
    assert data["ports"]["i_material"]["range"] == [0, 2]
    assert len(data["materials"]) == len(rom)
    for index, (entry, codes) in enumerate(zip(data["materials"], rom.materials)):
        assert entry["index"] == index
        for key in ("name", "n", "a", "b", "c", "cutoff", "adjust"):
            assert entry[key] == getattr(codes, key)
    assert data["materials"][1]["meta"] == meta["n45"]
    assert "meta" not in data["materials"][0]
    r = data["rom"]
    assert r["depth"] == 3 and r["in_circuit"] and r["word_width"] == rom.word_width
    assert {k: (v["lsb"], v["width"]) for k, v in r["fields"].items()} == rom.field_slices()
    assert [int(w, 16) for w in r["words"]] == rom.words()
    # The words decode, with the manifest's own field table, to the material codes.
    for word, entry in zip(r["words"], data["materials"]):
        word = int(word, 16)
        for name, f in r["fields"].items():
            code = (word >> f["lsb"]) & ((1 << f["width"]) - 1)
            if f["signed"] and code >> (f["width"] - 1):
                code -= 1 << f["width"]
            assert code == entry[name]
    assert data["cost"] == st.as_dict()
    assert json.loads(json.dumps(data)) == data


def test_manifest_one_material():
    cfg, rom = scene(["n45"])
    data = manifest(UnitSpec(cfg, rom, 0), materials_meta=[{"variant": "interp"}])
    assert "i_material" not in data["ports"]
    assert data["rom"]["in_circuit"] is False and data["rom"]["depth"] == 1
    assert data["latency"] == 2
    assert data["materials"][0]["meta"] == {"variant": "interp"}


def test_materials_meta_checked():
    cfg, rom = scene(["n45", "n5"])
    with pytest.raises(ConfigError, match="not in the ROM"):
        manifest(UnitSpec(cfg, rom, 1), materials_meta={"n7": {}})
    with pytest.raises(ConfigError, match="one entry per material"):
        manifest(UnitSpec(cfg, rom, 1), materials_meta=[{}])
    with pytest.raises(ConfigError, match="not JSON data"):
        manifest(UnitSpec(cfg, rom, 1), materials_meta={"n45": {"x": object()}})
    with pytest.raises(ConfigError, match="not JSON data"):
        manifest(UnitSpec(cfg, rom, 1), materials_meta={"n45": {"x": float("nan")}})


def test_overwrites_its_own_output(tmp_path):
    cfg, rom = scene(["n45", "n5"])
    emit(UnitSpec(cfg, rom, 1), tmp_path / "out")
    data = emit(UnitSpec(cfg, rom, 2), tmp_path / "out")
    assert json.loads((tmp_path / "out" / MANIFEST_NAME).read_text())["latency"] == 8 == data["latency"]
    assert (tmp_path / "out" / VERILOG_NAME).read_text() == verilog_text(UnitSpec(cfg, rom, 2))
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    (tmp_path / "empty").mkdir()
    emit(UnitSpec(cfg, rom), tmp_path / "empty")
    assert sorted(p.name for p in (tmp_path / "empty").iterdir()) == [MANIFEST_NAME, VERILOG_NAME]


def _snapshot(path):
    return {p.relative_to(path): p.read_bytes() if p.is_file() else None for p in path.rglob("*")}


@pytest.mark.parametrize("setup", ["foreign-file", "pair-plus-file", "foreign-json", "only-verilog",
                                   "bad-json"])
def test_refuses_foreign_directory(tmp_path, setup):
    cfg, rom = scene(["n45"])
    out = tmp_path / "out"
    if setup == "foreign-file":
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    elif setup == "pair-plus-file":
        emit(UnitSpec(cfg, rom), out)
        (out / "tb.sv").write_text("module tb; endmodule\n")
    elif setup == "foreign-json":
        out.mkdir()
        (out / VERILOG_NAME).write_text("module specular; endmodule\n")
        (out / MANIFEST_NAME).write_text(json.dumps({"generator": "someone-else"}))
    elif setup == "only-verilog":
        out.mkdir()
        (out / VERILOG_NAME).write_text("module specular; endmodule\n")
    else:
        out.mkdir()
        (out / VERILOG_NAME).write_text("module specular; endmodule\n")
        (out / MANIFEST_NAME).write_text("{not json")
    before = _snapshot(tmp_path)
    with pytest.raises(ConfigError, match="refusing to write"):
        emit(UnitSpec(cfg, rom), out)
    assert _snapshot(tmp_path) == before


def test_refuses_a_file(tmp_path):
    cfg, rom = scene(["n45"])
    (tmp_path / "out").write_text("x")
    with pytest.raises(ConfigError, match="not a directory"):
        emit(UnitSpec(cfg, rom), tmp_path / "out")


def test_bad_arguments_write_nothing(tmp_path):
    cfg, rom = scene(["n45"])
    with pytest.raises(ValueError, match="multiplier_stages"):
        emit(UnitSpec(cfg, rom, multiplier_stages=-1), tmp_path / "out")
    with pytest.raises(ConfigError, match="materials_meta"):
        emit(UnitSpec(cfg, rom), tmp_path / "out", materials_meta=[{}, {}])
    assert list(tmp_path.iterdir()) == []


LINT_CASES = [
    (["n45"], None, 1),
    (["n1"], None, 0),
    (["n45", "n1000"], None, 0),
    (["n45", "n1000"], None, 1),
    (["n45", "n1000", "n5"], None, 2),
    (["n5", "n45"], DatapathConfig(x=Format(False, 2, 10), x2=Step(24), x3=Step(16, "half_even"),
                                   pa=Step(14, "floor"), pb=Step(30), pc=Step(26),
                                   out=Format(False, 0, 12), out_rounding="half_even"), 1),
    (["n5", "n45"], DatapathConfig(out=Format(False, 1, 15), out_rounding="floor"), 2),
    (["n45", "n1000", "n5"], None, 4),
    (["n45"], DatapathConfig(structure="shifted"), 4),
]


@pytest.mark.parametrize("names,base,k", LINT_CASES)
def test_verilator_lint_clean(tmp_path, names, base, k):
    """``verilator --lint-only -Wall specular.v`` passes (the wheel's
    Verilator; a missing Verilator fails the test)."""
    cfg, rom = scene(names, base, frac=10 if base is not None and base.x.int_bits == 2 else 12)
    emit(UnitSpec(cfg, rom, k), tmp_path / "rtl")
    code, output = lint(tmp_path / "rtl" / VERILOG_NAME)
    assert code == 0, output
    assert "%Warning" not in output and "%Error" not in output, output


@pytest.mark.parametrize("names,k", [(["n45", "n1000", "n5"], 1), (["n45"], 0), (["n45", "n5"], 4)])
def test_lint_waivers_hide_only_writer_artefacts(tmp_path, names, k):
    """Without the three waivers, the only warnings are of those three kinds,
    and no unused-signal warning names a register or a port."""
    cfg, rom = scene(names)
    text = verilog_text(UnitSpec(cfg, rom, k))
    bare = re.sub(r"/\* verilator lint_o(?:ff|n) \w+ \*/\n", "", text)
    assert bare != text
    path = tmp_path / VERILOG_NAME
    path.write_text(bare)
    _, output = lint(path)
    warnings = re.findall(r"^%(Warning|Error)-?(\w*): .*?: (.*)$", output, re.MULTILINE)
    kinds = {kind for level, kind, _ in warnings if level == "Warning"}
    assert kinds <= {"WIDTHEXPAND", "PROCASSINIT", "UNUSEDSIGNAL"}, output
    assert not [w for w in warnings if w[0] == "Error" and w[1]], output
    regs = set(_REG_RE.findall(text))
    ports = set(ports_of(text))
    for level, kind, message in warnings:
        if kind == "UNUSEDSIGNAL":
            name = re.search(r"'([^']+)'", message).group(1)
            assert name not in regs and name not in ports, message
    # WIDTHTRUNC (a lost bit) is not waived and does not occur.
    assert "WIDTHTRUNC" not in output


@pytest.mark.parametrize("ports,user_bits,names,k", [("native", 6, ["n45", "n5"], 4), ("axis", 0, ["n45"], 1),
                                                     ("axis", 6, ["n45", "n1000", "n5"], 4)])
def test_verilator_lint_clean_styles(tmp_path, ports, user_bits, names, k):
    """The user-bit and AXI4-Stream variants lint as cleanly as the default."""
    cfg, rom = scene(names)
    emit(UnitSpec(cfg, rom, k, user_bits=user_bits), tmp_path / "rtl", name="shade_unit", ports=ports)
    code, output = lint(tmp_path / "rtl" / "shade_unit.v")
    assert code == 0, output
    assert "%Warning" not in output and "%Error" not in output, output


def test_output_of_an_earlier_version_is_replaced(tmp_path):
    """A directory with the pair an earlier cubispec wrote (manifest version 1,
    no list of files) is its own output: it is replaced, not refused."""
    cfg, rom = scene(["n45"])
    out = tmp_path / "rtl"
    out.mkdir()
    (out / VERILOG_NAME).write_text("module specular; endmodule\n")
    (out / MANIFEST_NAME).write_text(json.dumps({"generator": GENERATOR, "manifest_version": 1,
                                                 "verilog": VERILOG_NAME}))
    data = emit(UnitSpec(cfg, rom, 1), out)
    assert sorted(p.name for p in out.iterdir()) == sorted(data["written"]) == [MANIFEST_NAME, VERILOG_NAME]
