"""The Lattice iCE40 ``SB_MAC16`` as a registered 16 x 16 multiplier: the
vendor primitive of ``dsp = "ice40"`` (:class:`Mac16`).

Each limb product of the timed schedule (``hw/schedule.py``) is one
``SB_MAC16`` in its 16 x 16 multiplier mode whose own input registers hold
the operands: ``A_REG`` and ``B_REG`` are 1, the pipeline's clock enable is
the block's ``CE``; the product ``O`` is the multiplier's 32-bit result
(``TOPOUTPUT_SELECT`` = ``BOTOUTPUT_SELECT`` = 3), its pipeline registers
unused, read combinationally into the schedule's fabric ``pp_*`` register:
one enabled clock of latency, as the fabric operand registers it replaces.
``A_SIGNED`` / ``B_SIGNED`` follow each operand's signedness, so a limb is 16
bits, unsigned or signed.

:data:`SIM_MODEL` is a behavioural Verilog model of exactly that subset, for
simulators (Verilator, Icarus Verilog, the formal flow); synthesis takes the
vendor's cell. ``tests/tools/test_vendor_models.py`` checks it against Yosys'
own ``share/ice40/cells_sim.v`` in every signedness.
"""

from amaranth.hdl import ClockSignal, Const, Instance, Signal, signed

from .base import VendorDsp

__all__ = ["OPERAND_BITS", "PRODUCT_BITS", "INPUT_REGISTERS", "PARAMETERS", "SIM_MODEL_FILE", "SIM_MODEL", "Mac16"]

#: Width of each operand port (two's complement where ``A_SIGNED`` / ``B_SIGNED`` is 1).
OPERAND_BITS = 16
#: Width of the product port ``O``.
PRODUCT_BITS = 32

#: The names of :data:`SIM_MODEL`'s operand registers (A, B).
INPUT_REGISTERS = ("a_r", "b_r")

#: The parameters of the mode used, but the signedness (the ones the model checks; every other
#: parameter of the cell keeps its default of 0).
PARAMETERS = {"A_REG": 1, "B_REG": 1, "TOPOUTPUT_SELECT": 3, "BOTOUTPUT_SELECT": 3}

#: The file name under which :func:`cubispec.hw.verilog.emit` writes :data:`SIM_MODEL`.
SIM_MODEL_FILE = "SB_MAC16_sim.v"

SIM_MODEL = f"""\
// A behavioural model of the Lattice iCE40 SB_MAC16, for simulation only
// (written by cubispec; synthesis uses the vendor's cell, not this file).
// It models what cubispec's units use and nothing else: the 16 x 16
// multiplier mode with A and B registered on CLK when CE is high (A_REG =
// B_REG = 1), A_SIGNED and B_SIGNED (two's complement when 1), and the
// 32-bit product on O (TOPOUTPUT_SELECT = BOTOUTPUT_SELECT = 3). No C or D
// input, pipeline, accumulator or output register, hold, reset or carry.
/* verilator lint_off UNUSEDSIGNAL */
/* verilator lint_off UNUSEDPARAM */
module SB_MAC16 (
    input CLK, CE,
    input [15:0] C, A, B, D,
    input AHOLD, BHOLD, CHOLD, DHOLD,
    input IRSTTOP, IRSTBOT, ORSTTOP, ORSTBOT, OLOADTOP, OLOADBOT, ADDSUBTOP, ADDSUBBOT,
    input OHOLDTOP, OHOLDBOT, CI, ACCUMCI, SIGNEXTIN,
    output [31:0] O,
    output CO, ACCUMCO, SIGNEXTOUT
);
  parameter [0:0] NEG_TRIGGER = 0;
  parameter [0:0] C_REG = 0;
  parameter [0:0] A_REG = 0;
  parameter [0:0] B_REG = 0;
  parameter [0:0] D_REG = 0;
  parameter [0:0] TOP_8x8_MULT_REG = 0;
  parameter [0:0] BOT_8x8_MULT_REG = 0;
  parameter [0:0] PIPELINE_16x16_MULT_REG1 = 0;
  parameter [0:0] PIPELINE_16x16_MULT_REG2 = 0;
  parameter [1:0] TOPOUTPUT_SELECT = 0;
  parameter [1:0] TOPADDSUB_LOWERINPUT = 0;
  parameter [0:0] TOPADDSUB_UPPERINPUT = 0;
  parameter [1:0] TOPADDSUB_CARRYSELECT = 0;
  parameter [1:0] BOTOUTPUT_SELECT = 0;
  parameter [1:0] BOTADDSUB_LOWERINPUT = 0;
  parameter [0:0] BOTADDSUB_UPPERINPUT = 0;
  parameter [1:0] BOTADDSUB_CARRYSELECT = 0;
  parameter [0:0] MODE_8x8 = 0;
  parameter [0:0] A_SIGNED = 0;
  parameter [0:0] B_SIGNED = 0;
  reg [15:0] {INPUT_REGISTERS[0]}, {INPUT_REGISTERS[1]};
  always @(posedge CLK)
    if (CE) begin
      {INPUT_REGISTERS[0]} <= A;
      {INPUT_REGISTERS[1]} <= B;
    end
  wire [15:0] a_in = A_REG ? {INPUT_REGISTERS[0]} : A;
  wire [15:0] b_in = B_REG ? {INPUT_REGISTERS[1]} : B;
  // 17-bit two's complement operands: the top bit is the sign when signed.
  wire signed [16:0] ax = {{A_SIGNED & a_in[15], a_in}};
  wire signed [16:0] bx = {{B_SIGNED & b_in[15], b_in}};
  wire signed [33:0] prod = ax * bx;
  assign O = prod[31:0];
  assign CO = 1'b0;
  assign ACCUMCO = 1'b0;
  assign SIGNEXTOUT = 1'b0;
endmodule
/* verilator lint_on UNUSEDPARAM */
/* verilator lint_on UNUSEDSIGNAL */
"""


class Mac16(VendorDsp):
    """The ``SB_MAC16`` as a 16 x 16 multiplier with its input registers
    (``A_REG`` = ``B_REG`` = 1, clock enable ``CE``), the product on ``O``
    combinationally. Its limbs are 16 bits, unsigned or signed: ``A_SIGNED``
    / ``B_SIGNED`` follow each operand's shape."""

    name = "SB_MAC16"
    operand_bits = OPERAND_BITS
    product_bits = PRODUCT_BITS
    limb_bits = OPERAND_BITS
    input_registers = INPUT_REGISTERS
    input_register_params = ("A_REG", "B_REG")
    sim_model_file = SIM_MODEL_FILE
    sim_model = SIM_MODEL

    def product(self, m, a, b, ce, name, primitive, ce_out=None):
        for op in (a, b):
            if len(op) > OPERAND_BITS:
                raise AssertionError(f"{name}: a {op.shape()} operand does not fit the 16-bit port")
        sa, sb = a.shape().signed, b.shape().signed
        p = Signal(signed(PRODUCT_BITS) if sa or sb else PRODUCT_BITS, name=f"{name}_p")
        if m is None:
            return p
        shape_a, shape_b = (signed(OPERAND_BITS) if s else OPERAND_BITS for s in (sa, sb))
        a16, b16 = Signal(shape_a, name=f"{name}_a"), Signal(shape_b, name=f"{name}_b")
        m.d.comb += [a16.eq(a), b16.eq(b)]
        if not primitive:
            ra = Signal(shape_a, name=f"{name}_ra", reset_less=True)
            rb = Signal(shape_b, name=f"{name}_rb", reset_less=True)
            with m.If(ce):
                m.d.sync += [ra.eq(a16), rb.eq(b16)]
            m.d.comb += p.eq(ra * rb)
            return p
        zero, zeros = Const(0, 1), Const(0, 16)
        params = {f"p_{k}": Const(v, 2 if k.endswith("SELECT") else 1) for k, v in PARAMETERS.items()}
        ports = {f"i_{n}": zero for n in ("AHOLD", "BHOLD", "CHOLD", "DHOLD", "IRSTTOP", "IRSTBOT", "ORSTTOP",
                                          "ORSTBOT", "OLOADTOP", "OLOADBOT", "ADDSUBTOP", "ADDSUBBOT",
                                          "OHOLDTOP", "OHOLDBOT", "CI", "ACCUMCI", "SIGNEXTIN")}
        m.submodules[name] = Instance(
            "SB_MAC16", **params, p_A_SIGNED=Const(sa, 1), p_B_SIGNED=Const(sb, 1),
            i_CLK=ClockSignal("sync"), i_CE=ce, i_A=a16.as_unsigned(), i_B=b16.as_unsigned(), i_C=zeros,
            i_D=zeros, **ports, o_O=p)
        return p

    def baseline_verilog(self, name):
        """The bare signed 16 x 16 multiplier with its operand registers
        inside the SB_MAC16 and the product in fabric flip-flops."""
        params = ", ".join(f".{k}({2 if k.endswith('SELECT') else 1}'d{v})" for k, v in PARAMETERS.items())
        return (f"// The baseline with DSP input registers: SB_MAC16 instantiated, product in fabric FFs.\n"
                f"module {name}(input wire clk, input wire [15:0] a, input wire [15:0] b, output reg [31:0] p);\n"
                f"  wire [31:0] m;\n"
                f"  SB_MAC16 #({params}, .A_SIGNED(1'b1), .B_SIGNED(1'b1)) dsp (\n"
                f"    .CLK(clk), .CE(1'b1), .A(a), .B(b), .C(16'd0), .D(16'd0), .AHOLD(1'b0), .BHOLD(1'b0),\n"
                f"    .CHOLD(1'b0), .DHOLD(1'b0), .IRSTTOP(1'b0), .IRSTBOT(1'b0), .ORSTTOP(1'b0), .ORSTBOT(1'b0),\n"
                f"    .OLOADTOP(1'b0), .OLOADBOT(1'b0), .ADDSUBTOP(1'b0), .ADDSUBBOT(1'b0), .OHOLDTOP(1'b0),\n"
                f"    .OHOLDBOT(1'b0), .CI(1'b0), .ACCUMCI(1'b0), .SIGNEXTIN(1'b0), .O(m));\n"
                f"  always @(posedge clk) p <= m;\n"
                f"endmodule\n")
