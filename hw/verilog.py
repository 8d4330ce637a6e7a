"""Verilog of the specular unit, and the manifest beside it.

:func:`emit` writes ``NAME.v`` (one module ``NAME``, ``specular`` by
default) and ``NAME.json`` (widths and formats of every port, the latency,
the materials with their codes, the whole datapath configuration and the ROM
layout), so that a user's own testbench needs nothing else. Two port styles
(:data:`PORT_STYLES`):

``native``
    flat ports ``clk rst i_valid i_ready i_x [i_material] [i_user] o_valid
    o_ready o_y [o_user]`` (:data:`PORTS`), synchronous active-high reset;
``axis``
    AXI4-Stream: ``aclk aresetn s_axis_tvalid s_axis_tready s_axis_tdata
    [s_axis_tuser] m_axis_tvalid m_axis_tready m_axis_tdata [m_axis_tuser]``
    (:data:`AXIS_PORTS`), synchronous active-low reset; each ``tdata`` field
    starts on a byte boundary and the widths are whole bytes
    (:func:`tdata_layout`).
"""

import json
import re
from fnmatch import fnmatch
from collections.abc import Mapping, Sequence
from pathlib import Path

from amaranth.back import verilog as amaranth_verilog
from amaranth.hdl import Cat, ClockDomain, Const, Elaboratable, Module, Signal

from ..model.errors import ConfigError
from ..tools.files import replace_dir
from ..tools.versions import versions
from .vendor import sim_models
from .pipeline import UnitPorts, build_unit, material_width, pipeline

__all__ = ["TOP", "VERILOG_NAME", "MANIFEST_NAME", "GENERATOR", "MANIFEST_VERSION", "PORTS", "AXIS_PORTS",
           "PORT_STYLES", "check_name", "check_ports", "file_names", "tdata_layout", "port_table", "verilog_text", "manifest",
           "emit", "ports_of"]

TOP = "specular"
VERILOG_NAME = "specular.v"
MANIFEST_NAME = "specular.json"
GENERATOR = "cubispec"
MANIFEST_VERSION = 2
#: The port styles of the top module.
PORT_STYLES = ("native", "axis")
#: Port order of the ``native`` module header (``i_material`` only with more
#: than one material, ``i_user`` and ``o_user`` only with user bits).
PORTS = ("clk", "rst", "i_valid", "i_ready", "i_x", "i_material", "i_user", "o_valid", "o_ready", "o_y", "o_user")
#: Port order of the ``axis`` module header (``tuser`` only with user bits).
AXIS_PORTS = ("aclk", "aresetn", "s_axis_tvalid", "s_axis_tready", "s_axis_tdata", "s_axis_tuser",
              "m_axis_tvalid", "m_axis_tready", "m_axis_tdata", "m_axis_tuser")

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
# Verilog-2005 and SystemVerilog-2017 keywords a module may not be named.
_KEYWORDS = frozenset("""
    always and assign automatic begin buf bufif0 bufif1 case casex casez cell cmos config deassign default defparam
    design disable edge else end endcase endconfig endfunction endgenerate endmodule endprimitive endspecify
    endtable endtask event for force forever fork function generate genvar highz0 highz1 if ifnone incdir include
    initial inout input instance integer join large liblist library localparam macromodule medium module nand
    negedge nmos nor noshowcancelled not notif0 notif1 or output parameter pmos posedge primitive pull0 pull1
    pulldown pullup pulsestyle_onevent pulsestyle_ondetect rcmos real realtime reg release repeat rnmos rpmos
    rtran rtranif0 rtranif1 scalared showcancelled signed small specify specparam strong0 strong1 supply0 supply1
    table task time tran tranif0 tranif1 tri tri0 tri1 triand trior trireg unsigned use uwire vectored wait wand
    weak0 weak1 while wire wor xnor xor logic bit byte int shortint longint class interface package program
    struct union enum typedef virtual import export string void return break continue alias always_comb
    always_ff always_latch assert assume bind const constraint cover do extends final foreach iff inside modport
    new null priority property sequence static super this type unique var wildcard with""".split())


def check_name(name):
    """``name`` if it can name the top module: a plain Verilog identifier
    (letters, digits, ``_``, not starting with a digit), not a keyword, at
    most 64 characters; a :class:`ConfigError` otherwise."""
    if not isinstance(name, str) or not _IDENT.match(name) or len(name) > 64 or name in _KEYWORDS:
        raise ConfigError(f"the module name must be a Verilog identifier (letters, digits and _, not starting "
                          f"with a digit, at most 64 characters, not a keyword), not {name!r}")
    return name


def check_ports(ports):
    """``ports`` if it is one of :data:`PORT_STYLES`; a :class:`ConfigError` otherwise."""
    if ports not in PORT_STYLES:
        raise ConfigError(f"the port style must be one of {', '.join(PORT_STYLES)}, not {ports!r}")
    return ports


def file_names(name=TOP):
    """``(verilog, manifest)`` file names of the module ``name``."""
    return f"{name}.v", f"{name}.json"


def _bytes(width):
    return -(-width // 8) * 8


def tdata_layout(spec):
    """The ``axis`` style's ``tdata`` layouts of the unit ``spec``:
    ``{"s_axis_tdata": {"width", "fields": {name: {"lsb", "width"}}},
    "m_axis_tdata": ...}``. Input fields: ``x``, then ``material`` (more than
    one material); output: ``y``. Each field starts on a byte boundary, the
    widths are whole bytes, and the padding is ignored on input and zero on
    output. The user bits travel in ``tuser``, not in ``tdata``."""
    def layout(fields):
        out, lsb = {}, 0
        for name, width in fields:
            out[name] = {"lsb": lsb, "width": width}
            lsb += _bytes(width)
        return {"width": lsb, "fields": out}
    inputs = [("x", spec.cfg.x.width)]
    if len(spec.rom) > 1:
        inputs.append(("material", material_width(spec.rom)))
    return {"s_axis_tdata": layout(inputs), "m_axis_tdata": layout([("y", spec.cfg.out.width)])}


class _Top(Elaboratable):
    """The unit with the flat ports of a port style, in one module.

    ``ports``: ``{name: (signal, direction)}`` (``clk`` and ``rst`` of the
    ``native`` style are the ``sync`` domain's, which Amaranth adds itself);
    ``header``: the port names in header order.
    """

    def __init__(self, spec, style):
        self.spec, self.style = spec, style
        self.ports = {}
        if style == "native":
            self.header = ["clk", "rst"]
            self.unit_ports = UnitPorts.signals(spec)
            up = self.unit_ports
            named = {"i_valid": up.i_valid, "i_ready": up.i_ready,
                     "i_x": up.i_x, "i_material": up.i_material, "i_user": up.i_user, "o_valid": up.o_valid,
                     "o_ready": up.o_ready, "o_y": up.o_y, "o_user": up.o_user}
        else:
            self.header = []
            td = tdata_layout(spec)
            user = spec.user_bits
            named = {"aclk": Signal(name="aclk"), "aresetn": Signal(name="aresetn"),
                     "s_axis_tvalid": Signal(name="s_axis_tvalid"), "s_axis_tready": Signal(name="s_axis_tready"),
                     "s_axis_tdata": Signal(td["s_axis_tdata"]["width"], name="s_axis_tdata"),
                     "s_axis_tuser": Signal(user, name="s_axis_tuser") if user else None,
                     "m_axis_tvalid": Signal(name="m_axis_tvalid"), "m_axis_tready": Signal(name="m_axis_tready"),
                     "m_axis_tdata": Signal(td["m_axis_tdata"]["width"], name="m_axis_tdata"),
                     "m_axis_tuser": Signal(user, name="m_axis_tuser") if user else None}
            fields = td["s_axis_tdata"]["fields"]

            def field(name):
                f = fields[name]
                return named["s_axis_tdata"][f["lsb"]:f["lsb"] + f["width"]]
            self.unit_ports = UnitPorts(
                i_valid=named["s_axis_tvalid"], i_ready=named["s_axis_tready"], i_x=field("x"),
                i_material=field("material") if "material" in fields else None, i_user=named["s_axis_tuser"],
                o_valid=named["m_axis_tvalid"], o_ready=named["m_axis_tready"],
                o_y=Signal(spec.cfg.out.width, name="y"), o_user=named["m_axis_tuser"])
            self.named = named
        for name, sig in named.items():
            if sig is not None:
                self.ports[name] = (sig, None)   # Amaranth infers the direction from the drivers
                self.header.append(name)

    def elaborate(self, platform):
        m = Module()
        if self.style == "axis":
            named = self.named
            m.domains.sync = domain = ClockDomain("sync")
            m.d.comb += [domain.clk.eq(named["aclk"]), domain.rst.eq(~named["aresetn"])]
            y = self.unit_ports.o_y
            pad = len(named["m_axis_tdata"]) - len(y)
            m.d.comb += named["m_axis_tdata"].eq(Cat(y, Const(0, pad)) if pad else y)
        build_unit(m, self.spec, self.unit_ports, primitive=True)
        return m

# Verilator -Wall flags three things in every Amaranth-written module. Each is
# an artefact of the writer, not of the circuit, and is waived here (and only
# these; the tests check that no other warning appears and that the third never
# names a register or a port):
_WAIVERS = (
    ("WIDTHEXPAND",
     "Amaranth's RTLIL writer trims the sign or zero extension of operands and constants "
     "(back/rtlil.py, shorten_operand) and Yosys' write_verilog relies on Verilog's "
     "context-determined extension, with $signed() where the cell is signed. The extension is "
     "the cell's defined meaning, not a lost bit; truncations (WIDTHTRUNC) stay enabled."),
    ("PROCASSINIT",
     "Amaranth gives every flip-flop an initial value equal to its reset value "
     "(reg x = 0; then always @(posedge clk)). It is the FPGA power-up state; ASIC flows ignore "
     "it; the valid bits are cleared by rst either way."),
    ("UNUSEDSIGNAL",
     "On internal wires only: the bits a rounding step drops (below the rounding position, and "
     "above a format the configuration proves large enough), and alias wires that Amaranth "
     "declares for slices and memory-port signals. Every register and every port is fully used."),
)


def _wrap_lines(text, width=76, prefix="//   "):
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width - len(prefix):
            lines.append(prefix + line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    if line:
        lines.append(prefix + line)
    return lines


def _version():
    return versions(("cubispec",))["cubispec"]


def _header(spec, st, name, style):
    cfg, rom = spec.cfg, spec.rom
    verilog_name, manifest_name = file_names(name)
    sel = "i_material" if style == "native" else "the material field of s_axis_tdata"
    mats = (f"{len(rom)} materials, selected by {sel}" if st.has_rom
            else f"1 material ({rom.codes(0).name!r}), coefficients are constants")
    pruned = f"; pruned: {', '.join(st.pruned)}" if st.pruned else ""
    user = f"; {spec.user_bits} user bits ride beside each value" if spec.user_bits else ""
    ports = (f"i_x {cfg.x!r}, o_y {cfg.out!r}" if style == "native" else
             f"x {cfg.x!r} and y {cfg.out!r} in AXI4-Stream tdata (layout in {manifest_name})")
    reset = ("synchronous active-high reset" if style == "native" else
             "AXI4-Stream ports, synchronous active-low reset aresetn")
    form = f"{cfg.plugin.formula}, 0 below the cutoff,\n// {cfg.plugin.title}"
    lines = [
        f"// {verilog_name}: generated by {GENERATOR} {_version()}. Do not edit; regenerate.",
        f"// Top module `{name}`: {form}; {ports}; {mats}{pruned}{user}.",
        f"// Latency {st.latency} cycles, one result per cycle; valid/ready with a pipeline-wide",
        f"// clock enable; {reset}. The manifest {manifest_name} holds the rest.",
        "//",
        "// Lint waivers for Verilator -Wall (artefacts of Amaranth's Verilog writer; see cubispec hw/verilog.py):",
    ]
    for rule, why in _WAIVERS:
        lines.append(f"//  {rule}:")
        lines.extend(_wrap_lines(why))
    lines.extend(f"/* verilator lint_off {rule} */" for rule, _ in _WAIVERS)
    return "\n".join(lines) + "\n"


def _footer():
    return "".join(f"/* verilator lint_on {rule} */\n" for rule, _ in _WAIVERS)


_MODULE_RE = re.compile(r"^module\s+(\w+)\s*\(([^)]*)\)\s*;", re.MULTILINE)


def ports_of(text, top=TOP):
    """The port names of module ``top`` in Verilog ``text``, in header order."""
    for m in _MODULE_RE.finditer(text):
        if m.group(1) == top:
            return [p.strip() for p in m.group(2).split(",") if p.strip()]
    raise ConfigError(f"no module {top!r} in the Verilog text")


def _text(spec, st, name, style):
    top = _Top(spec, style)
    expected = top.header
    documented = PORTS if style == "native" else AXIS_PORTS
    if expected != [p for p in documented if p in expected]:
        raise AssertionError(f"ports {expected} are not in the documented order {documented}")
    body = amaranth_verilog.convert(top, name=name, emit_src=False, ports=top.ports)
    found = ports_of(body, name)
    if sorted(found) != sorted(expected) or len(_MODULE_RE.findall(body)) != 1:
        raise AssertionError(f"Amaranth wrote ports {found}, expected {expected}, in one module")
    # Put the header's port list in the documented order (ports are declared by
    # name in the body, so only this list changes).
    m = next(m for m in _MODULE_RE.finditer(body) if m.group(1) == name)
    body = body[:m.start()] + f"module {name}({', '.join(expected)});" + body[m.end():]
    return _header(spec, st, name, style) + body + _footer()


def verilog_text(spec, name=TOP, ports="native"):
    """The text of ``NAME.v`` for the unit ``spec``.

    Parameters
    ----------
    spec : UnitSpec
        The unit, whole (:class:`~cubispec.model.unit.UnitSpec`; see
        :class:`~cubispec.hw.unit.SpecularUnit`).
    name : str
        The module's name (:func:`check_name`). The unit is one module, so
        two units of different names build side by side.
    ports : str
        The port style, ``"native"`` or ``"axis"`` (:data:`PORT_STYLES`).

    Returns
    -------
    str
    """
    return _text(spec, pipeline(spec), check_name(name), check_ports(ports))


def _native_ports(spec, st):
    cfg, rom = spec.cfg, spec.rom
    ports = {
        "clk": {"direction": "input", "width": 1, "role": "clock, rising edge"},
        "rst": {"direction": "input", "width": 1,
                "role": "synchronous reset, active high: clears every valid bit; i_ready and "
                        "o_valid are low while it is high"},
        "i_valid": {"direction": "input", "width": 1, "role": "i_x (and i_material) hold an input"},
        "i_ready": {"direction": "output", "width": 1,
                    "role": "the input is taken at this rising edge when i_valid is high; "
                            "= (~o_valid | o_ready) & ~rst"},
        "i_x": {"direction": "input", "width": cfg.x.width, "format": repr(cfg.x), "signed": False,
                "one": cfg.x_sat.one, "role": "x = cos(gamma); codes above one saturate to one"},
    }
    if st.has_rom:
        ports["i_material"] = {"direction": "input", "width": material_width(rom), "signed": False,
                               "range": [0, len(rom) - 1],
                               "role": "ROM index of the material (index field of 'materials'); "
                                       "values above the range are undefined"}
    if spec.user_bits:
        ports["i_user"] = {"direction": "input", "width": spec.user_bits,
                           "role": "sideband bits: come out on o_user with this input's result"}
    ports.update({
        "o_valid": {"direction": "output", "width": 1, "role": "o_y holds a result"},
        "o_ready": {"direction": "input", "width": 1,
                    "role": "the result is taken at this rising edge when o_valid is high; "
                            "low stalls the whole pipeline"},
        "o_y": {"direction": "output", "width": cfg.out.width, "format": repr(cfg.out), "signed": False,
                "full_scale": cfg.full_scale, "role": "the specular term; 0 after reset"},
    })
    if spec.user_bits:
        ports["o_user"] = {"direction": "output", "width": spec.user_bits,
                           "role": "the i_user bits of the input whose result o_y holds"}
    return ports


def _axis_ports(spec, st):
    cfg, td = spec.cfg, tdata_layout(spec)
    ports = {
        "aclk": {"direction": "input", "width": 1, "role": "clock, rising edge"},
        "aresetn": {"direction": "input", "width": 1,
                    "role": "synchronous reset, active low: clears every valid bit; s_axis_tready and "
                            "m_axis_tvalid are low while it is low"},
        "s_axis_tvalid": {"direction": "input", "width": 1, "role": "s_axis_tdata holds an input"},
        "s_axis_tready": {"direction": "output", "width": 1,
                          "role": "= (~m_axis_tvalid | m_axis_tready) & aresetn"},
        "s_axis_tdata": {"direction": "input", "width": td["s_axis_tdata"]["width"],
                         "fields": td["s_axis_tdata"]["fields"],
                         "role": (f"x ({cfg.x!r}; codes above {cfg.x_sat.one} saturate to it)"
                                  + (f", material (ROM index, 0 .. {len(spec.rom) - 1})" if st.has_rom else "")
                                  + ", each from a byte boundary; padding ignored")},
    }
    if spec.user_bits:
        ports["s_axis_tuser"] = {"direction": "input", "width": spec.user_bits,
                                 "role": "sideband bits: come out on m_axis_tuser with this input's result"}
    ports.update({
        "m_axis_tvalid": {"direction": "output", "width": 1, "role": "m_axis_tdata holds a result"},
        "m_axis_tready": {"direction": "input", "width": 1,
                          "role": "the result is taken when m_axis_tvalid is high; low stalls the pipeline"},
        "m_axis_tdata": {"direction": "output", "width": td["m_axis_tdata"]["width"],
                         "fields": td["m_axis_tdata"]["fields"],
                         "role": f"y ({cfg.out!r}, full scale {cfg.full_scale}); padding zero"},
    })
    if spec.user_bits:
        ports["m_axis_tuser"] = {"direction": "output", "width": spec.user_bits,
                                 "role": "the s_axis_tuser bits of the input whose result m_axis_tdata holds"}
    return ports


def port_table(spec, ports="native", st=None):
    """``{port: {direction, width, role, ...}}`` of the unit ``spec`` in the
    port style ``ports``, in header order: the manifest's ``ports`` (``st``:
    the unit's :class:`~cubispec.hw.pipeline.Pipeline`, when the caller has it)."""
    st = pipeline(spec) if st is None else st
    return (_native_ports if check_ports(ports) == "native" else _axis_ports)(spec, st)


def _materials(rom, materials_meta):
    if materials_meta is None:
        metas = [None] * len(rom)
    elif isinstance(materials_meta, Mapping):
        unknown = set(materials_meta) - {m.name for m in rom.materials}
        if unknown:
            raise ConfigError(f"materials_meta names materials not in the ROM: {sorted(unknown)!r}")
        metas = [materials_meta.get(m.name) for m in rom.materials]
    elif isinstance(materials_meta, Sequence) and not isinstance(materials_meta, str):
        if len(materials_meta) != len(rom):
            raise ConfigError(f"materials_meta must have one entry per material ({len(rom)}), "
                              f"not {len(materials_meta)}")
        metas = list(materials_meta)
    else:
        raise ConfigError(f"materials_meta must be None, a sequence or a mapping by name, "
                          f"not {materials_meta!r}")
    out = []
    for index, (m, meta) in enumerate(zip(rom.materials, metas)):
        entry = {"name": m.name, "n": m.n, "index": index, "a": m.a, "b": m.b, "c": m.c,
                 "cutoff": m.cutoff, "adjust": m.adjust}
        # The structure's own ROM fields (shifted: shift; exact: square).
        entry.update({f: rom.field_value(m, f) for f in rom.field_widths() if f not in entry})
        if meta is not None:
            if not isinstance(meta, Mapping):
                raise ConfigError(f"materials_meta entry for {m.name!r} must be a mapping, not {meta!r}")
            try:
                json.dumps(dict(meta), allow_nan=False)
            except (TypeError, ValueError) as e:
                raise ConfigError(f"materials_meta entry for {m.name!r} is not JSON data: {e}") from None
            entry["meta"] = dict(meta)
        out.append(entry)
    return out


def _manifest(spec, st, name, style, materials_meta=None):
    cfg, rom = spec.cfg, spec.rom
    fields = {}
    signs = rom.field_signs()
    for fname, (lsb, width) in rom.field_slices().items():
        fields[fname] = {"lsb": lsb, "width": width, "signed": signs[fname]}
    digits = (rom.word_width + 3) // 4
    stored_slices, stored_words = rom.pack(st.rom_fields)
    stored_width = sum(w for _, w in stored_slices.values())
    ports = port_table(spec, style, st)
    verilog_name, _ = file_names(name)
    return {
        "generator": GENERATOR,
        "generator_version": _version(),
        "tools": versions(),
        "manifest_version": MANIFEST_VERSION,
        "top": name,
        "verilog": verilog_name,
        "written": sorted([*file_names(name), *sim_models(spec)]),
        "port_style": style,
        "ports": ports,
        "port_order": list(ports),
        "latency": st.latency,
        "initiation_interval": 1,
        "multiplier_stages": st.multiplier_stages,
        "schedule": spec.schedule,
        "prune": spec.prune,
        "user_bits": spec.user_bits,
        "dsp": spec.dsp,
        "simulation_models": list(sim_models(spec)),
        "structure": st.structure,
        "pruned": list(st.pruned),
        "handshake": ("valid/ready; a transfer happens at a rising edge where valid and ready are "
                      "both high; ce = ~o_valid | o_ready enables every register, so a stalled "
                      "output holds every stage; i_ready = ce & ~rst"),
        "materials": _materials(rom, materials_meta),
        "datapath": cfg.describe(),
        "rom": {
            "depth": len(rom),
            "in_circuit": st.has_rom,
            "word_width": rom.word_width,
            "fields": fields,
            "words": [f"0x{w:0{digits}x}" for w in rom.words()],
            "read": ("synchronous, enable ce, address i_material, in parallel with the input "
                     "register" if st.has_rom else "none: one material, the word is constant"),
            "stored": {
                "fields": {name: {"lsb": lsb, "width": width, "signed": signs[name]}
                           for name, (lsb, width) in stored_slices.items()},
                "word_width": stored_width,
                "words": [f"0x{w:0{(stored_width + 3) // 4}x}" for w in stored_words] if st.rom_fields else [],
                "note": ("the words the circuit's memory holds: the fields above that differ between "
                         "materials (the others are constants in the circuit, or pruned)"),
            },
        },
        "cost": st.as_dict(),
    }


def manifest(spec, materials_meta=None, name=TOP, ports="native"):
    """The manifest dictionary that :func:`emit` writes as ``NAME.json``
    for the unit ``spec`` (a :class:`~cubispec.model.unit.UnitSpec`)."""
    return _manifest(spec, pipeline(spec), check_name(name), check_ports(ports), materials_meta)


#: What running the written testbench leaves in the directory (the README's
#: commands): an output directory may hold these besides the written files;
#: they go with the previous output.
SIMULATOR_PRODUCTS = ("tb", "obj_dir", "*.vcd")


def _is_previous_output(path):
    """Whether ``path`` is a directory that holds the files a previous
    :func:`emit` wrote (its manifest's ``written``), and besides them only
    :data:`SIMULATOR_PRODUCTS`."""
    names = {p.name for p in path.iterdir()}
    for m in path.glob("*.json"):
        try:
            data = json.loads(m.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not (isinstance(data, dict) and data.get("generator") == GENERATOR):
            continue
        # Manifests before version 2 list no files: they came with their Verilog only.
        written = data.get("written", [m.name, str(data.get("verilog"))])
        if not isinstance(written, list):
            continue
        rest = names - set(written)
        if set(written) <= names and all(any(fnmatch(n, g) for g in SIMULATOR_PRODUCTS) for n in rest):
            return True
    return False


def emit(spec, out_dir, materials_meta=None, name=TOP, ports="native", extra=None):
    """Write ``out_dir/NAME.v`` and ``out_dir/NAME.json`` (and ``extra``).

    Every file is written into a fresh directory beside ``out_dir`` and then
    moved into place by renaming directories, so ``out_dir`` always holds
    either the previous set, none, or the new set, never part of one.

    Parameters
    ----------
    spec : UnitSpec
        The unit, whole (:class:`~cubispec.model.unit.UnitSpec`); the
        manifest records its ``multiplier_stages``, ``prune``, ``user_bits``
        and what was pruned.
    out_dir : str or os.PathLike
        Created if missing. An existing directory must be empty or hold only
        the files of a previous :func:`emit` (and what running its testbench
        left, :data:`SIMULATOR_PRODUCTS`, which is replaced with it).
    materials_meta : None, sequence or mapping
        Extra JSON data per material (for example its fit), one mapping per
        ROM entry or a mapping by material name; stored under ``"meta"``.
    name : str
        The module's name and the files' stem (:func:`check_name`).
    ports : str
        The port style (:data:`PORT_STYLES`).
    extra : mapping of str to str, optional
        More files to write beside them (a testbench, its vectors, the
        scene): ``{file name: text}``.

    Returns
    -------
    dict
        The manifest, as written (``"written"`` lists every file).

    Raises
    ------
    ConfigError
        For a bad argument, or an ``out_dir`` that is a file or a non-empty
        directory not written by cubispec (nothing is written then).
    """
    name, ports = check_name(name), check_ports(ports)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"output directory {str(out_dir)!r} exists and is not a directory")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not _is_previous_output(out_dir):
        raise ConfigError(f"output directory {str(out_dir)!r} is not empty and does not hold only the "
                          f"files of a previous {GENERATOR} verilog; refusing to write into it")
    verilog_name, manifest_name = file_names(name)
    files = dict(extra or {})
    clash = {verilog_name, manifest_name, *sim_models(spec)} & set(files)
    if clash:
        raise ConfigError(f"extra files must not be named like the unit's own, not {sorted(clash)!r}")
    st = pipeline(spec)
    data = _manifest(spec, st, name, ports, materials_meta)
    data["written"] = sorted([*data["written"], *files])
    files[verilog_name] = _text(spec, st, name, ports)
    files.update(sim_models(spec))
    files[manifest_name] = json.dumps(data, indent=2, allow_nan=False) + "\n"
    replace_dir(out_dir, files)
    return data
