"""The coefficient ROM: per material the codes ``a, b, c, cutoff`` (and ``shift``).

The word's fields are the structure's (``cfg.plugin.rom_fields``,
``docs/fixed-point.md``, "ROM word"), LSB first:

* ``direct``, ``horner``: ``a`` in ``cfg.a.width`` bits (two's complement),
  then ``b``, then ``c``, then the unsigned ``cutoff`` code in
  ``cfg.x_sat.width`` bits.
* ``shifted``: the same (``a, b, c`` hold ``q3, q2, q1``), then the unsigned
  shift ``k`` (``max(1, bit_length(xf))`` bits).
* ``exact``: one ``square`` bit (1: ``y = x^2``, 0: ``y = x``), then ``cutoff``.

The RTL unpacks the same fields from :meth:`Rom.field_slices` (or, when it
stores only the fields that differ between materials, from :meth:`Rom.pack`).
"""

from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

__all__ = ["COEFFICIENTS", "MaterialCodes", "Rom"]


@dataclass(frozen=True)
class MaterialCodes:
    """One material's quantized codes.

    ``adjust`` is how many ulps of ``c`` were added so that ``x = 1.0`` gives
    exactly the full-scale output (0 when rounding already did). ``shift`` is
    the shifted structure's ``k`` (``z = (1 - x) 2^k``); 0 in the others.
    ``table`` holds the segmented structure's codes ``(a, b, c, d)`` per
    segment (``a, b, c`` are then 0); empty in the others.
    """

    name: str
    n: float
    a: int
    b: int
    c: int
    cutoff: int
    adjust: int = 0
    shift: int = 0
    table: tuple = ()


#: The coefficient fields of a ROM word that holds coefficients, coded in
#: two's complement; every other field is unsigned.
COEFFICIENTS = ("a", "b", "c")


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
        cfg = self.cfg
        for m in self.materials:
            for name in "abc":
                fmt = getattr(cfg, name)
                if not fmt.fits(getattr(m, name)):
                    raise ConfigError(f"material {m.name!r}: coefficient {name} code {getattr(m, name)} "
                                      f"does not fit {fmt!r}")
            one = cfg.x_sat.one
            if not 0 <= m.cutoff <= one:
                raise ConfigError(f"material {m.name!r}: cutoff code {m.cutoff} outside the input range")
            cfg.plugin.check_material(cfg, m)

    def __len__(self):
        return len(self.materials)

    def codes(self, index):
        return self.materials[index]

    def table(self):
        """int64 array ``[material, (a, b, c, cutoff)]``."""
        return np.array([[m.a, m.b, m.c, m.cutoff] for m in self.materials], dtype=np.int64)

    def field_value(self, m, name):
        """The code of field ``name`` of material ``m`` (a :class:`MaterialCodes`)."""
        return self.cfg.plugin.field_value(self.cfg, m, name)

    def column(self, name):
        """Array of field ``name`` (also ``shift``, ``square``) over the materials:
        int64, or Python ints (``dtype=object``) for codes wider than int64.
        Read-only: made once per ROM and field (the golden model asks for
        every column in every block it evaluates)."""
        columns = self.__dict__.setdefault("_columns", {})
        if name not in columns:
            values = [self.field_value(m, name) for m in self.materials]
            wide = any(not -(1 << 63) <= v < 1 << 63 for v in values)
            col = np.array(values, dtype=object if wide else np.int64)
            col.flags.writeable = False
            columns[name] = col
        return columns[name]

    def field_widths(self):
        """``{field: width}`` of a ROM word, in word order (LSB first)."""
        return self.cfg.plugin.rom_fields(self.cfg)

    def field_signs(self):
        """``{field: signed}`` of a ROM word (coefficients are two's complement)."""
        return {name: name in COEFFICIENTS for name in self.field_widths()}

    def field_slices(self):
        """``{field: (lsb, width)}`` of a ROM word."""
        return self.pack(tuple(self.field_widths()))[0]

    def pack(self, fields):
        """The ROM words restricted to ``fields`` (a subset, kept in word order).

        Returns ``(slices, words)``: ``{field: (lsb, width)}`` of the packed
        word and the packed words (Python ints), one per material.
        """
        widths = self.field_widths()
        unknown = set(fields) - set(widths)
        if unknown:
            raise ConfigError(f"no ROM field {sorted(unknown)[0]!r} (fields: {', '.join(widths)})")
        slices, lsb = {}, 0
        for name, width in widths.items():
            if name in fields:
                slices[name] = (lsb, width)
                lsb += width
        words = []
        for m in self.materials:
            word = 0
            for name, (lsb, width) in slices.items():
                word |= (self.field_value(m, name) & ((1 << width) - 1)) << lsb
            words.append(word)
        return slices, words

    @property
    def word_width(self):
        return sum(self.field_widths().values())

    def words(self):
        """The packed ROM words, as Python ints."""
        return self.pack(tuple(self.field_widths()))[1]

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
            codes = self.cfg.plugin.codes_text(self.cfg, m)
            lines.append(f"{i:3d}  {w:0{digits}x}  {m.name:<12} n={m.n:<8g} {codes}"
                         + (f" (c adjusted {m.adjust:+d})" if m.adjust else ""))
        return "\n".join(lines)
