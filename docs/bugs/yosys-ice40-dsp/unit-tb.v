// Icarus lockstep of a unit's RTL (module specular) and its netlist (renamed specular_net) on one
// random stream (seed 12345): -Ptb.STALLS=0 drives i_valid = o_ready = 1; STALLS=1 random gaps,
// back-pressure and resets. It also logs taken inputs and both outputs (in.txt, out_*.txt).
`timescale 1ns/1ps
module tb;
  parameter integer CYCLES = 20000;
  parameter integer STALLS = 1;   // 0: i_valid and o_ready always high, no reset after the first
  reg clk = 0, rst = 1, i_valid = 0, o_ready = 0, i_material = 0;
  reg [15:0] i_x = 0;
  wire r_iready, n_iready, r_ovalid, n_ovalid;
  wire [15:0] r_y, n_y;
  specular     rtl(.clk(clk), .rst(rst), .i_valid(i_valid), .i_ready(r_iready), .i_x(i_x),
                   .i_material(i_material), .o_valid(r_ovalid), .o_ready(o_ready), .o_y(r_y));
  specular_net net(.clk(clk), .rst(rst), .i_valid(i_valid), .i_ready(n_iready), .i_x(i_x),
                   .i_material(i_material), .o_valid(n_ovalid), .o_ready(o_ready), .o_y(n_y));
  integer seed = 12345, cyc, bad = 0, outs = 0;
  always #5 clk = ~clk;
  integer fin, frt, fnt;
  initial begin fin = $fopen("in.txt", "w"); frt = $fopen("out_rtl.txt", "w"); fnt = $fopen("out_net.txt", "w"); end
  always @(posedge clk) begin
    if (rst) begin $fdisplay(fin, "reset"); $fdisplay(frt, "reset"); $fdisplay(fnt, "reset"); end
    else begin
      if (i_valid && r_iready) $fdisplay(fin, "%0d %0d", i_material, i_x);
      if (r_ovalid && o_ready) $fdisplay(frt, "%0d", r_y);
      if (n_ovalid && o_ready) $fdisplay(fnt, "%0d", n_y);
    end
  end
  initial begin
    for (cyc = 0; cyc < CYCLES; cyc = cyc + 1) begin
      @(negedge clk);
      // compare what both show during this cycle
      if (cyc > 3) begin
        if (r_ovalid && o_ready) outs = outs + 1;
        if (r_iready !== n_iready || r_ovalid !== n_ovalid || (r_ovalid && r_y !== n_y)) begin
          bad = bad + 1;
          if (bad <= 10)
            $display("cycle %0d: rtl valid=%b ready=%b y=%0d | net valid=%b ready=%b y=%0d (o_ready=%b)",
                     cyc, r_ovalid, r_iready, r_y, n_ovalid, n_iready, n_y, o_ready);
        end
      end
      // next cycle's inputs
      rst = (cyc < 3) || (STALLS && ($random(seed) % 3000 == 0));
      i_valid = STALLS ? (($random(seed) & 3) != 0) : 1;
      o_ready = STALLS ? (($random(seed) % 10) < 7) : 1;
      i_x = $random(seed);
      if (i_x > 16'h8000) i_x = i_x & 16'h7fff;
      i_material = $random(seed);
    end
    $display("icarus: %0d cycles, %0d results taken, %0d cycles differ (STALLS=%0d)", CYCLES, outs, bad, STALLS);
    $finish;
  end
endmodule
