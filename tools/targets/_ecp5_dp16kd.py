"""A model of the ECP5 ``DP16KD`` block RAM as a ROM, for the netlist proof
(:data:`MODULE`, :data:`SIM_MODEL`).

Yosys maps a table the unit reads (the segmented structure's, and a ROM of
many materials) to ``DP16KD`` blocks on ECP5, and its ECP5 models declare that
cell as a blackbox only, so without a model the netlist of such a unit could
not be proven. This one takes the blackbox's place and covers what Yosys'
mappings (``share/lattice/brams_map_16kd.v``: ``$__DP16KD_`` and
``$__PDPW16KD_``) give a read-only memory; anything else stops the simulation
(``$fatal``), so that a netlist it does not cover fails its proof instead of
passing it:

- reads on port A or B at ``DATA_WIDTH_*`` 9 or 18, and on port B at 36 (the
  pseudo-dual-port mapping: the word on ``{DOB, DOA}``), unregistered
  (``REGMODE_* = "NOREG"``: the data one rising edge of the port's clock after
  the address): with ``CE*`` high and ``CS*`` equal to ``CSDECODE_*``, the
  port's outputs take the word at its address; ``RST*`` clears them (at once
  with ``RESETMODE = "ASYNC"``, on the port's edge with ``"SYNC"``); they are 0
  before the first read;
- no write: an enabled edge with ``WE*`` high is fatal, and so are a clock
  or other input inverted by its ``*MUX`` parameter.

The contents: ``INITVAL_00`` .. ``INITVAL_3F``, each 320 bits holding 16
slots of 20 bits, the low 18 bits of each the next 18 bits of the block
(bits ``18 (16 i + j)`` up in slot ``j`` of ``INITVAL_i``): the layout in
which ``brams_map_16kd.v`` writes them. A word of ``w`` = 9, 18 or 36 bits at
address ``a`` is those bits from ``w a`` up; its address is ``AD*[13:3]``,
``AD*[13:4]`` or ``ADB[13:5]``. So what the proof shows is that the netlist
computes the unit when the block reads its ``INITVAL`` as Yosys writes it:
Yosys' layout is the reference here, since no model of the cell's own is at
hand to check this one against. ``tests/tools/test_block_ram_models.py``
maps ROMs of each width through ``synth_ecp5`` and reads every word back
through this model.
"""

__all__ = ["MODULE", "SIM_MODEL"]

#: The cell this model replaces (a blackbox in Yosys' ``share/ecp5/cells_sim.v``).
MODULE = "DP16KD"


def _port_names(p):
    return ([f"DI{p}{i}" for i in range(18)] + [f"AD{p}{i}" for i in range(14)]
            + [f"{s}{p}" for s in ("CE", "OCE", "CLK", "WE", "RST")] + [f"CS{p}{i}" for i in range(3)])


def _outputs(p):
    return [f"DO{p}{i}" for i in range(18)]


_MUXED = [n for p in "AB" for n in _port_names(p) + _outputs(p)]
_PORTS = ",\n".join(["\tinput " + ", ".join(_port_names(p)) for p in "AB"]
                    + ["\toutput " + ", ".join(_outputs(p)) for p in "AB"])
_PARAMS = "\n".join([f'\tparameter {n}MUX = "{n}";' for n in _MUXED]
                    + [f"\tparameter [319:0] INITVAL_{i:02X} = 320'd0;" for i in range(64)])
_MUX_CHECKS = " ||\n".join(f'\t\t    {n}MUX != "{n}"' for n in _MUXED)
_ROWS = "\n".join(f"\t\trows[{i}] = INITVAL_{i:02X};" for i in range(64))


def _bus(name, p, n):
    return "{" + ", ".join(f"{name}{p}{i}" for i in reversed(range(n))) + "}"


SIM_MODEL = f"""\
// cubispec's model of the ECP5 DP16KD as a ROM (tools/targets/_ecp5_dp16kd.py): the reads of
// Yosys' brams_map_16kd.v at 9, 18 and (port B) 36 bits, unregistered; a write is fatal.
module DP16KD(
{_PORTS});
\tparameter DATA_WIDTH_A = 18;
\tparameter DATA_WIDTH_B = 18;
\tparameter REGMODE_A = "NOREG";
\tparameter REGMODE_B = "NOREG";
\tparameter RESETMODE = "SYNC";
\tparameter ASYNC_RESET_RELEASE = "SYNC";
\tparameter CSDECODE_A = "0b000";
\tparameter CSDECODE_B = "0b000";
\tparameter WRITEMODE_A = "NORMAL";
\tparameter WRITEMODE_B = "NORMAL";
\tparameter WID = 0;
\tparameter GSR = "ENABLED";
\tparameter INIT_DATA = "STATIC";
{_PARAMS}

\tfunction [2:0] parse_decode(input [5*8-1:0] text);     // "0b" and three binary digits
\t\tinteger i;
\t\tfor (i = 0; i < 3; i = i + 1) parse_decode[i] = text[i * 8 +: 8] == "1";
\tendfunction

\tlocalparam [2:0] DECODE_A = parse_decode(CSDECODE_A);
\tlocalparam [2:0] DECODE_B = parse_decode(CSDECODE_B);
\tlocalparam WIDE = DATA_WIDTH_B == 36;

\treg [319:0] rows [0:63];
\treg [17:0] slots [0:1023];
\treg [17:0] a_q, b_q;
\tinteger b;
\tinitial begin
\t\tif (!(DATA_WIDTH_A == 9 || DATA_WIDTH_A == 18 || (WIDE && DATA_WIDTH_A == 36)) ||
\t\t    !(DATA_WIDTH_B == 9 || DATA_WIDTH_B == 18 || WIDE) ||
\t\t    REGMODE_A != "NOREG" || REGMODE_B != "NOREG" ||
{_MUX_CHECKS})
\t\t\t$fatal(1, "cubispec's DP16KD model covers 9-, 18- and 36-bit reads, NOREG, no inverted input");
{_ROWS}
\t\t// One flat loop: Verilator unrolls loops of up to 64 steps (a nested 64 x 16 into 1,024
\t\t// statements per block, most of a minute of C++ compile for a netlist with five blocks).
\t\tfor (b = 0; b < 1024; b = b + 1)
\t\t\tslots[b] = rows[b / 16][b % 16 * 20 +: 18];
\t\ta_q = 18'd0;
\t\tb_q = 18'd0;
\tend

\twire [13:0] ada = {_bus("AD", "A", 14)}, adb = {_bus("AD", "B", 14)};
\twire [2:0] csa = {_bus("CS", "A", 3)}, csb = {_bus("CS", "B", 3)};
\t// The word at a port's address: 9 bits are half of an 18-bit slot.
\twire [17:0] a_word = DATA_WIDTH_A == 18 ? slots[ada[13:4]] :
\t                     {{9'd0, ada[3] ? slots[ada[13:4]][17:9] : slots[ada[13:4]][8:0]}};
\twire [17:0] b_word = DATA_WIDTH_B == 18 ? slots[adb[13:4]] :
\t                     {{9'd0, adb[3] ? slots[adb[13:4]][17:9] : slots[adb[13:4]][8:0]}};
\twire a_on = CEA && csa == DECODE_A, b_on = CEB && csb == DECODE_B;

\t// Port B's 36-bit read writes both halves of the word: its low half, on DOA, apart from a_q.
\treg [17:0] wide_q;
\tinitial wide_q = 18'd0;
\tgenerate if (RESETMODE == "ASYNC") begin : async_reset
\t\talways @(posedge CLKA or posedge RSTA)
\t\t\tif (RSTA) a_q <= 18'd0;
\t\t\telse if (a_on) a_q <= a_word;
\t\talways @(posedge CLKB or posedge RSTB)
\t\t\tif (RSTB) {{b_q, wide_q}} <= 36'd0;
\t\t\telse if (b_on && WIDE) {{b_q, wide_q}} <= {{slots[{{adb[13:5], 1'b1}}], slots[{{adb[13:5], 1'b0}}]}};
\t\t\telse if (b_on) b_q <= b_word;
\tend else begin : sync_reset
\t\talways @(posedge CLKA)
\t\t\tif (RSTA) a_q <= 18'd0;
\t\t\telse if (a_on) a_q <= a_word;
\t\talways @(posedge CLKB)
\t\t\tif (RSTB) {{b_q, wide_q}} <= 36'd0;
\t\t\telse if (b_on && WIDE) {{b_q, wide_q}} <= {{slots[{{adb[13:5], 1'b1}}], slots[{{adb[13:5], 1'b0}}]}};
\t\t\telse if (b_on) b_q <= b_word;
\tend endgenerate
\tassign {_bus("DO", "A", 18)} = WIDE ? wide_q : a_q;
\tassign {_bus("DO", "B", 18)} = b_q;

\talways @(posedge CLKA)
\t\tif (a_on && WEA)
\t\t\t$fatal(1, "cubispec's DP16KD model is a ROM: the netlist writes the block (port A)");
\talways @(posedge CLKB)
\t\tif (b_on && WEB)
\t\t\t$fatal(1, "cubispec's DP16KD model is a ROM: the netlist writes the block (port B)");
\tif (WIDE) begin : wide_port_a
\t\talways @(posedge CLKA)
\t\t\tif (a_on && !WEA)
\t\t\t\t$fatal(1, "cubispec's DP16KD model: port A reads beside a 36-bit port B");
\tend
endmodule
"""
