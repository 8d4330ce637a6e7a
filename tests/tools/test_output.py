"""JSON output (tools/output.py): numpy scalars become Python numbers, NaN becomes null."""

import json
import math

import numpy as np
import pytest

from cubispec.tools.output import dumps, jsonable, progress


def test_jsonable_and_dumps():
    data = {"i": np.int64(3), "f": np.float32(0.5), "b": np.bool_(True), "nan": float("nan"),
            "inf": np.float64(math.inf), "list": (np.int32(1), 2.5), 4: "key made a string"}
    out = jsonable(data)
    assert out == {"i": 3, "f": 0.5, "b": True, "nan": None, "inf": None, "list": [1, 2.5], "4": "key made a string"}
    assert type(out["i"]) is int and type(out["f"]) is float and type(out["b"]) is bool
    assert json.loads(dumps(data)) == out
    with pytest.raises(TypeError):
        dumps({"x": object()})


def test_progress_goes_to_stderr(capsys):
    progress("working")
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == "[cubispec] working\n"
