import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def run_cli(*args, stdin=None, cwd=None, timeout=600):
    """Run the installed CLI in a fresh interpreter, as a user would."""
    return subprocess.run([sys.executable, "-m", "cubispec.cli", *map(str, args)], input=stdin,
                          capture_output=True, text=True, cwd=cwd, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def root():
    return ROOT
