"""Atomic output: the final name holds a whole file or nothing new."""

import os
import stat

import pytest

from sloshsim._io import atomic_path


def test_written_file_has_the_mode_of_a_plain_open(tmp_path):
    mask = os.umask(0o022)
    try:
        with atomic_path(tmp_path / "out.csv") as tmp:
            tmp.write_text("a,b\n")
        plain = tmp_path / "plain.csv"
        plain.write_text("a,b\n")
    finally:
        os.umask(mask)
    mode = stat.S_IMODE((tmp_path / "out.csv").stat().st_mode)
    assert mode == stat.S_IMODE(plain.stat().st_mode) == 0o644


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.npz"
    target.write_bytes(b"finished results")
    with pytest.raises(RuntimeError, match="killed"):
        with atomic_path(target) as tmp:
            assert tmp.suffix == ".npz" and tmp.parent == tmp_path
            tmp.write_bytes(b"half")
            raise RuntimeError("killed")
    assert target.read_bytes() == b"finished results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz"]


def test_missing_folder_is_made(tmp_path):
    with atomic_path(tmp_path / "a" / "b" / "out.png", suffix=".png") as tmp:
        tmp.write_bytes(b"x")
    assert (tmp_path / "a" / "b" / "out.png").read_bytes() == b"x"
