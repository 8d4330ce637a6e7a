"""Files that appear whole, and the one cache of cubispec.

* :func:`write_atomic`: a file through a temporary file and a rename.
* :func:`replace_dir`: a directory of files, swapped in by renaming
  directories (readers see the previous set or the new one).
* :func:`cache_root` and :func:`content_key`: every tool result cubispec
  keeps (synthesis runs, Verilator and cocotb builds) lives under one root,
  in a folder per kind, under a key hashed from everything that decides the
  result, tool versions included.
"""

import hashlib
import json
import os
import secrets
import shutil
import tempfile
from pathlib import Path

__all__ = ["write_atomic", "replace_dir", "cache_root", "content_key", "parts_key"]


def write_atomic(path, data):
    """Write ``data`` (str or bytes) to ``path`` through a temporary file in
    the same directory and a rename: readers see the old file or the new one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        # mkstemp makes the file 0600; a result is as readable as any file the user writes
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _fresh_dir(parent, prefix):
    """A new empty directory in ``parent`` (made with the default permissions)."""
    for _ in range(100):
        path = parent / f"{prefix}{secrets.token_hex(4)}"
        try:
            path.mkdir()
        except FileExistsError:
            continue
        return path
    raise OSError(f"cannot make a temporary directory in {str(parent)!r}")


def replace_dir(target, files):
    """Make ``target`` a directory holding exactly ``files`` (``{name: text}``).

    The files are written into a fresh directory beside ``target``, which is
    then renamed into place (the previous ``target``, if any, renamed away
    first and removed after), so ``target`` always holds the previous set,
    none, or the new set, never part of one. The caller decides whether an
    existing ``target`` may be replaced.
    """
    target = Path(target).resolve()
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = _fresh_dir(parent, f".{target.name}.tmp-")
    old = None
    committed = False
    try:
        for name, text in files.items():
            (tmp / name).write_text(text, encoding="utf-8")
        if target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o7777)
            old = _fresh_dir(parent, f".{target.name}.old-")
            os.rename(target, old / "previous")
        os.rename(tmp, target)
        committed = True
    finally:
        if not committed:
            shutil.rmtree(tmp, ignore_errors=True)
            if old is not None and (old / "previous").exists() and not target.exists():
                os.rename(old / "previous", target)    # put the previous set back
        if old is not None and (committed or not (old / "previous").exists()):
            shutil.rmtree(old, ignore_errors=True)


def cache_root():
    """``$CUBISPEC_CACHE``, else ``$XDG_CACHE_HOME/cubispec``, else
    ``~/.cache/cubispec``: the one root of every cached tool result."""
    if os.environ.get("CUBISPEC_CACHE"):
        return Path(os.environ["CUBISPEC_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "cubispec"


def content_key(obj, length=32):
    """A hex key of ``length`` digits for ``obj``: JSON data (hashed in its
    sorted-keys form) or bytes (hashed as they are)."""
    data = obj if isinstance(obj, bytes) else json.dumps(obj, sort_keys=True).encode()
    return hashlib.sha256(data).hexdigest()[:length]


def parts_key(*parts, length=20):
    """A hex key of ``length`` digits for a sequence of parts (bytes, or str
    taken as UTF-8), each length-prefixed so that no two sequences collide."""
    digest = hashlib.sha256()
    for part in parts:
        data = part.encode() if isinstance(part, str) else part
        digest.update(len(data).to_bytes(8, "little"))
        digest.update(data)
    return digest.hexdigest()[:length]
