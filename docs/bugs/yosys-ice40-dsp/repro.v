// One SB_MAC16 used as a 16 x 16 multiplier with its own operand registers (A_REG = B_REG = 1,
// clock enable CE = en) and the 32-bit product read combinationally (OUTPUT_SELECT = 3) into a
// fabric register with the same enable. Latency: two enabled clocks from (a, b) to p.
module top(input clk, input en, input [15:0] a, input [15:0] b, output reg [31:0] p);
  wire [31:0] o;
  SB_MAC16 #(.A_REG(1'b1), .B_REG(1'b1), .TOPOUTPUT_SELECT(2'd3), .BOTOUTPUT_SELECT(2'd3),
             .A_SIGNED(1'b0), .B_SIGNED(1'b0)) m (
    .CLK(clk), .CE(en), .A(a), .B(b), .C(16'd0), .D(16'd0),
    .AHOLD(1'b0), .BHOLD(1'b0), .CHOLD(1'b0), .DHOLD(1'b0),
    .IRSTTOP(1'b0), .IRSTBOT(1'b0), .ORSTTOP(1'b0), .ORSTBOT(1'b0),
    .OLOADTOP(1'b0), .OLOADBOT(1'b0), .ADDSUBTOP(1'b0), .ADDSUBBOT(1'b0),
    .OHOLDTOP(1'b0), .OHOLDBOT(1'b0), .CI(1'b0), .ACCUMCI(1'b0), .SIGNEXTIN(1'b0), .O(o));
  always @(posedge clk)
    if (en) p <= o;
endmodule
