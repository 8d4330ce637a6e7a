"""The vendor primitives of a unit, and the simulation models they need.

A unit with ``dsp = "<family>"`` (:data:`cubispec.model.unit.INFERRED` for
none) writes each limb product of the timed schedule as that family's
multiplier primitive (:class:`~cubispec.tools.targets.base.VendorDsp`, from the
target registry). Synthesis takes the vendor's cell; a simulator needs the
primitive's behavioural model beside the unit's Verilog (:func:`sim_models`).
"""

from cubispec.tools.targets import vendor_dsp

__all__ = ["sim_models", "with_sim_model"]


def sim_models(spec):
    """``{file name: text}`` of the models a simulator needs beside the unit
    ``spec``'s own Verilog: its primitive's model when it instantiates one,
    else none. A ``dsp`` no family provides is a :class:`ValueError`
    (:func:`~cubispec.tools.targets.vendor_dsp`; scenes are checked when planned)."""
    vendor = vendor_dsp(spec.dsp)
    return {} if vendor is None else {vendor.sim_model_file: vendor.sim_model}


def with_sim_model(spec, verilog):
    """``verilog`` (the unit ``spec``'s text) with its :func:`sim_models`
    after it: what a simulator compiles."""
    return "\n".join((verilog, *sim_models(spec).values()))
