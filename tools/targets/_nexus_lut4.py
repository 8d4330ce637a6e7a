"""A Nexus ``LUT4`` model that Verilator runs fast, in place of Yosys' own in
the netlist proof (:data:`MODULE`, :data:`SIM_MODEL`).

Yosys' model (``share/nexus/cells_sim.v``) selects the output through a
chain of 8-, 4- and 2-bit multiplexers on the parsed ``INIT`` table, one
input at a time. Verilator keeps every step of that chain as a variable of
its own, each updated under its own branch. The Nexus netlist of the
one-material unit (``scenes/matrix/one-n45.toml``) has about 1,200 LUT4s
(734, and two in each of 237 WIDEFN9s: the flow then synthesised with
``synth_nexus -noccu2``, every adder of LUTs), against 53 in its ECP5 netlist (whose adders are CCU2C
carry cells); with Yosys' LUT4 its model was 38,500 lines of C++ and ran
115,000 clock cycles a second in the proof's harness (the ECP5 netlist:
231,000). Indexed by the four inputs at once, the same table gives 16,200
lines and 406,000 cycles a second. With it the 26 Nexus units of the
synthesis matrix (``benchmarks/bench_netlist.py --target nexus-LIFCL-40``,
every scene with ``dsp = "nexus"`` and inferred) were all proven in 553 s on
one core, their syntheses and harness builds included.

The table is parsed by Yosys' own ``parse_init.vh`` (the include its model
uses), so the two models read every ``INIT`` string alike; they differ only
in how the inputs pick a bit of it. For 0/1 inputs that is the same bit:
``tests/tools/test_nexus_lut4.py`` checks every input of a set of tables
against Yosys' model in Verilator. With an X or Z input a four-state
simulator could tell them apart (a multiplexer on two equal bits is not X);
the harness (Verilator) has two states only.
"""

__all__ = ["MODULE", "SIM_MODEL"]

#: The cell this model replaces in Yosys' library.
MODULE = "LUT4"

SIM_MODEL = """\
// cubispec's model of the Nexus LUT4 (tools/targets/_nexus_lut4.py): the table as Yosys'
// parse_init.vh reads INIT, indexed by {D, C, B, A} in one step (Verilator runs it fast).
module LUT4(input A, B, C, D, output Z);
\tparameter INIT = "0x0000";
`include "parse_init.vh"
\tlocalparam [15:0] table_bits = parse_init(INIT);
\tassign Z = table_bits[{D, C, B, A}];
endmodule
"""
