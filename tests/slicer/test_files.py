"""Output files are written whole or not at all, readable as a new file would be."""

from __future__ import annotations

import os
import stat

import pytest

from slicer.files import atomic_file, write_atomic


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_written_files_get_the_mode_open_would_give(tmp_path, mask):
    old = os.umask(mask)
    try:
        write_atomic(tmp_path / "a.gcode", "G28\n")
        write_atomic(tmp_path / "b.stl", b"\x00" * 84)
    finally:
        os.umask(old)
    for name in ("a.gcode", "b.stl"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~mask


def test_text_is_utf8_with_unix_line_ends(tmp_path):
    write_atomic(tmp_path / "t.gcode", "; µm\nG1 X1\n")
    assert (tmp_path / "t.gcode").read_bytes() == "; µm\nG1 X1\n".encode()


def test_a_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.gcode"
    target.write_text("old\n")
    with pytest.raises(RuntimeError, match="disk full"):
        with atomic_file(target, "w", encoding="utf-8") as f:
            f.write("half of the new")
            raise RuntimeError("disk full")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.gcode"]


def test_a_missing_folder_is_an_oserror_and_writes_nothing(tmp_path):
    with pytest.raises(OSError):
        write_atomic(tmp_path / "no" / "such.gcode", "G28\n")
    assert list(tmp_path.iterdir()) == []
