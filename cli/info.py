"""``cubispec info``: a scene's codes, formats and fixed-point errors."""

from cubispec.analysis.measure import material_rows
from cubispec.cli.common import plan_of, print_json

__all__ = ["add_parser"]


def cmd_info(args):
    p = plan_of(args.scene)
    rows = material_rows(p)
    cfg = p.cfg
    if args.json:
        print_json({"scene": args.scene, "datapath": cfg.describe(), "rom_bits": p.rom.bits,
                     "rom_word_bits": p.rom.word_width, "materials": rows})
        return 0
    powers = cfg.plugin.formats_text(cfg)
    powers = f", {powers}" if powers else ""
    print(f"scene {args.scene}: {len(rows)} material(s), {cfg.structure} form, input {cfg.x!r}, "
          f"output {cfg.out!r}, coefficients a {cfg.a!r} b {cfg.b!r} c {cfg.c!r}{powers}")
    print(p.rom.dump())
    print(f"{'material':12} {'n':>8} {'epi abs':>9} {'epi rel':>9} {'bloom abs':>9} {'total abs':>9} {'mean abs':>9}")
    for r in rows:
        e = r["errors"]
        rel = "n/a" if e["epicentre_rel"] is None else f"{100 * e['epicentre_rel']:8.3f}%"
        print(f"{r['name']:12} {r['n']:8g} {_cell(e['epicentre_abs'], '9.5f')} {rel:>9} "
              f"{_cell(e['blooming_abs'], '9.5f')} {e['total_abs']:9.5f} {e['mean_abs']:9.6f}")
    for r in rows:
        for reason, metrics in _by_reason(r["undefined"]).items():
            print(f"n/a: {r['name']} {', '.join(metrics)}: {reason}")
    return 0


def _cell(v, fmt):
    return f"{'n/a':>{fmt.split('.')[0]}}" if v is None else format(v, fmt)


def _by_reason(undefined):
    out = {}
    for metric, reason in undefined.items():
        out.setdefault(reason, []).append(metric)
    return out


def add_parser(sub):
    """Add ``info`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("info", description="Plan a scene (fits, widths, ROM) and print each material's quantized codes, the formats of every step and the golden model's zone errors at every input code.", help="quantized codes, formats and fixed-point errors of a scene")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.set_defaults(func=cmd_info)
    return p
