"""The coefficient ROM (model/rom.py): word layout, packing and the listing,
checked against bit arithmetic written here."""

import pytest

from cubispec.model.errors import ConfigError
from cubispec.model.scene import parse_scene, plan

# 14 input bits: the fewest that give n = 1000's zones enough codes (model.scene.MIN_ZONE_CODES).
SCENE = ('[datapath]\ninput_bits = 14\n[[material]]\nname = "a"\nn = 45\n[[material]]\nname = "b"\nn = 1000\n'
         '[[material]]\nname = "c"\nn = 5\n')


@pytest.fixture(scope="module")
def rom():
    return plan(parse_scene(SCENE, "rom.toml")).rom


def _field(word, lsb, width, signed):
    v = (word >> lsb) & ((1 << width) - 1)
    return v - (1 << width) if signed and v >> (width - 1) else v


def test_fields_tile_the_word_lsb_first(rom):
    slices, widths = rom.field_slices(), rom.field_widths()
    assert list(slices) == ["a", "b", "c", "cutoff"]
    lsb = 0
    for name, (at, width) in slices.items():
        assert at == lsb and width == widths[name]
        lsb += width
    assert lsb == rom.word_width and rom.bits == len(rom) * rom.word_width


def test_words_decode_to_the_codes(rom):
    signs = rom.field_signs()
    for m, word in zip(rom.materials, rom.words()):
        assert 0 <= word < 1 << rom.word_width
        for name, (lsb, width) in rom.field_slices().items():
            assert _field(word, lsb, width, signs[name]) == getattr(m, name), (m.name, name)


def test_pack_keeps_the_chosen_fields_in_word_order(rom):
    slices, words = rom.pack(("cutoff", "b"))
    assert list(slices) == ["b", "cutoff"] and slices["b"][0] == 0
    for m, word in zip(rom.materials, words):
        assert _field(word, *slices["b"], True) == m.b
        assert _field(word, *slices["cutoff"], False) == m.cutoff
    with pytest.raises(ConfigError, match="no ROM field 'nope'"):
        rom.pack(("nope",))


def test_dump_lists_every_word(rom):
    lines = rom.dump().splitlines()
    assert lines[0].startswith(f"# ROM 3 x {rom.word_width} bits")
    for i, (m, word) in enumerate(zip(rom.materials, rom.words())):
        assert f"{word:0{(rom.word_width + 3) // 4}x}" in lines[i + 1] and m.name in lines[i + 1]
        assert f"a={m.a} b={m.b} c={m.c} cutoff={m.cutoff}" in lines[i + 1]
