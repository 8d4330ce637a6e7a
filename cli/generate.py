"""``cubispec generate``: a unit from the command line alone, no scene file.

The flags become a scene (``DIR/scene.toml``, written beside the outputs so
the run can be repeated and edited); a budget lets the width search choose
the widths and the structure, a clock lets the depth chooser pick the
pipeline depth; then the Verilog, its manifest and a summary are written as
``cubispec verilog`` writes them.
"""

import argparse
import json
import re

from cubispec.analysis.measure import material_rows
from cubispec.cli.args import integer, number
from cubispec.cli.common import output_dir
from cubispec.cli.verilog import add_unit_options, depth_for_clock, depth_status, write_unit
from cubispec.hw.cost import plan_scene
from cubispec.model.budget import METRICS, parse_term, searched_keys
from cubispec.model.errors import ConfigError
from cubispec.model.fit import MAX_N, VARIANTS
from cubispec.model.scene import DEFAULTS, parse_scene
from cubispec.model.structures import SELECTABLE
from cubispec.report.summary import summary_markdown
from cubispec.tools.output import progress as _progress

__all__ = ["add_parser", "scene_text"]

SCENE_NAME = "scene.toml"
#: The fit of a scene that ``generate`` writes: minimax has the least whole-range
#: max abs error of the four variants at every n, on the same datapath (docs/scenes.md).
GENERATE_VARIANT = "minimax"
SUMMARY_NAME = "summary.md"
_BUDGET_KEY = re.compile(rf"^\s*({'|'.join(METRICS)})\s*=\s*(.+)$")


def _budget(text):
    """``"fit + 4 ulp"`` (the whole-range absolute error) or ``"metric=value"``."""
    m = _BUDGET_KEY.match(text)
    key, value = (m.group(1), m.group(2).strip()) if m else ("total_abs", text.strip())
    try:
        parse_term(key, value)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return key, value


def _toml(value):
    return json.dumps(value) if isinstance(value, str) else repr(value)


def _material_name(n):
    # every digit of n (repr): two exponents apart in the 7th digit are two names
    return "n" + (str(int(n)) if n.is_integer() else repr(n)).replace(".", "_").replace("+", "")


def scene_text(args, stages=None, chosen=None):
    """The scene the flags describe, as TOML; ``stages`` the chosen depth,
    ``chosen`` the widths a budget chose (recorded as comments)."""
    flags = f" --name {args.name} --ports {args.ports}" + (" --testbench" if args.testbench else "")
    flags += f" --vectors {args.vectors}" if args.vectors else ""
    lines = [f"# Written by cubispec generate; `cubispec verilog scene.toml -o DIR{flags}` repeats it.", ""]
    dp = {k: v for k, v in (("input_bits", args.input_bits), ("output_bits", args.output_bits),
                            ("structure", args.structure)) if v is not None}
    if dp:
        lines.append("[datapath]")
        lines += [f"{k} = {_toml(v)}" for k, v in dp.items()]
        lines.append("")
    hw = {"multiplier_stages": stages, "user_bits": args.user_bits or None, "clock_mhz": args.clock,
          "target": args.target}
    hw = {k: v for k, v in hw.items() if v is not None}
    if hw:
        lines.append("[hardware]")
        lines += [f"{k} = {_toml(v)}" for k, v in hw.items()]
        lines.append("")
    if args.budget:
        lines.append("[budget]")
        lines += [f"{k} = {_toml(v)}" for k, v in args.budget]
        if chosen:
            lines.append("# the width search chose: " + ", ".join(f"{k} = {_toml(v)}" for k, v in chosen.items()))
        lines.append("")
    for n in args.n:
        lines += ["[[material]]", f"name = {_toml(_material_name(n))}", f"n = {int(n) if n.is_integer() else n!r}",
                  f"variant = {_toml(args.variant)}", ""]
    return "\n".join(lines)


def _check(args):
    if args.vectors is not None and not args.testbench:
        raise ConfigError("cubispec generate: --vectors needs --testbench")
    seen = set()
    for n in args.n:
        if n in seen:
            raise ConfigError(f"cubispec generate: --n {n:g} is given twice (one material per exponent)")
        seen.add(n)
    keys = [k for k, _ in args.budget]
    if len(set(keys)) != len(keys):
        raise ConfigError("cubispec generate: --budget bounds one metric twice")
    if args.budget and args.structure is not None:
        raise ConfigError("cubispec generate: --structure cannot be given with --budget (the width search "
                          "chooses the structure)")


def cmd_generate(args):
    _check(args)
    output_dir(args.output)
    where = f"{args.output}/{SCENE_NAME}"
    p = plan_scene(parse_scene(scene_text(args), where), progress=_progress)
    spec, choice = p.unit, None
    if args.clock is not None:
        spec, choice = depth_for_clock(p, args.clock, args.seeds, prove_netlist=not args.no_netlist_proof)
    chosen = None
    if args.budget:
        chosen = {"structure": p.cfg.structure,
                  **({"segments": p.cfg.segments} if p.cfg.structure == "segmented" else {}),
                  **{k: p.scene.datapath[k] for k in searched_keys(DEFAULTS["datapath"])}}
    text = scene_text(args, stages=spec.multiplier_stages, chosen=chosen)
    # The scene as written must give this unit again.
    again = plan_scene(parse_scene(text, where))
    if again.unit.replace(multiplier_stages=spec.multiplier_stages) != spec:
        raise AssertionError("the written scene does not reproduce the unit")
    extra = {SCENE_NAME: text, SUMMARY_NAME: summary_markdown(again, material_rows(again))}
    manifest = write_unit(again, args, extra=extra, spec=spec)
    print(f"wrote {', '.join(manifest['written'])} in {args.output}")
    print(f"unit: module {manifest['top']}, {manifest['port_style']} ports, {spec.cfg.structure} form, "
          f"input {spec.cfg.x!r}, output {spec.cfg.out!r}, multiplier_stages {spec.multiplier_stages}, "
          f"latency {manifest['latency']} cycles, {len(spec.rom)} material(s), variant {args.variant}"
          + (f", {spec.user_bits} user bits" if spec.user_bits else ""))
    if chosen:
        print("chosen for the budget: " + ", ".join(f"{k} = {v}" for k, v in chosen.items()))
    return depth_status(choice, args.clock, "generate")


def add_parser(sub):
    """Add ``generate`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("generate", help="a unit from flags alone (no scene file): scene, Verilog, manifest, summary",
                       description="Make a scene from the flags (written as DIR/scene.toml), choose widths and "
                                   "structure for --budget and a depth for --clock, and write the unit as "
                                   "`cubispec verilog` does, with summary.md. Example: cubispec generate --n 5 "
                                   "--n 45 --n 1000 --budget 'fit + 4 ulp' --testbench -o unit")
    p.add_argument("--n", type=number("--n", lo=1, hi=MAX_N), action="append", required=True, metavar="N",
                   help=f"a material's shininess exponent (in [1, {MAX_N}]); repeat for more materials")
    p.add_argument("--variant", choices=VARIANTS, default=GENERATE_VARIANT,
                   help=f"the fit of every material (default {GENERATE_VARIANT}: the least whole-range error of "
                        "the four on the same datapath; interp is the paper's variant 1; docs/scenes.md)")
    p.add_argument("--input-bits", type=integer("--input-bits", 2, 32), default=None,
                   help="x = cos(gamma) as UQ1.(bits - 1) (default 16; the width search's choice with --budget)")
    p.add_argument("--output-bits", type=integer("--output-bits", 1, 32), default=None,
                   help="y as UQ0.bits (default 16)")
    p.add_argument("--structure", choices=SELECTABLE, default=None,
                   help="evaluation structure without --budget (default direct; docs/fixed-point.md)")
    p.add_argument("--budget", type=_budget, action="append", default=[], metavar="TERM",
                   help="an error bound for every material: 'fit + 4 ulp' bounds the whole-range absolute error; "
                        "'epicentre_rel=3 %%', 'blooming_abs=...' or 'total_abs=...' name the metric "
                        "(docs/widths.md); repeatable")
    p.add_argument("--user-bits", type=integer("--user-bits", 0, 64), default=0,
                   help="sideband bits carried beside each value (default 0)")
    add_unit_options(p)
    p.set_defaults(func=cmd_generate)
    return p
