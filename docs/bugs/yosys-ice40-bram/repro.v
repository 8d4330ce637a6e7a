// A 12-bit, 256-word ROM: Yosys maps it to one SB_RAM40_4K read 16 bits wide,
// four of whose bits in every word the ROM does not use.
module top(input clk, input [7:0] addr, output reg [11:0] data);
  reg [11:0] mem [0:255];
  integer i;
  initial for (i = 0; i < 256; i = i + 1) mem[i] = (i * 1237 + 91) & 12'hfff;
  always @(posedge clk) data <= mem[addr];
endmodule
