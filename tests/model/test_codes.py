"""The edge input codes (model/codes.py): the one definition the RTL tests,
the stimulus and the stability study share."""

import pytest

from cubispec.model.codes import EDGE_ABOVE_ONE, edge_codes
from cubispec.model.scene import parse_scene, plan


def _plan(input_bits, n=45):
    return plan(parse_scene(f'[datapath]\ninput_bits = {input_bits}\n[[material]]\nname = "a"\nn = {n}\n'
                            '[[material]]\nname = "b"\nn = 1\n', "edges.toml"))


# At 6 bits every code above 1.0 is an edge code; n = 5 because n = 45 needs
# 9 input bits for its zones to hold enough codes (model.scene.MIN_ZONE_CODES).
@pytest.mark.parametrize("input_bits,n", [(6, 5), (9, 45), (16, 45)])
def test_edges_of_every_material(input_bits, n):
    p = _plan(input_bits, n)
    cfg, rom = p.cfg, p.rom
    one, top = 1 << (input_bits - 1), (1 << input_bits) - 1      # UQ1.(bits-1): 1.0 and the largest code
    for m in range(len(rom)):
        pairs = edge_codes(cfg, rom, m)
        codes = [c for c, _ in pairs]
        assert codes == sorted(set(codes)) and all(0 <= c <= top for c in codes)
        cut = rom.codes(m).cutoff
        must = {0, 1, cut - 1, cut, cut + 1, one - 1, one, one + 1, top} & set(range(top + 1))
        assert must <= set(codes), (m, sorted(must - set(codes)))
        above = [c for c in codes if c > one]
        if top - one <= EDGE_ABOVE_ONE:
            assert above == list(range(one + 1, top + 1))          # every code above 1.0
        else:
            assert EDGE_ABOVE_ONE // 2 <= len(above) <= EDGE_ABOVE_ONE
        assert dict(pairs)[top] == "largest code"
        assert dict(pairs)[one] == ("cutoff" if cut == one else "1.0")     # the first name of a code wins


def test_bad_material_index():
    p = _plan(9)
    with pytest.raises(ValueError, match="material must be a ROM index in 0 .. 1, not 2"):
        edge_codes(p.cfg, p.rom, 2)
