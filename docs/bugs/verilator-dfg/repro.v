// A DFG mis-simulation in Verilator, reduced from a Yosys synth_ecp5 netlist
// (two MULT18X18D behavioural models sharing operand A; A's bits come from a
// vector with a self-referencing partial assign, which Verilator flags UNOPTFLAT).
// Expected (Icarus, Verilator -fno-dfg): o2 = 0.  Verilator default: o2 = 1.
module mul(input [17:0] a, input [17:0] b, input clk, output [35:0] p);
  reg [17:0] a_r;       // unused register on A; its clk is left unconnected below
  always @(posedge clk) a_r <= a;
  wire signed [18:0] ax = {1'b0, a};
  wire signed [18:0] bx = {1'b0, b};
  wire signed [37:0] prod = ax * bx;
  assign p = prod[35:0];
endmodule

module top(input x, input y, input [16:0] ui, input [16:0] vi, output o1, output o2);
  wire [16:0] v, u;
  wire [13:0] w;
  wire [35:0] p1, p2;
  assign v[2] = x;
  assign {v[15:13], v[10:9], v[7:3], v[1:0]} = {vi[15:13], vi[10:9], vi[7:3], vi[1:0]};
  assign {v[16], v[12:11], v[8]} = {v[2], v[10], v[6], v[7]};   // bits of v from other bits of v
  assign u = ui;
  assign w = {2'b00, y, 11'd0};
  wire [17:0] a = {1'b0, v[2], v[15:13], v[10], v[6], v[10:9], v[7], v[7:0]};
  mul m1(.a(a), .b({1'b0, u}), .p(p1));
  mul m2(.a(a), .b({4'b0, w}), .p(p2));
  assign o1 = p1[20];
  assign o2 = p2[28];   // a = 0x10004, b = 0x800: a*b = 0x8002000, bit 28 is 0
endmodule
