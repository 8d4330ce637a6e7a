// Icarus testbench: the same input as tb.cpp.
module tb;
  reg x = 1, y = 1; reg [16:0] ui = 0, vi = 0;
  wire o1, o2;
  top dut(.x(x), .y(y), .ui(ui), .vi(vi), .o1(o1), .o2(o2));
  initial begin #1 $display("o1=%0d o2=%0d", o1, o2); end
endmodule
