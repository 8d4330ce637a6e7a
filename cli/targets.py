"""``cubispec targets``: every FPGA target a scene may name, with its device's capacity."""

from cubispec.cli.common import print_json
from cubispec.tools.targets import ESTIMATE, TARGETS

__all__ = ["add_parser", "target_rows"]


def target_rows():
    """One JSON-ready dict per ``"<family>-<device>"`` (registry order):
    its family, device, default package, whether it is timed (else
    :data:`~cubispec.tools.targets.base.ESTIMATE`) and whether its products
    are (``dsp_timed``), the DSP block's shape and count, the limbs a unit's
    products are cut into there
    (:meth:`~cubispec.tools.targets.base.Target.dsp_shape`), LUTs, flip-flops
    and block RAMs."""
    rows = []
    for t in TARGETS.values():
        for device in t.devices:
            cap, limbs = t.capacity[device], t.dsp_shape(device)
            rows.append({
                "name": t.name(device), "family": t.family, "title": t.title, "device": device,
                "package": t.default_package_of(device), "packages": list(t.packages_of(device)),
                "timed": t.timed, "estimate": None if t.timed else ESTIMATE,
                "dsp_timed": t.timed and t.products_timed(device),
                "default": t.default and device == t.default_device,
                "dsp": {"cell": t.labels["dsp"], "a_bits": t.dsp.a_bits, "b_bits": t.dsp.b_bits,
                        "signed": t.dsp.signed, "count": cap.dsp},
                "limbs": {"a_bits": limbs.a_bits, "b_bits": limbs.b_bits, "signed": limbs.signed,
                          "soft": limbs.soft},
                "lut": cap.lut, "lut_cell": t.labels["lut"], "ff": cap.ff,
                "bram": cap.bram, "bram_bits": cap.bram_bits, "bram_cell": t.labels["bram"],
                "synth_pass": t.synth_pass, "pnr": None if t.pnr is None else t.pnr.name,
            })
    return rows


def cmd_targets(args):
    rows = target_rows()
    if args.json:
        print_json({"targets": rows})
        return 0
    print(f"{'target':22} {'package':9} {'flow':28} {'DSP block':28} {'LUTs':>7} {'FFs':>7} {'block RAM':>18}")
    for r in rows:
        d = r["dsp"]
        flow = ("timed" + ("" if r["dsp_timed"] else " (DSP paths untimed)")) if r["timed"] else ESTIMATE
        dsp = (f"{d['count']} x {d['cell']} {d['a_bits']}x{d['b_bits']}{' s' if d['signed'] else ''}"
               if d["count"] else f"none ({r['limbs']['a_bits']}x{r['limbs']['b_bits']} limbs in fabric)")
        bram = f"{r['bram']} x {r['bram_bits'] // 1024} kbit"
        print(f"{r['name'] + (' *' if r['default'] else ''):22} {r['package']:9} {flow:28} {dsp:28} "
              f"{r['lut']:>7} {r['ff']:>7} {bram:>18}")
    print("* the default target (a scene without [hardware] target); "
          "'s': a signed block (an unsigned operand takes a zero sign bit)")
    return 0


def add_parser(sub):
    """Add ``targets`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("targets", help="every FPGA target a scene may name, timed or estimate, with its capacity",
                       description="List every FPGA target ([hardware] target = \"FAMILY-DEVICE\", or --target): "
                                   "family, device, package, whether the flow places, routes and times it or "
                                   f"only synthesises it ({ESTIMATE}), its DSP block's operand shape and count, "
                                   "LUTs, flip-flops and block RAMs (from the vendors' data sheets).")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.set_defaults(func=cmd_targets)
    return p
