"""``cubispec sim``: the RTL against the golden model in simulation."""

from pathlib import Path

from cubispec.analysis.measure import rtl_accuracy
from cubispec.cli.args import integer
from cubispec.cli.common import Counter, UsageError, plan_of, print_json
from cubispec.model.errors import ConfigError
from cubispec.tools.versions import versions

__all__ = ["run_sim", "measure", "report_sim", "verdict", "add_parser"]


def run_sim(p, engine, exhaustive, vectors, seed, vcd, workers=None, scheduler=None):
    """Simulate plan ``p``'s unit, its progress counted on stderr; a
    :class:`~cubispec.sim.result.SimResult` (measured on the zones when an
    exhaustive Verilator run)."""
    # Not at module top: cli/main imports every command, and the simulators
    # (sim/: the Verilator harness, the proof's process pool, amaranth.sim)
    # would add 20 ms to the start of each (30 ms without bytecode caches).
    from cubispec.sim.engines import simulate
    return simulate(p.unit, engine=engine, exhaustive=exhaustive, vectors=vectors or 10000, seed=seed,
                    vcd=vcd, counter=Counter(f"{engine} vectors"), workers=workers, scheduler=scheduler,
                    zones=[(c.n, c.r, c.l) for _, c in p.cubics])


def run_netlist(p, netlist, models, seed, workers=None):
    """Prove the netlist file ``netlist`` (with the model files ``models``;
    ``None``: the Yosys models of the scene's target's cells) in plan ``p``'s
    unit's place, exhaustively; a :class:`~cubispec.sim.result.SimResult`."""
    # Local for the reason of run_sim's.
    import tempfile
    from cubispec.hw.verilog import verilog_text
    from cubispec.sim.netlist import prove_netlist, target_models
    from cubispec.tools.targets import parse_target
    from cubispec.tools.output import progress
    path = Path(netlist)
    if not path.is_file():
        raise ConfigError(f"--netlist: no file at {netlist!r}")
    with tempfile.TemporaryDirectory(prefix="cubispec-sim-netlist-") as work:
        if models is None:
            fpga = parse_target(p.scene.hardware["target"])[0]
            found = target_models(fpga, path.read_text(errors="replace"), work)
            if not found:
                raise ConfigError(f"--netlist: Yosys ships no simulation models of the {fpga.title} cells; "
                                  f"give them with --models")
            progress("cell models: " + ", ".join(source for _, source in found))
            models = [m for m, _ in found]
        res, top = prove_netlist(p.unit, verilog_text(p.unit), path, models, seed=seed, workers=workers,
                                 counter=Counter("netlist vectors"), zones=[(c.n, c.r, c.l) for _, c in p.cubics],
                                 work=work)
    progress(f"netlist {netlist}: top module {top!r}")
    return res


def measure(p, res):
    """The accuracy measured on the simulated unit's outputs (an exhaustive
    Verilator run), or ``None`` when the run measured none."""
    if res.measured is None:
        return None
    return rtl_accuracy(p, res.measured, res.predicted)


def report_sim(res, as_json=False, accuracy=None):
    """Print the verdict (and the measured accuracy); returns the JSON dict
    (``proof.json``): the result's, with the tool versions and the accuracy."""
    d = {**res.as_dict(), "tools": versions(), "accuracy": accuracy}
    if as_json:
        print_json(d)
        return d
    print(res.describe())
    if accuracy is not None:
        print("errors measured on the RTL's outputs against x^n (" +
              ("equal to the golden model's" if accuracy["equal"] else "NOT the golden model's") + "):")
        for m in accuracy["materials"]:
            e = m["measured"]
            print(f"  {m['name']:12} whole-range max abs {e['total_abs']:.5g}, epicentre max abs "
                  f"{e['epicentre_abs']:.5g}, max rel {100 * e['epicentre_rel']:.3f} %, blooming max abs "
                  f"{e['blooming_abs']:.5g}, mean abs {e['mean_abs']:.5g}" + ("" if m["equal"] else " (differs)"))
    return d


def verdict(res, accuracy):
    """Exit status: 0 when the proof passed and the measured errors are the predicted ones."""
    return 0 if res.passed and (accuracy is None or accuracy["equal"]) else 1


def cmd_sim(args):
    if args.exhaustive and args.vectors:
        raise UsageError("cubispec sim: give --exhaustive or --vectors N, not both")
    vectors = args.vectors or (None if args.exhaustive else 10000)
    p = plan_of(args.scene)
    if args.vcd:
        vcd_dir = Path(args.vcd).resolve().parent
        if not vcd_dir.is_dir():
            raise ConfigError(f"--vcd: directory {str(vcd_dir)!r} does not exist")
    if (args.workers or args.scheduler) and not (args.exhaustive and args.engine == "verilator"):
        raise UsageError("cubispec sim: --workers and --scheduler split an exhaustive Verilator proof; "
                         "give --exhaustive (with --engine verilator)")
    if args.workers and args.scheduler:
        raise UsageError("cubispec sim: give --workers N or --scheduler ADDR, not both")
    if args.netlist is not None:
        if not args.exhaustive or args.engine != "verilator" or args.vcd or args.scheduler:
            raise UsageError("cubispec sim: --netlist proves a netlist exhaustively in the Verilator harness; "
                             "give --exhaustive, and no --engine amaranth, --vcd or --scheduler")
        res = run_netlist(p, args.netlist, args.models, args.seed, args.workers)
    elif args.models is not None:
        raise UsageError("cubispec sim: --models gives the cell models of a --netlist")
    else:
        res = run_sim(p, args.engine, args.exhaustive, vectors, args.seed, args.vcd, args.workers, args.scheduler)
    accuracy = measure(p, res)
    report_sim(res, args.json, accuracy)
    return verdict(res, accuracy)


def add_parser(sub):
    """Add ``sim`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("sim", description="Simulate the scene's unit (Verilator or Amaranth) with random valid and back-pressure and compare every output with the golden model; --exhaustive checks every input code of every material and measures the accuracy on the RTL's own outputs. Exit 1 on a mismatch.", help="prove the RTL against the golden model in simulation")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    p.add_argument("--engine", default="verilator", choices=("verilator", "amaranth"),
                   help="verilator: the bulk C++ harness (fast); amaranth: Amaranth's simulator (default verilator)")
    p.add_argument("--exhaustive", action="store_true", help="every input code of every material")
    p.add_argument("--vectors", type=integer("--vectors", 1), default=None, help="random vectors (default 10000)")
    p.add_argument("--seed", type=int, default=1, help="seeds the vectors and the handshake (default 1)")
    p.add_argument("--vcd", default=None, help="write a waveform (of the first range of an exhaustive proof)")
    p.add_argument("--workers", type=integer("--workers", 1), default=None,
                   help="local processes for an exhaustive Verilator proof (default: every CPU)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="run an exhaustive Verilator proof's ranges on the Dask cluster of this scheduler "
                        "(tcp://host:port); every worker needs cubispec installed")
    p.add_argument("--netlist", default=None, metavar="FILE.v",
                   help="prove this netlist (any tool's, whatever its internal names; its top module must have "
                        "the unit's ports) against the golden model instead of the unit's Verilog; with --exhaustive")
    p.add_argument("--models", nargs="+", action="extend", default=None, metavar="FILE.v",
                   help="simulation models of the --netlist's cells (default: the Yosys models of the scene's "
                        "target's cells)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout (stable keys)")
    p.set_defaults(func=cmd_sim)
    return p
