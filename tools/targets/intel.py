"""The Intel (Altera) Cyclone V: an estimate target (synthesis alone).

Yosys ``synth_intel_alm -family cyclonev`` maps products to
MISTRAL_MUL18X18 / MUL9X9 / MUL27X27 cells of the variable-precision DSP
blocks. No open place and route for it is on PyPI, so the flow stops after
synthesis and every output says :data:`~cubispec.tools.targets.base.ESTIMATE`;
Quartus places and times the portable Verilog (docs/integration.md).
"""

import math

from ._cells import count_cells
from ._estimate import Estimate
from .base import Capacity, DspShape, resource_record

__all__ = ["DEVICES", "PACKAGES", "CAPACITY", "CELLS", "Intel", "TARGET"]


#: Devices: the Cyclone V E A4 (5CEBA4).
DEVICES = ("5CEBA4",)

PACKAGES = ("F23",)


#: The Cyclone V device overview (CV-51001): 18480 ALMs of two ALUTs and four
#: registers each, 66 variable-precision DSP blocks of two 18 x 18
#: multipliers, 308 M10K blocks of 10 kbit.
CAPACITY = {"5CEBA4": Capacity(lut=36960, ff=73920, dsp=132, bram=308, bram_bits=10240)}


#: Native count keys and the Yosys cell types (regular expressions) each counts.
CELLS = {"alut": r"MISTRAL_ALUT\d|MISTRAL_NOT", "arith": r"MISTRAL_ALUT_ARITH", "ff": r"MISTRAL_FF",
         "mul9x9": r"MISTRAL_MUL9X9", "mul18x18": r"MISTRAL_MUL18X18", "mul27x27": r"MISTRAL_MUL27X27",
         "m10k": r"MISTRAL_M10K", "mlab": r"MISTRAL_MLAB"}


class Intel(Estimate):
    """The Cyclone V through Yosys ``synth_intel_alm``, synthesis alone."""

    family = "intel"
    title = "Cyclone V"
    devices = DEVICES
    packages = PACKAGES
    default_device = "5CEBA4"
    default_package = "F23"
    synth_pass = "synth_intel_alm"
    capacity = CAPACITY
    dsp = DspShape(18, 18, signed=True)
    # Yosys' intel_alm/common/*_sim.v model the ALM cells; the DSP cells are
    # modelled in intel_alm/common/dsp_sim.v.
    cell_models = ("intel_alm/common/alm_sim.v", "intel_alm/common/dff_sim.v", "intel_alm/common/dsp_sim.v",
                   "intel_alm/common/misc_sim.v")
    labels = {"lut": "ALUT", "carry": "ARITH", "ff": "FF", "dsp": "MUL18X18", "bram": "M10K"}
    lut_kinds = ("ALUT",)
    # An arithmetic ALUT is one ALUT with its carry.
    carry_luts = 1
    cells_note = ("MISTRAL_ALUT LUTs, MISTRAL_ALUT_ARITH adder ALUTs, MISTRAL_FF registers, MISTRAL_MUL* "
                  "multipliers (18 x 18 halves of a DSP block), M10K block RAMs")

    def synth_commands(self, top, netlist=None, device=None):
        # synth_intel_alm has no -json of its own.
        return [f"synth_intel_alm -family cyclonev -top {top}", *([f"write_json {netlist}"] if netlist else [])]

    def native_cells(self, cells_by_type):
        return count_cells(cells_by_type, CELLS)

    def normalise(self, native):
        # In 18 x 18 halves of a DSP block: a block holds two 18 x 18, three
        # 9 x 9 or one 27 x 27.
        dsp = native["mul18x18"] + 2 * native["mul27x27"] + math.ceil(2 * native["mul9x9"] / 3)
        return resource_record(native, lut=native["alut"], carry=native["arith"], ff=native["ff"], dsp=dsp,
                               bram=native["m10k"])


#: The family's target (the registry, ``tools/targets/__init__.py``, finds it here).
TARGET = Intel()
