// Reads every word of repro.v and of its netlist (top_syn) and counts the words that differ.
module tb;
  reg clk = 0; reg [7:0] addr = 0; wire [11:0] want, got; integer i, bad = 0;
  top rtl(.clk(clk), .addr(addr), .data(want));
  top_syn net(.clk(clk), .addr(addr), .data(got));
  initial begin
    for (i = 0; i < 256; i = i + 1) begin
      addr = i; #1 clk = 1; #1 clk = 0;
      if (got !== want) bad = bad + 1;
    end
    $display("%0d of 256 words differ", bad);
    $finish;
  end
endmodule
