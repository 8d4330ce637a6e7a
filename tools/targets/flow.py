"""Synthesis, placement and timing of a Verilog design on an FPGA target (YoWASP Yosys and nextpnr).

One :func:`synthesize` call puts a module in a timing wrapper (every input driven from flip-flops,
every output captured in flip-flops), runs the target's Yosys synthesis and its nextpnr over
placement seeds, and reports resources (:func:`~cubispec.tools.targets.base.resource_record`),
Fmax (median and spread over the seeds) and the critical path, each statement traced back to its
Verilog. On a target that is not timed (:attr:`~cubispec.tools.targets.base.Target.timed` ``False``),
:func:`synthesize` stops after Yosys: the result has resources and no Fmax, and says
:data:`~cubispec.tools.targets.base.ESTIMATE`. What differs between families is the :class:`~cubispec.tools.targets.base.Target`'s
(``tools/targets/<family>.py``); this module is the same for all. Results are cached under a key of
the Verilog, the tools' commands, options and constraints, and the tool versions (:mod:`cubispec.tools.files`).

``target`` is a target string ``"<family>-<device>"`` (:func:`~cubispec.tools.targets.parse_target`;
``None``: the default target); ``cache_dir=None`` is the default cache (:func:`default_cache_dir`);
``progress`` is called with one-line messages, ``None`` for none.
"""

import hashlib
import json
import math
import os
import re
import statistics
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from cubispec.model.errors import ConfigError
from cubispec.tools.files import cache_root, content_key, write_atomic
from cubispec.tools.output import quiet
from cubispec.tools.yowasp import YOSYS, ToolError, run_tool, tool_versions

from . import default_target, parse_target
from .base import ESTIMATE, RESOURCE_KEYS

__all__ = ["SynthError", "DeviceMisfit", "SynthResult", "synthesize", "unit_resources", "synthesize_baseline",
           "synthesize_vendor_baseline", "wrapper_verilog", "bare_multiplier_verilog", "parse_ports",
           "target_tools", "check_options", "unit_netlist", "default_cache_dir", "resources_text", "path_text", "TARGET_MHZ"]


#: Bumped whenever the flow (wrapper, parsing, what a result holds) changes:
#: part of every cache key. The tools' commands key their runs themselves.
FLOW_VERSION = 4


#: nextpnr's timing target when measuring Fmax: above anything the device
#: reaches, so that the timing-driven placer never stops at "good enough".
TARGET_MHZ = 250.0


WRAPPER = "cubispec_synth_top"


BARE = "cubispec_bare_mult"


BARE_DSP = "cubispec_bare_mult_dspreg"


FOLD = 4          # output bits XOR-ed onto one pin (one LUT4)


#: A synthesis or place-and-route tool failed or is missing; the message ends
#: with its last lines (the YoWASP runner's error, :class:`cubispec.tools.yowasp.ToolError`).
SynthError = ToolError


class DeviceMisfit(ConfigError):
    """A synthesised design that needs more of a resource than the device
    has (the user's choice of unit and device: exit 2). ``misfit`` is what
    it needs against what the device has, without the design's label."""

    def __init__(self, label, misfit):
        super().__init__(f"{label}: {misfit}")
        self.misfit = misfit


def target_tools(fpga):
    """``{tool: "distribution version"}`` of the tools the flow runs for the
    :class:`~cubispec.tools.targets.base.Target` ``fpga``: Yosys and its
    place-and-route tool."""
    return tool_versions((YOSYS,) if fpga.pnr is None else (YOSYS, fpga.pnr))


# -- ports and wrapper -------------------------------------------------------
_DECL = re.compile(r"(input|output)\b(?:\s+(?:wire|reg|logic))?(?:\s+signed)?\s*"
                   r"(?:\[\s*(\d+)\s*:\s*(\d+)\s*\])?\s*([A-Za-z_][\w$]*)")


def parse_ports(verilog_text, top):
    """The ports of module ``top`` in ``verilog_text``: a list of
    ``(direction, name, width)`` in declaration order.

    Handles one name per declaration (``input [15:0] i_x;``, or
    ``input wire signed [17:0] a,`` in an ANSI header), as Yosys, Amaranth
    and :func:`bare_multiplier_verilog` write them.
    """
    m = re.search(rf"^\s*module\s+\\?{re.escape(top)}\b(.*?)^\s*endmodule", verilog_text, re.S | re.M)
    if m is None:
        raise ConfigError(f"the Verilog has no module {top!r}")
    body = re.sub(r"\(\*.*?\*\)", " ", m.group(1), flags=re.S)   # attributes
    body = re.sub(r"//[^\n]*", " ", body)
    ports, seen = [], set()
    for chunk in re.split(r"[;,()]", body):
        d = _DECL.fullmatch(chunk.strip())
        if d is None or d.group(4) in seen:
            continue
        msb, lsb = d.group(2), d.group(3)
        width = abs(int(msb) - int(lsb)) + 1 if msb is not None else 1
        ports.append((d.group(1), d.group(4), width))
        seen.add(d.group(4))
    if not ports:
        raise ConfigError(f"module {top!r} has no input or output declarations")
    return ports


def wrapper_verilog(top, ports, clock="clk", name=WRAPPER, fold=FOLD):
    """Verilog of a wrapper that times every path of module ``top``.

    Parameters
    ----------
    top : str
        The module to wrap.
    ports : list of (direction, name, width)
        Its ports (:func:`parse_ports`); ``clock`` is connected to the clock,
        every other input to a bit range of a shift register fed from pin
        ``din``, every output to a capture register.
    clock : str
        The clock port of ``top``.
    name : str
        The wrapper's module name. Its ports: ``clk``, ``din``, ``dout``.
    fold : int
        Captured output bits XOR-ed onto each ``dout`` pin, through one more
        register rank.

    Returns
    -------
    (str, dict)
        The Verilog, and facts about it: ``in_bits``, ``out_bits``, ``pins``
        and ``ff`` (the wrapper's own flip-flops).
    """
    ins = [(n, w) for d, n, w in ports if d == "input" and n != clock]
    outs = [(n, w) for d, n, w in ports if d == "output"]
    if not any(n == clock for d, n, _ in ports if d == "input"):
        raise ConfigError(f"module {top!r} has no clock input {clock!r}")
    if not outs:
        raise ConfigError(f"module {top!r} has no outputs")
    n_in = max(1, sum(w for _, w in ins))
    n_out = sum(w for _, w in outs)
    pins = math.ceil(n_out / fold)
    lines = [
        f"// Timing wrapper around {top}: inputs from a shift register, outputs",
        "// captured in registers and XOR-folded onto a few registered pins.",
        f"module {name}(input wire clk, input wire din, output reg [{pins - 1}:0] dout);",
        f"  reg [{n_in - 1}:0] sr;",
        f"  always @(posedge clk) sr <= {{sr[{n_in - 2}:0], din}};" if n_in > 1
        else "  always @(posedge clk) sr <= din;",
    ]
    conns, lsb = [f".{clock}(clk)"], 0
    for n, w in ins:
        conns.append(f".{n}(sr[{lsb + w - 1}:{lsb}])")
        lsb += w
    cat = []
    for n, w in outs:
        lines.append(f"  wire [{w - 1}:0] w_{n};")
        conns.append(f".{n}(w_{n})")
        cat.append(f"w_{n}")
    lines += [
        f"  {top} u ({', '.join(conns)});",
        f"  reg [{n_out - 1}:0] cap;",
        f"  always @(posedge clk) cap <= {{{', '.join(reversed(cat))}}};",
    ]
    for j in range(pins):
        hi = min(n_out, (j + 1) * fold) - 1
        lines.append(f"  always @(posedge clk) dout[{j}] <= ^cap[{hi}:{j * fold}];")
    lines.append("endmodule")
    return "\n".join(lines) + "\n", {"in_bits": n_in, "out_bits": n_out, "pins": pins,
                                     "ff": n_in + n_out + pins}


def bare_multiplier_verilog(width=18, name=BARE):
    """A bare registered ``width`` x ``width`` signed multiplier: registered
    operands, the product registered, all in fabric flip-flops."""
    w = width
    return (f"// The baseline: one signed {w}x{w} multiply per clock, registers in and out.\n"
            f"module {name}(input wire clk, input wire signed [{w - 1}:0] a, input wire signed [{w - 1}:0] b,\n"
            f"    output reg signed [{2 * w - 1}:0] p);\n"
            f"  reg signed [{w - 1}:0] a_r, b_r;\n"
            f"  always @(posedge clk) begin a_r <= a; b_r <= b; p <= a_r * b_r; end\n"
            f"endmodule\n")


# -- the cache ---------------------------------------------------------------
def default_cache_dir():
    """``synth/`` under the one cache root (:func:`cubispec.tools.files.cache_root`)."""
    return cache_root() / "synth"


def _cache_get(cache_dir, kind, key):
    p = Path(cache_dir) / f"{kind}-{key}.json"
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def _cache_put(cache_dir, kind, key, value):
    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    write_atomic(Path(cache_dir) / f"{kind}-{key}.json", json.dumps(value))


# -- parsing -----------------------------------------------------------------
def _cells_by_type(path, top):
    """Yosys' ``stat -json`` cell counts of module ``top``."""
    d = json.loads(Path(path).read_text())
    mods = d.get("modules", {})
    if len(mods) > 1 and "design" in d:
        # A netlist kept hierarchical (a family synthesised with -noflatten):
        # the design's count takes in the submodules' cells; the submodule
        # instances themselves are no cells of the device.
        names = {m.lstrip("\\") for m in mods}
        return {t: n for t, n in d["design"].get("num_cells_by_type", {}).items() if t.lstrip("\\") not in names}
    mod = mods.get("\\" + top) or mods.get(top) or d.get("design")
    return mod.get("num_cells_by_type", {})


def _clock_fmax(report):
    fmax = report.get("fmax", {})
    if not fmax:
        return None, None
    name = max(fmax, key=lambda k: "clk" in k)  # the one clock; prefer a name with 'clk'
    return name, float(fmax[name]["achieved"])


def _rtl_sources(step):
    """The RTL locations (not Yosys' own techmap files) a net came from."""
    return [s for s in step.get("sources", []) if not s.startswith("/share/")]


def _rtl_text(sources, files):
    """The Verilog statements (``files``: name -> list of lines) the sources point at."""
    out = []
    for src in sources:
        m = re.match(r"(?:.*/)?([\w.]+):(\d+)", src)
        if m and m.group(1) in files:
            lines = files[m.group(1)]
            n = int(m.group(2))
            if 1 <= n <= len(lines):
                text = " ".join(lines[n - 1].split())
                text = text[:77] + "..." if len(text) > 80 else text
                if text not in out and not text.startswith(("reg ", "wire ", "input ", "output ")):
                    out.append(text)
    return out


def summarise_path(path, fpga, files=None):
    """A critical path of nextpnr's report on the target ``fpga``, as a compact dictionary.

    ``segments`` are the path's logic elements in order, a carry chain
    counted as one segment: ``kind`` (``FF`` or the family's cell,
    :meth:`~cubispec.tools.targets.base.Target.cell_kind`), ``cells``,
    ``logic_ns``, ``route_ns`` (the routing into it), ``cell`` (the first
    cell's name) and ``sources`` (RTL lines of its nets).
    """
    carry, dsp = fpga.labels["carry"], fpga.labels["dsp"]
    steps = path.get("path", [])
    segments, route, sources = [], 0.0, []
    for s in steps:
        if s["type"] == "routing":
            route += s["delay"]
            sources += _rtl_sources(s)
            continue
        kind = fpga.cell_kind(s)
        last = segments[-1] if segments else None
        if (last is not None and kind == last["kind"] and kind == carry and route == 0.0):
            last["cells"] += 1
            last["logic_ns"] += s["delay"]
            last["sources"] += [x for x in sources if x not in last["sources"]]
        elif kind == "FF" and s["type"] == "setup" and last is not None:
            segments.append({"kind": "FF", "cells": 1, "logic_ns": s["delay"], "route_ns": route,
                             "cell": s["to"]["cell"], "sources": list(dict.fromkeys(sources))})
        else:
            segments.append({"kind": kind, "cells": 1, "logic_ns": s["delay"], "route_ns": route,
                             "cell": s["from"]["cell"], "sources": list(dict.fromkeys(sources))})
        route, sources = 0.0, []
    if steps and steps[-1]["type"] != "setup":   # a path that ends without a setup step
        segments.append({"kind": "FF", "cells": 1, "logic_ns": 0.0, "route_ns": route,
                         "cell": steps[-1]["to"]["cell"], "sources": list(dict.fromkeys(sources))})
    for seg in segments:
        seg["logic_ns"] = round(seg["logic_ns"], 3)
        seg["route_ns"] = round(seg["route_ns"], 3)
    logic = sum(seg["logic_ns"] for seg in segments)
    routing = sum(seg["route_ns"] for seg in segments)
    cp = {"start": steps[0]["from"]["cell"] if steps else "",
          "end": steps[-1]["to"]["cell"] if steps else "",
          "delay_ns": round(logic + routing, 3), "logic_ns": round(logic, 3), "routing_ns": round(routing, 3),
          "dsp_steps": sum(1 for g in segments if g["kind"] == dsp),
          "carry_cells": sum(g["cells"] for g in segments if g["kind"] == carry),
          "lut_levels": sum(1 for g in segments if g["kind"] in fpga.lut_kinds),
          "segments": segments}
    return _attach_rtl(cp, files)


def _attach_rtl(cp, files):
    """Give each segment of a path summary ``rtl``: the Verilog statements of its sources."""
    if cp:
        for seg in cp["segments"]:
            seg["rtl"] = _rtl_text(seg["sources"], files or {})
    return cp


def _critical_path(report, clock_name, fpga, files=None):
    for p in report.get("critical_paths", []):
        if clock_name and clock_name in p.get("from", "") and clock_name in p.get("to", ""):
            return summarise_path(p, fpga, files)
    paths = report.get("critical_paths", [])
    return summarise_path(paths[0], fpga, files) if paths else None


# -- the flow ----------------------------------------------------------------
@dataclass
class SynthResult:
    """What :func:`synthesize` measured. :meth:`as_dict` has stable keys."""

    top: str
    device: str
    package: str
    seeds: tuple
    target_mhz: float
    clock_mhz: float | None
    resources: dict            # the unit alone: the normalised record, its native counts under "native"
    wrapped: dict              # unit + wrapper as placed: the same record + wrapper_ff
    fmax_by_seed: dict         # seed -> MHz
    critical_path: dict | None  # of the median seed
    latency_cycles: int | None
    tools: dict
    cached: bool = False
    seconds: float = 0.0
    utilization: dict = field(default_factory=dict)  # nextpnr's, of the median seed
    target: str = field(default_factory=lambda: default_target().name())   # "<family>-<device>"
    timed: bool = True         # False: synthesis alone (ESTIMATE), fmax_by_seed empty, every Fmax None

    @property
    def fpga(self):
        """The :class:`~cubispec.tools.targets.base.Target` it was measured on."""
        return parse_target(self.target)[0]

    @property
    def fmax_mhz(self):
        """Median Fmax over the seeds, MHz (``None``: not timed)."""
        return statistics.median(self.fmax_by_seed.values()) if self.fmax_by_seed else None

    @property
    def fmax_min(self):
        return min(self.fmax_by_seed.values(), default=None)

    @property
    def fmax_max(self):
        return max(self.fmax_by_seed.values(), default=None)

    @property
    def estimate(self):
        """:data:`~cubispec.tools.targets.base.ESTIMATE` when not timed, else ``None``."""
        return None if self.timed else ESTIMATE

    @property
    def period_ns(self):
        return None if self.fmax_mhz is None else 1000.0 / self.fmax_mhz

    @property
    def latency_ns(self):
        """Latency in ns at the median Fmax (``None`` without a latency)."""
        return None if self.latency_cycles is None or not self.timed else self.latency_cycles * self.period_ns

    @property
    def throughput(self):
        """Results per second at the median Fmax (one per clock, II = 1)."""
        return None if self.fmax_mhz is None else self.fmax_mhz * 1e6

    @property
    def clock_met(self):
        """Whether the median Fmax reaches ``clock_mhz`` (``None`` without one)."""
        return None if self.clock_mhz is None or not self.timed else self.fmax_mhz >= self.clock_mhz

    def as_dict(self):
        return {
            "top": self.top, "target": self.target, "device": self.device, "package": self.package,
            "seeds": list(self.seeds), "target_mhz": self.target_mhz, "clock_mhz": self.clock_mhz,
            "resources": self.resources, "wrapped": self.wrapped,
            "timed": self.timed, "estimate": self.estimate,
            "fmax_mhz": None if not self.timed else {
                "median": self.fmax_mhz, "min": self.fmax_min, "max": self.fmax_max,
                "by_seed": {str(s): f for s, f in self.fmax_by_seed.items()}},
            "latency_cycles": self.latency_cycles, "latency_ns": self.latency_ns,
            "throughput_per_s": self.throughput, "clock_met": self.clock_met,
            "critical_path": self.critical_path, "tools": self.tools, "cached": self.cached,
            "seconds": self.seconds, "utilization": self.utilization,
        }


def check_options(target=None, device=None, package=None, seeds=(1,), clock_mhz=None, target_mhz=TARGET_MHZ):
    """``(Target, device, package, seeds)`` of the options of :func:`synthesize`,
    checked: ``device`` (default: the target string's) and ``package``
    (default: the family's) among the family's, ``seeds`` a non-empty
    sequence of integers >= 0, the clocks positive numbers.

    Raises
    ------
    ConfigError
        A bad option, in one line.
    """
    fpga, named = parse_target(target, key="target")
    device = fpga.check_device(named if device is None else device)
    package = fpga.check_package(fpga.default_package_of(device) if package is None else package, device)
    seeds = tuple(seeds)
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
        raise ConfigError(f"seeds must be a non-empty sequence of integers >= 0, not {seeds!r}")
    for name, v in (("clock_mhz", clock_mhz), ("target_mhz", target_mhz)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                              or not math.isfinite(v) or v <= 0):
            raise ConfigError(f"{name} must be a positive number, not {v!r}")
    return fpga, device, package, seeds


def _native(counts):
    """The native cell counts of a cached Yosys count (without the wrapper's own flip-flops)."""
    return {k: v for k, v in counts.items() if k != "wrapper_ff"}


def _yosys(fpga, verilog_text, top, wrapper, facts, tools, cache_dir, cached_only, progress, label, work,
           device=None):
    """Yosys synthesis of the unit alone (its resources) and of the wrapped
    design (the netlist to place), cached. Returns ``(data, netlist path,
    cached)``, ``data`` holding the native cell counts, or ``None`` when
    ``cached_only`` and the cache lacks it."""
    unit_commands = fpga.synth_commands(top, device=device)
    wrapped_commands = fpga.synth_commands(WRAPPER, netlist="netlist.json", device=device)
    # The commands themselves key the run: a changed script is never served an old netlist.
    ykey = content_key({"flow": FLOW_VERSION, "yosys": tools[YOSYS.name], "verilog": verilog_text,
                        "wrapper": wrapper, "top": top, **fpga.cache_fields,
                        "script": [unit_commands, wrapped_commands]})
    ydata = _cache_get(cache_dir, "yosys", ykey)
    netlist_path = Path(cache_dir) / f"netlist-{ykey}.json"
    if ydata is not None and netlist_path.is_file():
        return ydata, netlist_path, True
    if cached_only:
        return None
    progress(f"yosys {fpga.synth_pass}: {label}")
    (work / "unit.v").write_text(verilog_text)
    (work / "wrapper.v").write_text(wrapper)
    script = "\n".join([
        "read_verilog -sv unit.v",
        *unit_commands,
        "tee -q -o unit_stat.json stat -json",
        "design -reset",
        "read_verilog -sv unit.v wrapper.v",
        *wrapped_commands,
        "tee -q -o top_stat.json stat -json",
    ]) + "\n"
    (work / "synth.ys").write_text(script)
    run_tool(YOSYS, ["-q", "-l", "yosys.log", "-s", "synth.ys"], work, "yosys.out", "yosys.log")
    wrapped = fpga.native_cells(_cells_by_type(work / "top_stat.json", WRAPPER))
    wrapped["wrapper_ff"] = facts["ff"]
    ydata = {"resources": fpga.native_cells(_cells_by_type(work / "unit_stat.json", top)), "wrapped": wrapped}
    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    os.replace(work / "netlist.json", netlist_path)
    _cache_put(cache_dir, "yosys", ykey, ydata)
    return ydata, netlist_path, False


def unit_netlist(verilog_text, top, target=None, cache_dir=None, progress=None, label=None):
    """The post-synthesis netlist of module ``top`` alone: the target's Yosys
    synthesis commands, then ``write_verilog -noattr``; cached (the
    ``netlist-*.v`` file beside the synthesis results, keyed as they are).

    The unit is synthesised alone, not cut out of the timing wrapper's
    netlist: the wrapper is flattened with the unit, so its boundary is gone,
    and cutting it back out is not sound (Yosys may merge a wrapper
    flip-flop with one of the unit's). The commands and the Verilog are the
    ones the wrapper's synthesis runs; what a proof of this netlist does not
    cover is an optimisation across the unit's ports, which the wrapper's
    flip-flops on every port leave no room for.

    Returns
    -------
    pathlib.Path
        The Verilog netlist, module ``top`` with the unit's ports.
    """
    fpga, device = parse_target(target, key="target")
    cache_dir = Path(default_cache_dir() if cache_dir is None else cache_dir)
    commands, write = fpga.synth_commands(top, device=device), "write_verilog -noattr"
    key = content_key({"flow": FLOW_VERSION, "yosys": target_tools(fpga)[YOSYS.name], "verilog": verilog_text,
                       "top": top, "netlist": write, **fpga.cache_fields, "script": commands})
    path = cache_dir / f"netlist-{key}.v"
    if path.is_file():
        return path
    (progress or quiet)(f"yosys {fpga.synth_pass}: the netlist of {label or top}")
    with tempfile.TemporaryDirectory(prefix="cubispec-netlist-") as work:
        work = Path(work)
        (work / "unit.v").write_text(verilog_text)
        (work / "netlist.ys").write_text("\n".join(["read_verilog -sv unit.v", *commands, f"{write} netlist.v"]) + "\n")
        run_tool(YOSYS, ["-q", "-l", "yosys.log", "-s", "netlist.ys"], work, "yosys.out", "yosys.log")
        cache_dir.mkdir(parents=True, exist_ok=True)
        write_atomic(path, (work / "netlist.v").read_text())
    return path

def _check_logic(fpga, device, wrapped, label):
    """A :class:`DeviceMisfit` when the synthesised design needs more LUTs
    (those of its carry cells included, :attr:`Target.carry_luts`) than the
    device has: the fit check's part that only synthesis knows, made before
    place and route (``hw/cost.py`` checks DSPs, flip-flops and ROM bits before
    synthesis)."""
    cap = fpga.capacity[device]
    luts = wrapped["lut"] + fpga.carry_luts * wrapped["carry"]
    if luts > cap.lut:
        raise DeviceMisfit(label, f"{luts} {fpga.labels['lut']} (with its {fpga.labels['carry']} cells) against "
                                  f"{cap.lut} on {fpga.name(device)}; try fewer materials or narrower widths")


# What nextpnr's placers say when the design has more cells of a kind than
# the device has places for (the region grown to the whole chip, or no place
# left), with the kind and, for the first, the count.
_FULL = (re.compile(r"Failed to expand region .* of (?P<count>\d+) (?P<kind>\w+?)s\b"),
         re.compile(r"no BELs remaining to implement cell type '(?P<kind>\w+)'"))


def _pnr_misfit(error, fpga, device):
    """The misfit nextpnr's failure ``error`` (a :class:`SynthError`) names,
    or ``None``: the part of the fit check that only placement knows (on
    iCE40 a logic cell holds a LUT, a carry and a flip-flop, and how many
    cells they take is the packer's)."""
    for line in reversed(error.tail or str(error).splitlines()):
        for pattern in _FULL:
            m = pattern.search(line)
            if m:
                count, where = m.groupdict().get("count"), fpga.name(device)
                need = (f"{count} {m['kind']} cells, more than {where} has" if count
                        else f"more {m['kind']} cells than {where} has")
                return f"{fpga.pnr.name} placement needs {need}; try fewer materials or narrower widths"
    return None


def unit_resources(verilog_text, top, target=None, cache_dir=None, progress=None, label=None, cached_only=False,
                   clock="clk"):
    """The resources (:func:`~cubispec.tools.targets.base.resource_record`) of
    module ``top`` after the target's Yosys synthesis, without placement.

    The same Yosys run (and cache entry) as :func:`synthesize`'s, so that a
    later :func:`synthesize` of the unit reuses it. Resources do not depend
    on the placement seed. ``None`` when ``cached_only`` and not cached.
    """
    fpga, device = parse_target(target, key="target")
    cache_dir = default_cache_dir() if cache_dir is None else cache_dir
    wrapper, facts = wrapper_verilog(top, parse_ports(verilog_text, top), clock=clock)
    with tempfile.TemporaryDirectory(prefix="cubispec-synth-") as work:
        step = _yosys(fpga, verilog_text, top, wrapper, facts, target_tools(fpga), cache_dir, cached_only,
                      progress or quiet, label or top, Path(work), device)
    return None if step is None else fpga.normalise(step[0]["resources"])


def synthesize(verilog_text, top, target=None, device=None, package=None, clock_mhz=None, seeds=(1, 2, 3),
               cache_dir=None, progress=None, latency=None, target_mhz=TARGET_MHZ, clock="clk",
               label=None, cached_only=False):
    """Synthesise, place and route module ``top`` in its timing wrapper.

    Parameters
    ----------
    verilog_text : str
        Verilog holding ``top`` (and whatever it instantiates).
    top : str
        The module to measure; its clock port is ``clock``.
    target : str or None
        ``"<family>-<device>"`` (:func:`~cubispec.tools.targets.parse_target`;
        ``None``: the default target).
    device, package : str or None
        The family's device (default: the target's) and package (default:
        the family's); :func:`check_options`.
    clock_mhz : float or None
        The clock the unit is meant for: :attr:`SynthResult.clock_met`.
    seeds : sequence of int, or None
        nextpnr placement seeds; Fmax is reported as median and min .. max.
        ``None`` (only with ``cached_only``): every seed the cache holds for
        this netlist, device, package and target, whichever were asked for.
    cache_dir : path or None
        Where results are cached (``None``: :func:`default_cache_dir`).
    progress : callable or None
        Called with one-line messages (``None``: silent).
    latency : int or None
        The unit's latency in cycles (from its manifest), reported in cycles
        and in ns at Fmax.
    target_mhz : float
        nextpnr's timing target (``--freq``), kept above what the device reaches.
    label : str or None
        What progress messages call the design (default ``top``).
    cached_only : bool
        Run no tool: the cached result, or ``None`` when any part of it
        (the Yosys run, any seed's nextpnr run) is not in the cache.

    Returns
    -------
    SynthResult or None

    Raises
    ------
    SynthError
        A tool failed: the message has its last lines.
    ConfigError
        A bad option.
    """
    t0 = time.perf_counter()
    any_seeds = seeds is None
    if any_seeds and not cached_only:
        raise ConfigError("seeds=None (whichever the cache holds) needs cached_only=True")
    fpga, device, package, seeds = check_options(target, device, package, (0,) if any_seeds else seeds,
                                                 clock_mhz, target_mhz)
    progress = progress or quiet
    cache_dir = default_cache_dir() if cache_dir is None else cache_dir
    label = label or top
    tools = target_tools(fpga)
    ports = parse_ports(verilog_text, top)
    wrapper, facts = wrapper_verilog(top, ports, clock=clock)

    with tempfile.TemporaryDirectory(prefix="cubispec-synth-") as work:
        work = Path(work)
        step = _yosys(fpga, verilog_text, top, wrapper, facts, tools, cache_dir, cached_only, progress, label,
                      work, device)
        if step is None:
            return None
        ydata, netlist_path, all_cached = step
        _check_logic(fpga, device, fpga.normalise(_native(ydata["wrapped"])), label)
        if not fpga.timed:
            # No open place and route: the result ends at synthesis.
            wrapped = ydata["wrapped"]
            res = SynthResult(top=top, device=device, package=package, seeds=(), target_mhz=float(target_mhz),
                              clock_mhz=None if clock_mhz is None else float(clock_mhz),
                              resources=fpga.normalise(ydata["resources"]),
                              wrapped={**fpga.normalise(_native(wrapped)), "wrapper_ff": wrapped["wrapper_ff"]},
                              fmax_by_seed={}, critical_path=None, latency_cycles=latency, tools=tools,
                              cached=all_cached, seconds=time.perf_counter() - t0, target=fpga.name(device),
                              timed=False)
            progress(f"{label}: {resources_text(res.resources, fpga)} ({ESTIMATE})"
                     + (" [cached]" if all_cached else ""))
            return res
        pnr = fpga.pnr.name
        netlist = netlist_path.read_bytes()
        nhash = hashlib.sha256(netlist).hexdigest()
        constraints = fpga.constraints(device, package, facts["pins"])
        place = fpga.pnr_args(device, package, tuple(constraints))
        # Which seeds the cache holds for this netlist, placed by these
        # options under these constraints: a later lookup reuses them
        # whatever seeds it would have asked for.
        where = {"flow": FLOW_VERSION, "nextpnr": tools[pnr], "netlist": nhash, "device": device,
                 "package": package, "freq": target_mhz, **fpga.cache_fields, "args": place,
                 "constraints": constraints}
        skey = content_key(where)
        held = _cache_get(cache_dir, "seeds", skey) or []
        if any_seeds:
            if not held:
                return None
            seeds = tuple(held)

        files = {"unit.v": verilog_text.splitlines(), "wrapper.v": wrapper.splitlines()}
        runs = {}
        for i, seed in enumerate(seeds):
            nkey = content_key({**where, "seed": seed})
            run = _cache_get(cache_dir, "nextpnr", nkey)
            if run is None:
                if cached_only:
                    return None
                all_cached = False
                progress(f"{pnr} {' '.join(place)}: {label}, seed {seed} ({i + 1}/{len(seeds)})")
                (work / "netlist.json").write_bytes(netlist)
                for name, text in constraints.items():
                    (work / name).write_text(text)
                rep = f"report-{seed}.json"
                try:
                    run_tool(fpga.pnr, [*place, "--json", "netlist.json", "--freq", f"{target_mhz:g}", "--seed",
                                        str(seed), "--timing-allow-fail", "--report", rep],
                             work, f"nextpnr-{seed}.log")
                except SynthError as e:
                    misfit = _pnr_misfit(e, fpga, device)
                    if misfit is None:
                        raise
                    raise DeviceMisfit(label, misfit) from None
                report = json.loads((work / rep).read_text())
                clock_name, fmax = _clock_fmax(report)
                if fmax is None:
                    raise SynthError(f"{pnr} reported no clock for {label} (seed {seed})")
                util = {k: v for k, v in report.get("utilization", {}).items() if v.get("used")}
                run = {"fmax": fmax, "clock": clock_name,
                       "critical_path": _critical_path(report, clock_name, fpga, files), "utilization": util}
                _cache_put(cache_dir, "nextpnr", nkey, run)
            runs[seed] = run
        if not set(seeds) <= set(held):
            _cache_put(cache_dir, "seeds", skey, sorted(set(held) | set(seeds)))

    for run in runs.values():   # statements are looked up now: the cache keeps only the sources
        _attach_rtl(run["critical_path"], files)
    fmax_by_seed = {s: r["fmax"] for s, r in runs.items()}
    med = statistics.median(fmax_by_seed.values())
    median_seed = min(seeds, key=lambda s: (abs(fmax_by_seed[s] - med), s))
    wrapped = ydata["wrapped"]
    res = SynthResult(top=top, device=device, package=package, seeds=seeds, target_mhz=float(target_mhz),
                      clock_mhz=None if clock_mhz is None else float(clock_mhz),
                      resources=fpga.normalise(ydata["resources"]),
                      wrapped={**fpga.normalise(_native(wrapped)), "wrapper_ff": wrapped["wrapper_ff"]},
                      fmax_by_seed=fmax_by_seed, critical_path=runs[median_seed]["critical_path"],
                      latency_cycles=latency, tools=tools, cached=all_cached, seconds=time.perf_counter() - t0,
                      utilization=runs[median_seed]["utilization"], target=fpga.name(device))
    progress(f"{label}: Fmax {res.fmax_mhz:.1f} MHz (median of {len(seeds)} seed(s), "
             f"{res.fmax_min:.1f} .. {res.fmax_max:.1f})" + (" [cached]" if all_cached else ""))
    return res


def synthesize_baseline(target=None, device=None, package=None, seeds=(1, 2, 3), cache_dir=None, progress=None,
                        target_mhz=TARGET_MHZ, width=None):
    """The bare registered ``width`` x ``width`` multiplier (default: the
    width of the family's DSP block) through the same flow."""
    fpga, default_device = parse_target(target, key="target")
    width = fpga.dsp_shape(device or default_device).baseline_bits if width is None else width
    return synthesize(bare_multiplier_verilog(width), BARE, target=target, device=device, package=package,
                      seeds=seeds, cache_dir=cache_dir, progress=progress, latency=2, target_mhz=target_mhz,
                      label=f"bare {width}x{width} multiplier")


def synthesize_vendor_baseline(target=None, device=None, package=None, seeds=(1, 2, 3), cache_dir=None,
                               progress=None, target_mhz=TARGET_MHZ):
    """The family's vendor multiplier with its input registers
    (:meth:`~cubispec.tools.targets.base.VendorDsp.baseline_verilog`) through
    the same flow."""
    fpga, _ = parse_target(target, key="target")
    vendor = fpga.vendor_dsp
    if vendor is None:
        raise ValueError(f"the {fpga.title} target has no vendor multiplier primitive")
    w = vendor.operand_bits
    return synthesize(vendor.baseline_verilog(BARE_DSP), BARE_DSP, target=target, device=device, package=package,
                      seeds=seeds, cache_dir=cache_dir, progress=progress, latency=2, target_mhz=target_mhz,
                      label=f"{w}x{w} multiplier with DSP input registers")


# -- text --------------------------------------------------------------------
def resources_text(resources, fpga):
    """``LUT4 55, CCU2C 325, FF 1115, MULT18X18D 3, DP16KD 0``: a resource
    record in the family's names (``fpga``, a
    :class:`~cubispec.tools.targets.base.Target`)."""
    return ", ".join(f"{fpga.labels[k]} {resources[k]}" for k in RESOURCE_KEYS)


def path_text(cp, fpga):
    """One line describing a critical path (:func:`summarise_path`) on ``fpga``."""
    if not cp:
        return "no critical path reported"
    parts = []
    for g in cp["segments"]:
        src = ""
        if g.get("rtl"):
            src = " [" + "; ".join(g["rtl"]) + "]"
        elif g["sources"]:
            src = " [" + ", ".join(sorted(set(g["sources"]))) + "]"
        if g["kind"] == "FF":
            cell = g["cell"][2:] if g["cell"].startswith("u.") else g["cell"]   # the wrapper's instance of the unit
            label = f"FF {fpga.register_name(cell)}"
        elif g["kind"] == fpga.labels["carry"]:
            label = f"carry chain of {g['cells']} {g['kind']} {g['logic_ns']:.2f} ns"
        else:
            label = f"{g['kind']} {g['logic_ns']:.2f} ns"
        parts.append((f"--{g['route_ns']:.2f}--> " if g["route_ns"] else "") + label + src)
    return (f"{cp['delay_ns']:.2f} ns ({cp['logic_ns']:.2f} logic + {cp['routing_ns']:.2f} routing): "
            + " ".join(parts))
