"""The Lattice ECP5 ``MULT18X18D`` as the timed schedule uses it.

With ``dsp = "ecp5"`` (:data:`cubispec.model.unit.DSPS`) each limb product of
the timed schedule (``hw/schedule.py``) is one ``MULT18X18D`` whose own input
registers hold the operands: ``REG_INPUTA_CLK`` and ``REG_INPUTB_CLK`` are
``"CLK0"``, the pipeline's clock enable is ``CE0``. Yosys' ECP5 mapping never
sets these registers, so an inferred ``*`` keeps its operands in fabric
flip-flops and every path into a DSP crosses the routing to the DSP column
(docs/synthesis.md measures the difference).

Latency: one enabled clock, as the fabric operand registers it replaces; the
product ``P`` leaves the DSP combinationally, into the schedule's fabric
``pp_*`` register. The DSP's pipeline and output registers stay unused: a path
between two of the DSP's own registers is inside the cell, and nextpnr does
not time it.

:data:`SIM_MODEL` is a behavioural Verilog model of the subset of the
primitive used here, for simulation (Verilator, Icarus Verilog, the formal
flow). Synthesis takes the vendor's cell, never this model.
"""

from amaranth.hdl import ClockSignal, Const, Instance, Signal, signed

__all__ = ["OPERAND_BITS", "PRODUCT_BITS", "INPUT_REGISTERS", "SIM_MODEL", "SIM_MODEL_FILE", "dsp_product",
           "sim_models", "with_sim_model"]

#: Operand width of the primitive (two's complement with ``SIGNEDA``/``SIGNEDB`` high).
OPERAND_BITS = 18
#: Width of its product port ``P``.
PRODUCT_BITS = 36

#: The names of :data:`SIM_MODEL`'s operand registers (A, B): where a formal
#: harness finds what the DSP holds.
INPUT_REGISTERS = ("a_r", "b_r")

#: The file name under which :func:`cubispec.hw.verilog.emit` writes :data:`SIM_MODEL`.
SIM_MODEL_FILE = "MULT18X18D_sim.v"


def dsp_product(m, a, b, ce, name, primitive):
    """``a * b`` (each at most :data:`OPERAND_BITS` bits, signed or not) one
    enabled clock later, from one ``MULT18X18D`` registering its inputs.

    Parameters
    ----------
    m : Module or None
        Where it goes (``None``: only the product's signal, for a record).
    a, b : Value
        The operands, at most 18 bits each, signed or unsigned (the
        primitive's SIGNEDA/SIGNEDB follow their shapes).
    ce : Signal
        The clock enable of the input registers.
    name : str
        The instance's name (unique in ``m``).
    primitive : bool
        ``True``: the vendor primitive, for Verilog and a vendor platform;
        ``False``: the same behaviour in Amaranth (input registers and a
        multiplier), for Amaranth's simulator, which cannot run an
        :class:`~amaranth.hdl.Instance`.

    Returns
    -------
    Signal
        The :data:`PRODUCT_BITS`-bit product, signed when an operand is.
    """
    for op in (a, b):
        if len(op) > OPERAND_BITS:
            raise AssertionError(f"{name}: a {op.shape()} operand does not fit the 18-bit port")
    sa, sb = a.shape().signed, b.shape().signed
    p = Signal(signed(PRODUCT_BITS) if sa or sb else PRODUCT_BITS, name=f"{name}_p")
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
        m.d.comb += p.eq(ra * rb)
        return p
    zero = Const(0, 1)
    ports = {f"i_A{i}": a18[i] for i in range(OPERAND_BITS)}
    ports.update({f"i_B{i}": b18[i] for i in range(OPERAND_BITS)})
    ports.update({f"i_C{i}": zero for i in range(OPERAND_BITS)})
    ports.update({f"o_P{i}": p[i] for i in range(PRODUCT_BITS)})
    for i in range(4):
        ports[f"i_CLK{i}"] = ClockSignal("sync") if i == 0 else zero
        ports[f"i_CE{i}"] = ce if i == 0 else zero
        ports[f"i_RST{i}"] = zero
    m.submodules[name] = Instance("MULT18X18D", p_REG_INPUTA_CLK="CLK0", p_REG_INPUTB_CLK="CLK0", p_GSR="DISABLED",
                                  i_SIGNEDA=Const(sa, 1), i_SIGNEDB=Const(sb, 1), i_SOURCEA=zero,
                                  i_SOURCEB=zero, **ports)
    return p


def _bits(prefix, n):
    return ", ".join(f"{prefix}{i}" for i in reversed(range(n)))


SIM_MODEL = f"""\
// A behavioural model of the Lattice ECP5 MULT18X18D, for simulation only
// (written by cubispec; synthesis uses the vendor's cell, not this file).
// It models what cubispec's units use and nothing else: A and B registered
// on CLK0 when CE0 is high if REG_INPUTA_CLK / REG_INPUTB_CLK are "CLK0",
// passed through if "NONE"; SIGNEDA and SIGNEDB (two's complement when
// high) as static, as cubispec ties each to a constant; the full product on P. No C input, pipeline or output
// register, reset, cascade or shift path.
/* verilator lint_off UNUSEDSIGNAL */
/* verilator lint_off UNUSEDPARAM */
module MULT18X18D #(
    parameter REG_INPUTA_CLK = "NONE",
    parameter REG_INPUTB_CLK = "NONE",
    parameter GSR = "ENABLED"
) (
    input {_bits("A", 18)},
    input {_bits("B", 18)},
    input {_bits("C", 18)},
    input SIGNEDA, SIGNEDB, SOURCEA, SOURCEB,
    input CLK3, CLK2, CLK1, CLK0, CE3, CE2, CE1, CE0, RST3, RST2, RST1, RST0,
    output {_bits("P", 36)}
);
  wire [17:0] a = {{{_bits("A", 18)}}};
  wire [17:0] b = {{{_bits("B", 18)}}};
  reg [17:0] {INPUT_REGISTERS[0]}, {INPUT_REGISTERS[1]};
  always @(posedge CLK0)
    if (CE0) begin
      {INPUT_REGISTERS[0]} <= a;
      {INPUT_REGISTERS[1]} <= b;
    end
  wire [17:0] a_in = REG_INPUTA_CLK == "CLK0" ? {INPUT_REGISTERS[0]} : a;
  wire [17:0] b_in = REG_INPUTB_CLK == "CLK0" ? {INPUT_REGISTERS[1]} : b;
  // 19-bit two's complement operands: the top bit is the sign when signed.
  wire signed [18:0] ax = {{SIGNEDA & a_in[17], a_in}};
  wire signed [18:0] bx = {{SIGNEDB & b_in[17], b_in}};
  wire signed [37:0] prod = ax * bx;
  assign {{{_bits("P", 36)}}} = prod[35:0];
endmodule
/* verilator lint_on UNUSEDPARAM */
/* verilator lint_on UNUSEDSIGNAL */
"""


def sim_models(spec):
    """``{file name: text}`` of the models a simulator needs beside the unit
    ``spec``'s own Verilog: :data:`SIM_MODEL` when the unit instantiates the
    primitive, else none."""
    return {SIM_MODEL_FILE: SIM_MODEL} if spec.dsp == "ecp5" else {}


def with_sim_model(spec, verilog):
    """``verilog`` (the unit ``spec``'s text) with its :func:`sim_models`
    after it: what a simulator compiles."""
    return "\n".join((verilog, *sim_models(spec).values()))
