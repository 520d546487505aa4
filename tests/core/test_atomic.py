"""Atomic writes never leave a half-written file behind."""

import gzip
import json
from pathlib import Path

import pytest

from fsenav.io.atomic import atomic_path, write_json_atomic, write_text_atomic


def test_failed_write_keeps_the_old_file(tmp_path: Path) -> None:
    """An exception while writing leaves the previous content and no temporary file."""
    target = tmp_path / "result.json"
    write_text_atomic(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]


def test_gz_suffix_writes_gzipped_json(tmp_path: Path) -> None:
    """A .json.gz path holds gzip-compressed JSON that reads back equal."""
    target = tmp_path / "split" / "val.json.gz"
    write_json_atomic(target, {"episodes": [1, 2]})
    assert json.loads(gzip.decompress(target.read_bytes())) == {"episodes": [1, 2]}


def test_written_files_get_the_usual_permissions(tmp_path: Path) -> None:
    """Atomic writes leave files readable by others under a 022 umask (not mkstemp's 0600)."""
    import os

    old = os.umask(0o022)
    try:
        target = tmp_path / "a.txt"
        write_text_atomic(target, "x")
    finally:
        os.umask(old)
    assert target.stat().st_mode & 0o777 == 0o644
