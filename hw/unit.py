"""The pipelined specular unit as an Amaranth component, for every structure.

``docs/pipeline.md`` describes the stages, the handshake, the reset and the
pruning. This module holds the component (:class:`SpecularUnit`) and the
payload layouts of its streams; what it builds, and the :class:`Pipeline`
record of it, is ``hw/pipeline.py``; the arithmetic is ``hw/datapath.py``
(written once) and where its registers go is ``hw/schedule.py``.
"""

from amaranth.hdl import Module, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from .cost import plan_scene
from .pipeline import UnitPorts, build_unit, material_width, pipeline

__all__ = ["SpecularUnit", "input_layout", "output_layout"]


def input_layout(spec):
    """The payload of the unit's input stream: ``x``, then ``material`` (only
    with more than one material), then ``user`` (only with user bits), from
    bit 0 up."""
    fields = {"x": unsigned(spec.cfg.x.width)}
    if len(spec.rom) > 1:
        fields["material"] = unsigned(material_width(spec.rom))
    if spec.user_bits:
        fields["user"] = unsigned(spec.user_bits)
    return data.StructLayout(fields)


def output_layout(spec):
    """The payload of the unit's output stream: ``y``, then ``user`` (only with user bits)."""
    fields = {"y": unsigned(spec.cfg.out.width)}
    if spec.user_bits:
        fields["user"] = unsigned(spec.user_bits)
    return data.StructLayout(fields)


class SpecularUnit(wiring.Component):
    """The specular unit: the configured structure's ``y`` (clamped to
    [0, 1], 0 below the cutoff), fully pipelined, one result per clock.

    Parameters
    ----------
    spec : UnitSpec
        The unit, whole (:class:`~cubispec.model.unit.UnitSpec`):

        * ``cfg``: every width and rounding step, and the structure
          (``direct``, ``horner``, ``shifted`` or ``exact``);
        * ``rom``: the materials' codes. With one material there is no ROM
          and no ``i_material`` port: the codes are constants;
        * ``multiplier_stages``: with the ``levels`` schedule (0 .. 3), the
          register ranks after each multiplier level; 0 makes the whole
          datapath combinational between the input and output registers.
          At :data:`~cubispec.model.unit.TIMED_STAGES` (4), the ``timed``
          schedule: every multiplier split into DSP-sized limb products
          registered at the DSP, at most one carry chain per rank
          (``docs/pipeline.md``);
        * ``prune``: leave out what the configuration and the ROM prove can
          never change an output (:attr:`~cubispec.hw.pipeline.Pipeline.pruned`); the outputs are
          the same either way. ``False`` builds the generic unit of the
          structure.

    Members
    -------
    i : In(stream.Signature(input_layout(spec)))
        The input stream. Its payload holds ``x`` (codes above 1.0 saturate
        to 1.0), ``material`` (the ROM index, only with more than one
        material; it must be below the number of materials) and ``user``
        (only with ``spec.user_bits``). ``i.ready`` is
        ``(~o.valid | o.ready) & ~rst``: low while the output is stalled and
        during reset.
    o : Out(stream.Signature(output_layout(spec)))
        The output stream: ``y``, the golden model's output code for the
        input accepted :attr:`latency` enabled clock cycles earlier (0 after
        reset), and that input's ``user`` bits. ``o.valid`` is low during
        reset; ``o.payload`` holds while ``o.valid & ~o.ready``.

    Both are :mod:`amaranth.lib.stream` interfaces: ``wiring.connect`` joins
    them to a user's streams and FIFOs of the same payload shape.
    ``docs/pipeline.md`` describes the ranks, the handshake and the reset;
    ``docs/integration.md`` shows the unit inside a user's design.
    """

    def __init__(self, spec):
        self._pipeline = pipeline(spec)
        self._spec = spec
        super().__init__({"i": In(stream.Signature(input_layout(spec))),
                          "o": Out(stream.Signature(output_layout(spec)))})

    @classmethod
    def from_scene(cls, scene):
        """The unit of a scene file (or :class:`~cubispec.model.scene.Scene`),
        with its depth, user bits, pruning and widths (those its ``[budget]``
        chooses, when it gives one): :func:`cubispec.hw.cost.plan_scene`."""
        return cls(plan_scene(scene).unit)

    # -- facts ---------------------------------------------------------------
    @property
    def spec(self):
        """The :class:`~cubispec.model.unit.UnitSpec` this unit was built from."""
        return self._spec

    @property
    def cfg(self):
        return self._spec.cfg

    @property
    def rom(self):
        return self._spec.rom

    @property
    def prune(self):
        return self._spec.prune

    @property
    def pipeline(self):
        """The :class:`~cubispec.hw.pipeline.Pipeline` of this unit."""
        return self._pipeline

    @property
    def pruned(self):
        """What was left out (:attr:`~cubispec.hw.pipeline.Pipeline.pruned`)."""
        return self._pipeline.pruned

    @property
    def multiplier_stages(self):
        return self._pipeline.multiplier_stages

    @property
    def user_bits(self):
        """Sideband bits carried beside each value (``spec.user_bits``)."""
        return self._spec.user_bits

    @property
    def has_rom(self):
        """Whether the unit selects a material (more than one material)."""
        return self._pipeline.has_rom

    @property
    def stages(self):
        """The register ranks from input to output, as :class:`~cubispec.hw.schedule.RegisterStage`."""
        return self._pipeline.stages

    @property
    def latency(self):
        """Enabled clock cycles from accepting an input to presenting its
        result: the number of register ranks on the path (``2 + 3 *
        multiplier_stages`` for ``direct``, ``horner`` and ``shifted``;
        ``2 + multiplier_stages`` for ``exact`` with a square, 2 without;
        for the timing-driven pipeline, ``multiplier_stages = 4``, the count
        of ``docs/pipeline.md``, e.g. 19 for the default scene)."""
        return self._pipeline.latency

    @property
    def multipliers(self):
        """The multipliers, as :class:`~cubispec.hw.schedule.Multiplier`."""
        return self._pipeline.multipliers

    @property
    def register_bits(self):
        """Flip-flops of the pipeline, valid bits and the ROM read register included."""
        return self._pipeline.register_bits

    @property
    def rom_bits(self):
        """Bits of coefficient ROM (0 for one material)."""
        return self._pipeline.rom_bits

    def cost(self):
        """A JSON-ready summary of the pipeline (:meth:`~cubispec.hw.pipeline.Pipeline.as_dict`)."""
        return self._pipeline.as_dict()

    # -- circuit -------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        pay = self.i.payload
        ports = UnitPorts(i_valid=self.i.valid, i_ready=self.i.ready, i_x=pay.x,
                          i_material=pay.material if self.has_rom else None,
                          i_user=pay.user if self.user_bits else None, o_valid=self.o.valid,
                          o_ready=self.o.ready, o_y=Signal(self.cfg.out.width, name="o_y"),
                          o_user=self.o.payload.user if self.user_bits else None)
        # Amaranth's simulator (platform None) runs the primitives' behaviour.
        build_unit(m, self._spec, ports, primitive=platform is not None)
        m.d.comb += self.o.payload.y.eq(ports.o_y)
        return m
