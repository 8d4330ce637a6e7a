"""Writing results: JSON without numpy types or NaN, files that appear whole,
progress lines on stderr."""

import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["jsonable", "dumps", "write_atomic", "progress"]


def jsonable(obj):
    """``obj`` with numpy scalars made Python ones and non-finite floats made
    ``None`` (a zone with no sample point has NaN errors; JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def dumps(obj):
    """Strict JSON text of ``obj`` (see :func:`jsonable`)."""
    return json.dumps(jsonable(obj), indent=2, allow_nan=False)


def write_atomic(path, data):
    """Write ``data`` (str or bytes) to ``path`` through a temporary file in
    the same directory and a rename: readers see the old file or the new one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def progress(msg):
    """One progress line on stderr (stdout stays for results)."""
    print(f"[cubispec] {msg}", file=sys.stderr, flush=True)
