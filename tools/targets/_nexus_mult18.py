"""The Lattice Nexus ``MULT18X18`` with its input and output registers: the
vendor primitive of ``dsp = "nexus"`` (:class:`Mult18x18`).

Each limb product of the timed schedule (``hw/schedule.py``) is one
``MULT18X18`` whose own registers hold the operands and the product:
``REGINPUTA``, ``REGINPUTB`` and ``REGOUTPUT`` are ``"REGISTER"``; the
block's own clock enable (``own_enables``, ``hw/schedule.py``) drives
``CEA``, ``CEB`` and ``CEOUT``. They take the places of the schedule's fabric operand (``op_*``)
and product (``pp_*``) registers, so the latency is the inferred product's.
Why both: nextpnr-nexus times the block's paths, and a path from its input
registers out to a fabric flip-flop (4.15 ns: 3.0 ns in the block, 1.15 ns
of routing, 241 MHz) is slower than the block between its own registers
(3.71 ns, 269.8 MHz: the bare multiplier, whose registers Yosys packs into
the block), the ceiling the unit is measured against.
``SIGNEDA`` / ``SIGNEDB`` are tied to each operand's signedness, so a limb is
18 bits, unsigned or signed.

:data:`SIM_MODEL` is a behavioural Verilog model of exactly that subset, for
simulators (Verilator, Icarus Verilog, the formal flow); synthesis takes the
vendor's cell. ``tests/tools/test_vendor_models.py`` checks it against Yosys'
own ``share/nexus/cells_sim.v`` in every signedness.
"""

from amaranth.hdl import ClockSignal, Const, Instance, Signal, signed

from .base import VendorDsp

__all__ = ["OPERAND_BITS", "PRODUCT_BITS", "INPUT_REGISTERS", "OUTPUT_REGISTER", "SIM_MODEL_FILE", "SIM_MODEL",
           "Mult18x18"]

#: Width of each operand port (two's complement with ``SIGNEDA`` / ``SIGNEDB`` high).
OPERAND_BITS = 18
#: Width of the product port ``Z``.
PRODUCT_BITS = 36

#: The names of :data:`SIM_MODEL`'s operand registers (A, B).
INPUT_REGISTERS = ("a_r", "b_r")

#: The name of :data:`SIM_MODEL`'s product register.
OUTPUT_REGISTER = "z_r"

#: The file name under which :func:`cubispec.hw.verilog.emit` writes :data:`SIM_MODEL`.
SIM_MODEL_FILE = "MULT18X18_sim.v"

SIM_MODEL = f"""\
// A behavioural model of the Lattice Nexus MULT18X18, for simulation only
// (written by cubispec; synthesis uses the vendor's cell, not this file).
// It models what cubispec's units use and nothing else: A and B registered
// on CLK when CEA / CEB is high if REGINPUTA / REGINPUTB are "REGISTER",
// passed through if "BYPASS"; SIGNEDA and SIGNEDB (two's complement when
// high) as static, as cubispec ties each to a constant; the full product on
// Z, registered on CLK when CEOUT is high if REGOUTPUT is "REGISTER". No
// reset.
/* verilator lint_off UNUSEDSIGNAL */
/* verilator lint_off UNUSEDPARAM */
module MULT18X18 #(
    parameter REGINPUTA = "REGISTER",
    parameter REGINPUTB = "REGISTER",
    parameter REGOUTPUT = "REGISTER",
    parameter GSR = "ENABLED",
    parameter RESETMODE = "SYNC"
) (
    input [17:0] A,
    input [17:0] B,
    input CLK, CEA, RSTA, CEB, RSTB, SIGNEDA, SIGNEDB, RSTOUT, CEOUT,
    output [35:0] Z
);
  reg [17:0] {INPUT_REGISTERS[0]}, {INPUT_REGISTERS[1]};
  reg [35:0] {OUTPUT_REGISTER};
  always @(posedge CLK) begin
    if (CEA) {INPUT_REGISTERS[0]} <= A;
    if (CEB) {INPUT_REGISTERS[1]} <= B;
  end
  wire [17:0] a_in = REGINPUTA == "REGISTER" ? {INPUT_REGISTERS[0]} : A;
  wire [17:0] b_in = REGINPUTB == "REGISTER" ? {INPUT_REGISTERS[1]} : B;
  // 19-bit two's complement operands: the top bit is the sign when signed.
  wire signed [18:0] ax = {{SIGNEDA & a_in[17], a_in}};
  wire signed [18:0] bx = {{SIGNEDB & b_in[17], b_in}};
  wire signed [37:0] prod = ax * bx;
  always @(posedge CLK)
    if (CEOUT) {OUTPUT_REGISTER} <= prod[35:0];
  assign Z = REGOUTPUT == "REGISTER" ? {OUTPUT_REGISTER} : prod[35:0];
endmodule
/* verilator lint_on UNUSEDPARAM */
/* verilator lint_on UNUSEDSIGNAL */
"""


class Mult18x18(VendorDsp):
    """The ``MULT18X18`` with its input registers (``REGINPUTA`` /
    ``REGINPUTB`` = ``"REGISTER"``, clock enables ``CEA`` and ``CEB``) and its
    output register (``REGOUTPUT`` = ``"REGISTER"``, clock enable ``CEOUT``):
    the product on ``Z`` two enabled clocks after the operands. Its limbs are
    18 bits, unsigned or signed: ``SIGNEDA`` / ``SIGNEDB`` follow each
    operand's shape."""

    name = "MULT18X18"
    operand_bits = OPERAND_BITS
    product_bits = PRODUCT_BITS
    limb_bits = OPERAND_BITS
    input_registers = INPUT_REGISTERS
    input_register_params = ("REGINPUTA", "REGINPUTB")
    output_register = OUTPUT_REGISTER
    # nextpnr-nexus times the block's clock-enable pins: a rank's shared
    # enable, one LUT4 fanning out to every block of the rank, was the
    # critical path of generic, narrow-eight and wide with it (4.1 ns:
    # the o_ready or rst register, 1.1-1.5 ns to the LUT4, 1.3 ns more to a
    # CEA or CEOUT pin with 0.9-1.2 ns setup in the block).
    own_enables = True
    sim_model_file = SIM_MODEL_FILE
    sim_model = SIM_MODEL

    def product(self, m, a, b, ce, name, primitive, ce_out=None):
        if ce_out is None:
            raise AssertionError(f"{name}: the MULT18X18's output register needs its clock enable")
        for op in (a, b):
            if len(op) > OPERAND_BITS:
                raise AssertionError(f"{name}: a {op.shape()} operand does not fit the 18-bit port")
        sa, sb = a.shape().signed, b.shape().signed
        p = Signal(signed(PRODUCT_BITS) if sa or sb else PRODUCT_BITS, name=f"{name}_p", reset_less=True)
        if m is None:
            return p
        shape_a, shape_b = (signed(OPERAND_BITS) if s else OPERAND_BITS for s in (sa, sb))
        a18, b18 = Signal(shape_a, name=f"{name}_a"), Signal(shape_b, name=f"{name}_b")
        m.d.comb += [a18.eq(a), b18.eq(b)]
        if not primitive:
            ra = Signal(shape_a, name=f"{name}_ra", reset_less=True)
            rb = Signal(shape_b, name=f"{name}_rb", reset_less=True)
            with m.If(ce):
                m.d.sync += [ra.eq(a18), rb.eq(b18)]
            with m.If(ce_out):
                m.d.sync += p.eq(ra * rb)
            return p
        zero = Const(0, 1)
        m.submodules[name] = Instance(
            "MULT18X18", p_REGINPUTA="REGISTER", p_REGINPUTB="REGISTER", p_REGOUTPUT="REGISTER",
            p_GSR="DISABLED", p_RESETMODE="SYNC",
            i_A=a18.as_unsigned(), i_B=b18.as_unsigned(), i_CLK=ClockSignal("sync"), i_CEA=ce, i_CEB=ce,
            i_RSTA=zero, i_RSTB=zero, i_SIGNEDA=Const(sa, 1), i_SIGNEDB=Const(sb, 1), i_RSTOUT=zero,
            i_CEOUT=ce_out, o_Z=p)
        return p

    def baseline_verilog(self, name):
        """The bare multiplier with its operand and product registers inside
        the DSP, the product then in fabric flip-flops (as a unit's adder
        reads it); plain vector ports, the DSP's SIGNEDA / SIGNEDB making the
        product signed."""
        return (f"// The baseline with DSP input and output registers: MULT18X18 instantiated, then fabric FFs.\n"
                f"module {name}(input wire clk, input wire [17:0] a, input wire [17:0] b, output reg [35:0] p);\n"
                f"  wire [35:0] m;\n"
                f"  MULT18X18 #(.REGINPUTA(\"REGISTER\"), .REGINPUTB(\"REGISTER\"), .REGOUTPUT(\"REGISTER\"),\n"
                f"    .GSR(\"DISABLED\"), .RESETMODE(\"SYNC\")) dsp (\n"
                f"    .A(a), .B(b), .CLK(clk), .CEA(1'b1), .CEB(1'b1), .RSTA(1'b0), .RSTB(1'b0),\n"
                f"    .SIGNEDA(1'b1), .SIGNEDB(1'b1), .RSTOUT(1'b0), .CEOUT(1'b1), .Z(m));\n"
                f"  always @(posedge clk) p <= m;\n"
                f"endmodule\n")
