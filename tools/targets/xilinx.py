"""The AMD Xilinx 7 series (Artix-7 35T) and UltraScale+ (Zynq ZU3EG): an estimate target.

Yosys ``synth_xilinx -family xc7`` / ``-family xcup`` maps products to
DSP48E1 / DSP48E2 slices. No open place and route for these devices is on
PyPI, so the flow stops after synthesis and every output says
:data:`~cubispec.tools.targets.base.ESTIMATE`; Vivado places and times the
portable Verilog (docs/integration.md).

**One DSP shape for the family.** The DSP48E1 multiplies 25 x 18 and the
DSP48E2 27 x 18, both signed; the family's :attr:`Xilinx.dsp` is the
DSP48E1's, which also tiles the DSP48E2 (a 25 x 18 limb fits its 27 x 18),
so the UltraScale+ counts are conservative. Yosys packs MREG (and some AREG,
BREG, PREG) into the xc7 slices and no register into the xcup ones
(measured, shared/notes/targets.md); the native counts keep what it did.
"""

from ._cells import count_cells
from ._estimate import Estimate
from .base import Capacity, DspShape, resource_record

__all__ = ["DEVICES", "PACKAGES", "CAPACITY", "CELLS", "Xilinx", "TARGET"]


#: Devices; each device's Yosys ``-family``.
FAMILY = {"xc7a35t": "xc7", "xczu3eg": "xcup"}
DEVICES = tuple(FAMILY)

#: Each device's packages (the first its default).
DEVICE_PACKAGES = {"xc7a35t": ("cpg236", "csg324", "ftg256"), "xczu3eg": ("sbva484", "sfvc784")}

PACKAGES = tuple(dict.fromkeys(p for ps in DEVICE_PACKAGES.values() for p in ps))


#: The 7 series and Zynq UltraScale+ product tables (DS180, DS891): LUT6s,
#: flip-flops, DSP slices, 36-kbit block RAMs.
CAPACITY = {"xc7a35t": Capacity(lut=20800, ff=41600, dsp=90, bram=50, bram_bits=36864),
            "xczu3eg": Capacity(lut=70560, ff=141120, dsp=360, bram=216, bram_bits=36864)}


#: Native count keys and the Yosys cell types (regular expressions) each counts.
CELLS = {"lut": r"LUT\d", "carry": r"CARRY[48]", "ff": r"FD[RSCP]E\w*|FD\w*", "dsp": r"DSP48E[12]",
         "ramb36": r"RAMB36\w*", "ramb18": r"RAMB18\w*", "lutram": r"RAM\d+[MSDX]\w*", "srl": r"SRL\w+",
         "muxf": r"MUXF[789]"}


class Xilinx(Estimate):
    """The Xilinx 7 series and UltraScale+ through Yosys ``synth_xilinx``, synthesis alone."""

    family = "xilinx"
    title = "Xilinx"
    devices = DEVICES
    packages = PACKAGES
    device_packages = DEVICE_PACKAGES
    default_device = "xc7a35t"
    default_package = "cpg236"
    synth_pass = "synth_xilinx"
    capacity = CAPACITY
    dsp = DspShape(25, 18, signed=True)
    cell_models = ("xilinx/cells_sim.v",)
    labels = {"lut": "LUT", "carry": "CARRY", "ff": "FF", "dsp": "DSP48", "bram": "RAMB36"}
    lut_kinds = ("LUT",)
    # A CARRY4 / CARRY8 sits beside the slice's LUTs.
    carry_luts = 0
    cells_note = "LUT1-6, CARRY4/CARRY8 carry cells, FD*E flip-flops, DSP48E1/DSP48E2 slices, RAMB36/RAMB18 block RAMs"

    def synth_commands(self, top, netlist=None, device=None):
        family = FAMILY[device or self.default_device]
        return [f"synth_xilinx -family {family} -top {top}" + (f" -json {netlist}" if netlist else "")]

    def native_cells(self, cells_by_type):
        return count_cells(cells_by_type, CELLS)

    def normalise(self, native):
        # A RAMB18 is half a RAMB36.
        return resource_record(native, lut=native["lut"], carry=native["carry"], ff=native["ff"], dsp=native["dsp"],
                               bram=native["ramb36"] + (native["ramb18"] + 1) // 2)


#: The family's target (the registry, ``tools/targets/__init__.py``, finds it here).
TARGET = Xilinx()
