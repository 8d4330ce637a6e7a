"""The circuits: the specular unit as an Amaranth component
(:class:`SpecularUnit`), its Verilog and manifest, its cost and testbench."""

from .unit import SpecularUnit

__all__ = ["SpecularUnit"]
