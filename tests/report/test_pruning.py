"""Pruning removes cells: generic and pruned units of several scenes synthesised with Yosys
(generic synth -flatten, stat); docs/pruning.md is the generator's output."""

import pytest

from cubispec.report import pruning
from util import check_generated



@pytest.fixture(scope="module")
def res():
    return pruning.results()


@pytest.mark.parametrize("case", pruning.CASES, ids=lambda c: c.name)
def test_each_pruning_removes_cells(res, case):
    generic, pruned = res[case.name]
    assert generic.pruned == () and not generic.prune
    assert set(case.expect) <= set(pruned.pruned), pruned.pruned
    if case.removes_cells:
        assert pruned.cells < generic.cells, (case.name, generic.cells, pruned.cells)
    else:
        # only a comparator's register goes; Yosys's generic cells around the (identical) adder trees
        # of the constant products move by a few either way
        assert pruned.flip_flops < generic.flip_flops and abs(pruned.cells - generic.cells) <= 0.01 * generic.cells
    if not any(p in ("rom.a", "rom.b", "rom.c") for p in pruned.pruned):
        # a coefficient made constant turns its products into registered adder trees (more flip-flops,
        # fewer cells); every other pruning only removes registers
        assert pruned.flip_flops <= generic.flip_flops
    assert pruned.cells > 0 and pruned.flip_flops > 0


def test_one_material_against_a_two_entry_rom(res):
    one = res["one-material"][1]
    two_generic, two_pruned = res["two-entry-rom"]
    assert two_pruned.cells < two_generic.cells
    # At depth 4 every product by a constant is an adder tree, in both units:
    # one material, all of whose codes are constants, costs about what the
    # two-entry ROM with one field stored does (2898 against 2890 cells here).
    assert one.cells <= 1.02 * two_pruned.cells
    assert any(p.startswith("rom.") for p in two_pruned.pruned)


def test_exact_structure_for_n_1_and_2(res):
    assert res["exact-1-2"][1].structure == "exact"
    assert res["exact-1"][1].cells < res["exact-1-2"][1].cells      # no square at all


def test_doc_is_the_generators_output(res):
    check_generated("docs/pruning.md", lambda: pruning.doc_markdown(res))
