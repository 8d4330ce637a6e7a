// Icarus: the design as written (top) and Yosys' netlist of it (top_syn, renamed by run.sh) side by
// side on the same random a, b and en, with Yosys' share/ice40/cells_sim.v for SB_MAC16.
`timescale 1ns/1ps
module tb;
  reg clk = 0, en = 0;
  reg [15:0] a = 0, b = 0;
  wire [31:0] p_rtl, p_syn;
  top     rtl(.clk(clk), .en(en), .a(a), .b(b), .p(p_rtl));
  top_syn syn(.clk(clk), .en(en), .a(a), .b(b), .p(p_syn));
  integer seed = 1, i, bad = 0;
  always #5 clk = ~clk;
  initial begin
    for (i = 0; i < 1000; i = i + 1) begin
      @(negedge clk);
      if (i > 4 && p_rtl !== p_syn) begin
        bad = bad + 1;
        if (bad <= 3) $display("      cycle %0d: design p=%h  netlist p=%h", i, p_rtl, p_syn);
      end
      en = (i < 20) ? 1'b1 : ($random(seed) % 4 != 0);
      a = $random(seed);
      b = $random(seed);
    end
    $display("      %0d of 995 cycles differ", bad);
    $finish;
  end
endmodule
