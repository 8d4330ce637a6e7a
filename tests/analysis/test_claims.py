"""The paper's claims: the committed document is the code's output, and the verdicts
agree with the SUMMARY's independent re-derivation."""

import pytest

from cubispec.analysis.claims import METRICS, paper_claims, render_markdown
from cubispec.model.errors import ConfigError
from util import check_generated



@pytest.fixture(scope="module")
def claims():
    return paper_claims()


def _claim(claims, cid):
    (c,) = [c for c in claims["claims"] if c["id"] == cid]
    return c


def test_doc_is_generated(claims):
    check_generated("docs/paper-claims.md", lambda: render_markdown(claims))


def test_accuracy_claims_hold_at_45(claims):
    # SUMMARY: epicentre 2.69 % / 0.0192, blooming 0.0915: all within the paper's bounds
    for cid, value in (("epicentre_rel", 0.0269), ("epicentre_abs", 0.0192),
                       ("blooming_abs", 0.0915)):
        c = _claim(claims, cid)
        assert c["holds"] and c["verdict"] == "holds"
        assert c["measured"] == pytest.approx(value, abs=6e-5)


def test_monotone_decay_claim_fails(claims):
    # SUMMARY: variant 1 is not monotone on [l, 1] for n >= 8 (a dip below G before l)
    c = _claim(claims, "blooming_monotone")
    assert not c["holds"] and c["verdict"] == "does not hold"
    assert c["measured"] < claims["g"]
    assert claims["cubic"]["l"] < c["dip_x"] < claims["cubic"]["r"]


def test_seventeen_is_not_reproduced_at_45(claims):
    c = _claim(claims, "seventeen")
    assert not c["holds"] and claims["about_17"] == []
    r = claims["ratios"][45.0]
    # SUMMARY: max abs ~2x, mean abs ~11x, RMS ~4.5x, MSE ~20x, MSE in the angle ~15x
    assert r["max_abs"]["ratio"] == pytest.approx(2.0, abs=0.25)
    assert r["mean_abs_x"]["ratio"] == pytest.approx(11.0, abs=0.5)
    assert r["rms_x"]["ratio"] == pytest.approx(4.5, abs=0.25)
    assert r["mse_x"]["ratio"] == pytest.approx(20.0, abs=1.0)
    assert r["mse_angle"]["ratio"] == pytest.approx(15.0, abs=0.5)
    # Schlick's own epicentre max relative error: 17.75 %
    assert claims["schlick_epicentre_rel"] == pytest.approx(0.1775, abs=5e-5)
    # MSE is RMS squared, for both
    for m in ("x", "angle"):
        assert r[f"mse_{m}"]["cubic"] == pytest.approx(r[f"rms_{m}"]["cubic"] ** 2, rel=1e-12)


def test_ratios_at_100(claims):
    r = claims["ratios"][100.0]
    assert set(r) == {m[0] for m in METRICS}
    assert r["mean_abs_x"]["ratio"] == pytest.approx(13.0, abs=0.5)    # SUMMARY: 13x


def test_crossings_are_where_the_ratio_is_17(claims):
    from cubispec.analysis.claims import _measure
    hits = claims["crossings"]["mean_abs_x"]
    assert len(hits) == 1
    assert _measure(hits[0], {"mean_abs_x"})[0]["mean_abs_x"]["ratio"] == pytest.approx(17, abs=0.2)
    assert claims["crossings"]["max_abs"] == []


def test_bad_n():
    with pytest.raises(ConfigError, match="^n must be"):
        paper_claims(0.5)
