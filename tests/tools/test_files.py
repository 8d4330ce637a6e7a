"""tools/files.py: files that appear whole, and the one cache root and keys."""

import hashlib
import json
import os
import stat

import pytest

from cubispec.tools.files import cache_root, content_key, parts_key, replace_dir, write_atomic


def test_write_atomic_replaces_whole_and_honours_the_umask(tmp_path):
    p = tmp_path / "out.json"
    p.write_text("old")
    old = os.umask(0o022)
    try:
        write_atomic(p, "new")
    finally:
        os.umask(old)
    assert p.read_text() == "new"
    assert stat.S_IMODE(p.stat().st_mode) == 0o644          # not mkstemp's 0600
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out.json"]


def test_write_atomic_leaves_nothing_on_failure(tmp_path):
    with pytest.raises(TypeError):
        write_atomic(tmp_path / "x", 42)
    assert list(tmp_path.iterdir()) == []


def test_replace_dir_swaps_the_whole_set(tmp_path):
    d = tmp_path / "rtl"
    replace_dir(d, {"a.v": "1", "b.json": "2"})
    assert sorted(x.name for x in d.iterdir()) == ["a.v", "b.json"]
    replace_dir(d, {"a.v": "3"})
    assert sorted(x.name for x in d.iterdir()) == ["a.v"] and (d / "a.v").read_text() == "3"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["rtl"]           # no temporary left


def test_replace_dir_keeps_the_previous_set_on_failure(tmp_path):
    d = tmp_path / "rtl"
    replace_dir(d, {"a.v": "1"})
    with pytest.raises(TypeError):
        replace_dir(d, {"a.v": "2", "b": object()})
    assert (d / "a.v").read_text() == "1" and sorted(x.name for x in tmp_path.iterdir()) == ["rtl"]


def test_cache_root(monkeypatch, tmp_path):
    monkeypatch.setenv("CUBISPEC_CACHE", str(tmp_path / "c"))
    assert cache_root() == tmp_path / "c"
    monkeypatch.delenv("CUBISPEC_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert cache_root() == tmp_path / "x" / "cubispec"


def test_keys():
    obj = {"b": 1, "a": [2, "x"]}
    want = hashlib.sha256(b'{"a": [2, "x"], "b": 1}').hexdigest()[:32]
    assert content_key(obj) == want == content_key(json.loads(json.dumps(obj)))
    assert content_key(b"raw", 8) == hashlib.sha256(b"raw").hexdigest()[:8]
    assert parts_key("ab", "c") != parts_key("a", "bc")
    assert parts_key("ab", b"c") == parts_key(b"ab", "c") and len(parts_key("x")) == 20
