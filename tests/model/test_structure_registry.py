"""The structure registry (``model/structures/``) and the contract every structure keeps.

* The registry: its names and order, the selectable ones, the refusal of
  unknown names (the one message), the automatic resolution to ``exact``.
* Every registered structure implements the :class:`Structure` contract: no
  abstract method left, attributes of the documented kinds, a section of
  ``docs/fixed-point.md`` that exists, ROM fields, formats and summaries that
  agree with one another.
* Every structure's arithmetic three ways on random configurations and codes:
  its numpy path (int64, and object arrays of Python ints), its exact path
  (Python ints), and an exact rational model written from
  ``docs/fixed-point.md`` alone (``Spec``, ``Doc`` of ``tests/util.py``),
  which also re-derives the ROM codes.

(Named ``test_structure_registry``: pytest's default import mode needs test
module names unique across folders, and ``tests/hw/test_structures.py`` exists.)
"""

import re
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from cubispec.model import structures
from cubispec.model.datapath import ALL_STRUCTURES, STRUCTURES, DatapathConfig, Step
from cubispec.model.errors import ConfigError
from cubispec.model.fit import fit
from cubispec.model.fixedpoint import Format
from cubispec.model.golden import PRUNABLE, check_int64, evaluate, evaluate_exact
from cubispec.model.quantize import build_rom, coefficient_formats, resolve_structure
from cubispec.model.structures import NAMES, REGISTRY, SEARCHED, SELECTABLE, Structure, get
from util import ROOT, Doc, Spec

UQ = lambda i, f: Format(False, i, f)  # noqa: E731

#: The independent model of each structure (docs/fixed-point.md, one section
#: each). A structure added to the registry fails here until it has one.
ORACLES = {"direct": Spec, "horner": Doc, "shifted": Doc, "exact": Doc}

#: The structures whose independent model lives in a test module of their own
#: (their codes are per segment, which Spec and Doc do not derive): the
#: segmented structure's is tests/model/test_segmented.py (``reference``,
#: from docs/fixed-point.md in Fractions, on every code of small units).
OWN_ORACLES = {"segmented": "tests/model/test_segmented.py"}


# =============================================================================
# The registry
# =============================================================================

def test_registry_names_and_order():
    # the order the scene reference, the CLI and the reports show them in
    assert NAMES == ("direct", "horner", "shifted", "exact", "segmented") == tuple(REGISTRY)
    assert SELECTABLE == ("direct", "horner", "shifted", "segmented")
    assert all(REGISTRY[n].name == n for n in NAMES)
    # the names model.datapath exports are the registry's, not a copy
    assert STRUCTURES == SEARCHED == ("direct", "horner", "shifted") and ALL_STRUCTURES == NAMES
    assert set(ORACLES) | set(OWN_ORACLES) == set(NAMES) and not set(ORACLES) & set(OWN_ORACLES)
    assert all((ROOT / path).is_file() for path in OWN_ORACLES.values())


@pytest.mark.parametrize("bad", ["horner2", "", "Direct", " direct", None, 3, ("direct",), ["direct"]])
def test_unknown_names_are_refused(bad):
    message = f"structure must be one of direct, horner, shifted, exact, segmented, not {bad!r}"
    with pytest.raises(ConfigError) as e:
        get(bad)
    assert str(e.value) == message
    with pytest.raises(ConfigError) as e:
        DatapathConfig(structure=bad)
    assert str(e.value) == message


def test_get_and_the_plugin_are_the_registered_object():
    for name in NAMES:
        assert get(name) is REGISTRY[name] is DatapathConfig(structure=name).plugin
    # a plug-in is chosen by name only: equal configurations share it
    assert DatapathConfig(structure="horner").plugin is DatapathConfig(structure="horner").plugin


def test_exact_is_resolved_not_selected():
    one, two, three = fit(1), fit(2), fit(3)
    for name in SELECTABLE:
        cfg = DatapathConfig(structure=name)
        assert resolve_structure(cfg, [one, two]).structure == "exact"
        assert resolve_structure(cfg, [one, three]) is cfg
        assert resolve_structure(cfg, []) is cfg
        assert structures.resolve(cfg.plugin, [two]) is get("exact")
    exact = DatapathConfig(structure="exact")
    assert resolve_structure(exact, [one]) is exact
    assert not any(REGISTRY[n].takes_over([one]) for n in SELECTABLE)


# =============================================================================
# The contract
# =============================================================================

def _headings():
    """GitHub's anchors of the headings of docs/fixed-point.md."""
    text = (ROOT / "docs" / "fixed-point.md").read_text()
    out = set()
    for line in text.splitlines():
        m = re.match(r"^#+\s+(.*)$", line)
        if m:
            slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
            out.add(slug)
    return out


@pytest.mark.parametrize("name", NAMES)
def test_every_structure_implements_the_contract(name):
    s = get(name)
    assert isinstance(s, Structure) and s.name == name
    assert not type(s).__abstractmethods__
    for method in Structure.__abstractmethods__:
        assert getattr(type(s), method) is not getattr(Structure, method), method
    assert isinstance(s.selectable, bool) and isinstance(s.clamped, bool)
    assert s.selectable == (name in SELECTABLE)
    path, anchor = s.docs.split("#")
    assert path == "docs/fixed-point.md" and anchor in _headings(), s.docs
    assert isinstance(s.formula, str) and s.formula.startswith("y = ") and isinstance(s.title, str) and s.title
    assert s.level_names and all(isinstance(v, str) and v.isidentifier() for v in s.level_names)
    assert isinstance(s.prunable, frozenset) and "cutoff" in s.prunable and s.prunable <= set(PRUNABLE)
    # a clamp has two sides, and only a structure with a clamp can leave them out
    assert ({"clamp_low", "clamp_high"} <= s.prunable) == s.clamped
    assert repr(s) == f"<Structure {name}>"


@pytest.mark.parametrize("name", NAMES)
def test_contract_parts_agree(name):
    cfg = DatapathConfig(structure=name, x=UQ(1, 11), a=Format(True, 6, 10), b=Format(True, 6, 10),
                         c=Format(True, 6, 10), pa=Step(14), pb=Step(15), pc=Step(16), out=UQ(0, 12))
    s = cfg.plugin
    d = cfg.describe()
    assert list(d)[:3] == ["structure", "x", "x_saturates_to_one"] and d["structure"] == name
    assert (d["clamp"] == [0, 1]) == s.clamped and (d["clamp"] is None) == (not s.clamped)
    assert d["sum"] == repr(cfg.sum_format)
    # the summary's formats are formats the manifest lists
    listed = {v["format"] if isinstance(v, dict) else v for v in d.values()
              if isinstance(v, str) or (isinstance(v, dict) and "format" in v)}
    for fmt in re.findall(r"[US]Q\d+\.\d+", s.formats_text(cfg)):
        assert fmt in listed
    # ROM: every word has the cutoff in the input's saturated width; coefficients are signed
    fields = s.rom_fields(cfg)
    assert fields["cutoff"] == cfg.x_sat.width and all(isinstance(w, int) and w > 0 for w in fields.values())
    # raw bits: only a structure with a clamp has a sum to size
    raw = cfg.raw_bits()
    assert ("sum" in raw) == s.clamped
    assert all(isinstance(b, int) and b > 0 for b in raw.values())
    for n in "abc":
        assert cfg.product_format(n).signed


# =============================================================================
# numpy == exact == docs/fixed-point.md, every structure
# =============================================================================

@cache
def _cubic(n):
    return fit(n)


#: The n of the materials each structure is drawn with (exact: only n = 1, 2 exist).
MATERIALS = {"direct": (1, 3, 5, 45, 200), "horner": (1, 3, 5, 45, 200), "shifted": (1, 3, 5, 45, 200, 1000),
             "exact": (1, 2)}
mode = st.sampled_from(["floor", "half_up", "half_even"])


@st.composite
def random_unit(draw):
    name = draw(st.sampled_from(tuple(ORACLES)))
    x = draw(st.sampled_from([UQ(1, 15), UQ(1, 12), UQ(2, 12), UQ(1, 10), UQ(1, 22)]))
    out = UQ(draw(st.integers(0, 1)), draw(st.integers(6, 16)))
    kw = dict(structure=name, x=x, out=out, out_rounding=draw(mode), coef_rounding=draw(mode))
    for step in ("x2", "x3", "pa", "pb", "pc"):
        kw[step] = Step(draw(st.integers(4, 44)), draw(mode))   # past 30 bits: int64 too narrow for some
    coef_frac = draw(st.integers(4, 12))
    ns = draw(st.lists(st.sampled_from(MATERIALS[name]), min_size=1, max_size=3, unique=True))
    return kw, coef_frac, ns


def _sample(cfg, cutoff, k, rng):
    """Edge codes (the cutoff, 1.0, the largest code) and ``k`` random ones."""
    one = cfg.x_sat.one
    edges = {0, 1, cutoff - 1, cutoff, cutoff + 1, one - 1, one, one + 1, cfg.x.max_code}
    rand = rng.integers(0, cfg.x.max_code + 1, size=k).tolist() + rng.integers(max(0, cutoff - 32), one + 1,
                                                                               size=k).tolist()
    return sorted(c for c in edges | set(rand) if 0 <= c <= cfg.x.max_code)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_unit(), st.integers(0, 2**32 - 1))
def test_numpy_exact_and_docs_agree(drawn, seed):
    kw, coef_frac, ns = drawn
    name = kw["structure"]
    named = [(f"n{n}", _cubic(n)) for n in ns]
    base = DatapathConfig(**kw)
    cfg = base.replace(**coefficient_formats([cu for _, cu in named], coef_frac, base.coef_rounding,
                                             structure=name, x=base.x))
    oracle = ORACLES[name](cfg)
    try:
        rom = build_rom(cfg, named)
    except ConfigError as e:
        # the one refusal: no c within the adjust's cap reaches full scale (direct, horner)
        assert "full scale" in str(e) and name in ("direct", "horner"), e
        event(f"{name}: refused")
        return
    s = cfg.plugin
    try:
        check_int64(cfg)
        numpy_ok = True
    except ConfigError:
        numpy_ok = False
    event(f"{name}: {'numpy' if numpy_ok else 'exact only'}")
    rng = np.random.default_rng(seed)
    for i, (_, cu) in enumerate(named):
        m = rom.codes(i)
        # the ROM codes, re-derived from the page
        shift = (m.shift,) if isinstance(oracle, Doc) else ()     # Spec has no shift: the direct form
        assert (m.a, m.b, m.c, m.cutoff, m.adjust) + shift == oracle.codes(cu), (name, m)
        codes = _sample(cfg, m.cutoff, 20, rng)
        want = [oracle(x, m.a, m.b, m.c, m.cutoff, *shift) for x in codes]
        assert evaluate_exact(cfg, rom, i, codes) == want
        xs = np.minimum(np.array(codes, dtype=np.int64), cfg.x_sat.one)
        mat = np.full(xs.shape, i, dtype=np.int64)
        # the structure's numpy path on Python ints (object arrays) is its exact arithmetic too
        wide = s.numpy_y(cfg, rom, mat, xs.astype(object))
        assert [0 if v < m.cutoff else int(y) for v, y in zip(xs.tolist(), wide)] == want
        exact_sums = [s.exact_sum(cfg, m, v) for v in xs.tolist()]
        wide_sums = s.numpy_sum(cfg, rom, mat, xs.astype(object))
        if s.clamped:
            assert [int(v) for v in wide_sums] == exact_sums
        else:
            assert wide_sums is None and set(exact_sums) == {None}
        if numpy_ok:
            assert evaluate(cfg, rom, i, np.array(codes)).tolist() == want
            assert s.numpy_y(cfg, rom, mat, xs).tolist() == wide.tolist()
            if s.clamped:
                assert s.numpy_sum(cfg, rom, mat, xs).tolist() == exact_sums
