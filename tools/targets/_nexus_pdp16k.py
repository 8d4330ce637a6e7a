"""A model of the Nexus ``PDPSC16K`` block RAM as a ROM, for the netlist proof
(:data:`MODULE`, :data:`SIM_MODEL`).

Yosys maps a table the unit reads (the segmented structure's, and a ROM of
many materials) to ``PDPSC16K`` blocks on Nexus, and ships no simulation
model of that cell (only its blackbox), so without one the netlist of such a
unit could not be proven. This model covers what Yosys' mapping
(``share/lattice/brams_map_nexus.v``, ``$__NX_PDP16K_``) gives a read-only
memory, and stops the simulation (``$fatal``) on anything else, so that a
netlist it does not cover fails its proof instead of passing it:

- the read port at ``DATA_WIDTH_R`` ``"X9"``, ``"X18"`` or ``"X36"``, its
  output unregistered (``OUTREG = "BYPASSED"``: the data one clock edge after
  the address), ``ECC = "DISABLED"``: on a rising ``CLK`` with ``CER`` high
  and ``CSR`` equal to ``CSDECODE_R``, ``DO`` takes the word at the address;
  ``RST`` clears it (at once with ``RESETMODE = "ASYNC"``, on the enabled
  edge with ``"SYNC"``); ``DO`` is 0 before the first read;
- no write: a rising ``CLK`` with ``CEW`` high and ``CSW`` equal to
  ``CSDECODE_W`` is fatal.

The contents: ``INITVAL_00`` .. ``INITVAL_3F``, each a string of 80 hex
digits (320 bits) holding 32 slots of 10 bits, the low 9 bits of each a
9-bit byte of the block (bytes 0 .. 2047 in order, byte ``32 i + j`` in
slot ``j`` of ``INITVAL_i``): the layout in which ``brams_map_nexus.v``
writes them. A word of ``w`` = 9, 18 or 36 bits at address ``a`` is bytes
``a w / 9`` up, the first in its low bits; its address is ``ADR[13:3]``,
``ADR[13:4]`` or ``ADR[13:5]`` (the low address bits are what the mapping
ties high). So what the proof shows is that the netlist computes the unit
when the block reads its ``INITVAL`` as Yosys writes it: Yosys' layout is the
reference here, since no model of the cell's own is at hand to check this
one against. ``tests/tools/test_block_ram_models.py`` maps ROMs of each width
through ``synth_nexus`` and reads every word back through this model.
"""

__all__ = ["MODULE", "SIM_MODEL"]

#: The cell this model adds to Yosys' Nexus library, which has none of it.
MODULE = "PDPSC16K"

_INITS = "\n".join(f'\tparameter [82*8-1:0] INITVAL_{i:02X} = "0x{"0" * 80}";' for i in range(64))
_TEXT = ", ".join(f"INITVAL_{i:02X}" for i in reversed(range(64)))

SIM_MODEL = f"""\
// cubispec's model of the Nexus PDPSC16K as a ROM (tools/targets/_nexus_pdp16k.py): the read
// port of Yosys' brams_map_nexus.v at X9, X18 or X36, unregistered; a write is fatal.
module PDPSC16K(
\tinput [13:0] ADR, ADW, input [35:0] DI, input CLK, CER, CEW, RST, input [2:0] CSR, CSW,
\toutput reg [35:0] DO, output ONEBITERR, TWOBITERR);
{_INITS}
\tparameter DATA_WIDTH_W = "X36";
\tparameter DATA_WIDTH_R = "X36";
\tparameter OUTREG = "BYPASSED";
\tparameter RESETMODE = "SYNC";
\tparameter ASYNC_RST_RELEASE = "SYNC";
\tparameter CSDECODE_W = "000";
\tparameter CSDECODE_R = "000";
\tparameter ECC = "DISABLED";
\tparameter GSR = "ENABLED";
\tassign ONEBITERR = 1'b0;
\tassign TWOBITERR = 1'b0;

\tfunction [2:0] parse_decode(input [3*8-1:0] text);
\t\tinteger i;
\t\tfor (i = 0; i < 3; i = i + 1) parse_decode[i] = text[i * 8 +: 8] == "1";
\tendfunction

\tlocalparam integer WIDTH = DATA_WIDTH_R == "X36" ? 36 : DATA_WIDTH_R == "X18" ? 18 :
\t                          DATA_WIDTH_R == "X9" ? 9 : 0;
\tlocalparam [2:0] DECODE_R = parse_decode(CSDECODE_R);
\tlocalparam [2:0] DECODE_W = parse_decode(CSDECODE_W);

\t// Every INITVAL in one vector (INITVAL_i's text at bits 656 i up), read by one loop over its
\t// digits: Verilator unrolls loops of up to 64 steps and would copy a loop per INITVAL
\t// (a parse of each of the 64 strings: megabytes of C++ for a netlist with five blocks).
\tlocalparam [64*82*8-1:0] TEXT = {{{_TEXT}}};
\treg [64*320-1:0] bits;
\treg [8:0] bytes [0:2047];
\treg [7:0] c;
\tinteger d;
\tinitial begin
\t\tif (WIDTH == 0 || OUTREG != "BYPASSED" || ECC != "DISABLED")
\t\t\t$fatal(1, "cubispec's PDPSC16K model covers X9, X18 and X36 reads, OUTREG BYPASSED, no ECC");
\t\tbits = 0;
\t\tfor (d = 0; d < 64 * 80; d = d + 1) begin
\t\t\tc = TEXT[(d / 80 * 82 + d % 80) * 8 +: 8];
\t\t\tif (c >= "0" && c <= "9") bits[d * 4 +: 4] = c - "0";
\t\t\telse if (c >= "a" && c <= "f") bits[d * 4 +: 4] = c - "a" + 10;
\t\t\telse if (c >= "A" && c <= "F") bits[d * 4 +: 4] = c - "A" + 10;
\t\tend
\t\tfor (d = 0; d < 2048; d = d + 1)
\t\t\tbytes[d] = bits[d / 32 * 320 + d % 32 * 10 +: 9];
\t\tDO = 36'd0;
\tend

\twire [10:0] first = WIDTH == 36 ? {{ADR[13:5], 2'b00}} : WIDTH == 18 ? {{ADR[13:4], 1'b0}} : ADR[13:3];
\twire [35:0] word = WIDTH == 36 ? {{bytes[first + 3], bytes[first + 2], bytes[first + 1], bytes[first]}} :
\t                  WIDTH == 18 ? {{18'd0, bytes[first + 1], bytes[first]}} : {{27'd0, bytes[first]}};
\twire read = CER && CSR == DECODE_R;

\tgenerate if (RESETMODE == "ASYNC") begin : async_reset
\t\talways @(posedge CLK or posedge RST)
\t\t\tif (RST) DO <= 36'd0;
\t\t\telse if (read) DO <= word;
\tend else begin : sync_reset
\t\talways @(posedge CLK)
\t\t\tif (read) DO <= RST ? 36'd0 : word;
\tend endgenerate

\talways @(posedge CLK)
\t\tif (CEW && CSW == DECODE_W)
\t\t\t$fatal(1, "cubispec's PDPSC16K model is a ROM: the netlist writes the block");
endmodule
"""
