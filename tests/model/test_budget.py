"""[budget] terms (model/budget.py): what each spelling means, and one clear error per bad one."""

import pytest

from cubispec.model.budget import has_budget, parse_budget, parse_term
from cubispec.model.errors import ConfigError


@pytest.mark.parametrize("key, value, ulp, fit_error, want", [
    ("total_abs", 0.01, 2 ** -16, 0.1, 0.01),
    ("total_abs", "4 ulp", 2 ** -16, 0.1, 4 * 2 ** -16),
    ("total_abs", "fit + 2 ulp", 2 ** -8, 0.1, 0.1 + 2 * 2 ** -8),
    ("total_abs", "fit", 2 ** -8, 0.25, 0.25),
    ("epicentre_rel", "3.5 %", 2 ** -16, 0.02, 0.035),
    ("epicentre_rel", "fit + 1 %", 2 ** -16, 0.02, 0.03),
])
def test_thresholds(key, value, ulp, fit_error, want):
    assert parse_term(key, value).threshold(ulp, fit_error) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("key, value, needle", [
    ("total_abs", -1, "finite positive number"),
    ("total_abs", True, "not True"),
    ("total_abs", "3 %", "absolute error"),
    ("epicentre_rel", "2 ulp", "relative error"),
    ("total_abs", "lots", "'none', a positive number"),
    ("nope", 1, "unknown budget metric 'nope'"),
])
def test_bad_terms(key, value, needle):
    with pytest.raises(ConfigError, match=needle):
        parse_term(key, value)


def test_none_and_tables():
    assert parse_term("total_abs", "none") is None
    assert set(parse_budget({"total_abs": "fit + 1 ulp", "blooming_abs": "none"})) == {"total_abs"}
    assert has_budget({"total_abs": 0.1}) and not has_budget({"total_abs": "none"}) and not has_budget(None)
