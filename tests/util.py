"""Helpers shared by the test modules."""

from pathlib import Path

import pytest

from cubispec.tools.versions import stale

ROOT = Path(__file__).resolve().parent.parent


def check_generated(rel, regenerate=None):
    """Fail unless the generated page ``rel`` (relative to the repository) was
    made with the installed tools and, when ``regenerate`` (a callable giving
    the generator's text now) is given, equals that text.

    A page made with other tools fails with one line that names the tool, both
    versions and ``make docs``: its numbers are never compared with another
    toolchain's.
    """
    text = (ROOT / rel).read_text(encoding="utf-8")
    why = stale(text, rel)
    if why:
        pytest.fail(why, pytrace=False)
    if regenerate is not None:
        assert text == regenerate(), f"{rel} is not its generator's output: regenerate it with 'make docs'"
