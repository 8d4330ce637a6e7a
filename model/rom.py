"""The coefficient ROM: per material the codes ``a, b, c, cutoff``.

Word layout (LSB first): ``a`` in ``cfg.a.width`` bits (two's complement),
then ``b``, then ``c``, then the unsigned ``cutoff`` code in ``cfg.x.width``
bits. The RTL unpacks the same fields from :meth:`Rom.field_slices`.
"""

from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

__all__ = ["MaterialCodes", "Rom"]


@dataclass(frozen=True)
class MaterialCodes:
    """One material's quantized codes.

    ``adjust`` is how many ulps of ``c`` were added so that ``x = 1.0`` gives
    exactly the full-scale output (0 when rounding already did).
    """

    name: str
    n: float
    a: int
    b: int
    c: int
    cutoff: int
    adjust: int = 0


@dataclass(frozen=True)
class Rom:
    """The scene's materials, in ROM index order, with the configuration
    whose formats they are coded in."""

    cfg: object
    materials: tuple

    def __post_init__(self):
        object.__setattr__(self, "materials", tuple(self.materials))
        if not self.materials:
            raise ConfigError("a ROM needs at least one material")
        for m in self.materials:
            for name in "abc":
                fmt = getattr(self.cfg, name)
                if not fmt.fits(getattr(m, name)):
                    raise ConfigError(f"material {m.name!r}: coefficient {name} code {getattr(m, name)} "
                                      f"does not fit {fmt!r}")
            if not 0 <= m.cutoff <= self.cfg.x_sat.one:
                raise ConfigError(f"material {m.name!r}: cutoff code {m.cutoff} outside the input range")

    def __len__(self):
        return len(self.materials)

    def codes(self, index):
        return self.materials[index]

    def table(self):
        """int64 array ``[material, (a, b, c, cutoff)]``."""
        return np.array([[m.a, m.b, m.c, m.cutoff] for m in self.materials], dtype=np.int64)

    def field_slices(self):
        """``{field: (lsb, width)}`` of a ROM word."""
        out, lsb = {}, 0
        for name, width in (("a", self.cfg.a.width), ("b", self.cfg.b.width),
                            ("c", self.cfg.c.width), ("cutoff", self.cutoff_width)):
            out[name] = (lsb, width)
            lsb += width
        return out

    @property
    def cutoff_width(self):
        return self.cfg.x_sat.width

    @property
    def word_width(self):
        return sum(w for _, w in self.field_slices().values())

    def words(self):
        """The packed ROM words, as Python ints."""
        words = []
        for m in self.materials:
            word = 0
            for name, (lsb, width) in self.field_slices().items():
                word |= (getattr(m, name) & ((1 << width) - 1)) << lsb
            words.append(word)
        return words

    @property
    def bits(self):
        """ROM size in bits (0 for one material: its words are constants)."""
        return 0 if len(self) == 1 else len(self) * self.word_width

    def dump(self):
        """A readable listing: one line per word, fields decoded."""
        digits = (self.word_width + 3) // 4
        lines = [f"# ROM {len(self)} x {self.word_width} bits; fields (lsb, width): "
                 + ", ".join(f"{k}{v}" for k, v in self.field_slices().items())]
        for i, (m, w) in enumerate(zip(self.materials, self.words())):
            lines.append(f"{i:3d}  {w:0{digits}x}  {m.name:<12} n={m.n:<8g} a={m.a} b={m.b} "
                         f"c={m.c} cutoff={m.cutoff}" + (f" (c adjusted {m.adjust:+d})" if m.adjust else ""))
        return "\n".join(lines)
