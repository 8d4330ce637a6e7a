"""Writing results: JSON without numpy types or NaN, progress lines on stderr
(files that appear whole: :func:`cubispec.tools.files.write_atomic`)."""

import json
import math
import sys

import numpy as np

__all__ = ["jsonable", "dumps", "progress", "quiet"]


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


def progress(msg):
    """One progress line on stderr (stdout stays for results).

    The one progress callback that prints: every ``progress`` parameter of
    cubispec is a ``progress(message)`` like this one, and ``None`` there
    means silent. A callback of counts, ``(done, total)``, is a ``counter``
    (:class:`cubispec.cli.common.Counter`).
    """
    print(f"[cubispec] {msg}", file=sys.stderr, flush=True)


def quiet(msg):
    """A progress callback that prints nothing (as ``progress=None`` does),
    for a default that must be callable."""
