"""The Gowin LittleBee GW1N-9C and Arora GW2A-18: an estimate target (synthesis alone).

Yosys ``synth_gowin -family gw1n`` / ``-family gw2a`` maps products to the
MULT18X18 (and MULT9X9) blocks. nextpnr-himbaechel-gowin places and routes
them but has no timing for them (measured with 0.11.1, shared/notes/targets.md:
its Fmax held only fabric paths), so an Fmax from it would be false: the
flow stops after synthesis, and every output says
:data:`~cubispec.tools.targets.base.ESTIMATE`, until its nextpnr times DSPs.
"""

import math

from ._cells import count_cells
from ._estimate import Estimate
from .base import Capacity, DspShape, resource_record

__all__ = ["DEVICES", "PACKAGES", "CAPACITY", "CELLS", "Gowin", "TARGET"]


#: Devices, as Yosys' ``-family`` takes them: ``gw1n`` for the GW1N-9C, ``gw2a`` for the GW2A-18.
DEVICES = ("GW1N-9C", "GW2A-18")

#: Each device's Yosys family.
FAMILY = {"GW1N-9C": "gw1n", "GW2A-18": "gw2a"}

#: Each device's packages (the first its default).
DEVICE_PACKAGES = {"GW1N-9C": ("QN88",), "GW2A-18": ("PG256",)}

PACKAGES = tuple(dict.fromkeys(p for ps in DEVICE_PACKAGES.values() for p in ps))


#: The GW1N and GW2A data sheets (DS100, DS102): LUT4s, flip-flops, 18 x 18
#: multipliers, B-SRAM blocks of 18 kbit.
CAPACITY = {"GW1N-9C": Capacity(lut=8640, ff=6480, dsp=20, bram=26, bram_bits=18432),
            "GW2A-18": Capacity(lut=20736, ff=15552, dsp=48, bram=46, bram_bits=18432)}


#: Native count keys and the Yosys cell types (regular expressions) each counts.
CELLS = {"lut": r"LUT\d", "alu": r"ALU", "ff": r"DFF\w*", "mult9x9": r"MULT9X9", "mult18x18": r"MULT18X18",
         "mult36x36": r"MULT36X36", "bsram": r"SPX?9?|DPX?9?|SDPX?9?|SDPB|DPB|pROMX?9?", "ram16": r"RAM16\w+"}


class Gowin(Estimate):
    """The Gowin GW1N-9C and GW2A-18 through Yosys ``synth_gowin``, synthesis alone."""

    family = "gowin"
    title = "Gowin"
    devices = DEVICES
    packages = PACKAGES
    device_packages = DEVICE_PACKAGES
    default_device = "GW1N-9C"
    default_package = "QN88"
    synth_pass = "synth_gowin"
    capacity = CAPACITY
    dsp = DspShape(18, 18, signed=True)
    # Yosys' gowin/cells_sim.v models the logic cells; MULT18X18 is only in
    # cells_xtra_gw1n.v / cells_xtra_gw2a.v, as a blackbox without behaviour.
    cell_models = ("gowin/cells_sim.v",)
    labels = {"lut": "LUT4", "carry": "ALU", "ff": "DFF", "dsp": "MULT18X18", "bram": "BSRAM"}
    lut_kinds = ("LUT4",)
    # An ALU is one LUT4's worth of logic with its carry.
    carry_luts = 1
    cells_note = "LUT1-4, ALU carry cells, DFF* flip-flops, MULT18X18 (and MULT9X9) multipliers, B-SRAM blocks"

    def synth_commands(self, top, netlist=None, device=None):
        family = FAMILY[device or self.default_device]
        return [f"synth_gowin -family {family} -top {top}" + (f" -json {netlist}" if netlist else "")]

    def native_cells(self, cells_by_type):
        return count_cells(cells_by_type, CELLS)

    def normalise(self, native):
        dsp = native["mult18x18"] + math.ceil(native["mult9x9"] / 2) + 4 * native["mult36x36"]
        return resource_record(native, lut=native["lut"], carry=native["alu"], ff=native["ff"], dsp=dsp,
                               bram=native["bsram"])


#: The family's target (the registry, ``tools/targets/__init__.py``, finds it here).
TARGET = Gowin()
