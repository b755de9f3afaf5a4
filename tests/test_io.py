"""Atomic output: the final name holds a whole file or nothing new."""

import os
import shutil
import stat
import tempfile
from pathlib import Path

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


# -- a set of files moved into place together -------------------------------------

from sloshsim._io import atomic_set  # noqa: E402


def test_set_is_moved_into_place_together(tmp_path):
    a, b = tmp_path / "run.csv", tmp_path / "run.json"
    with atomic_set(a, b) as (ta, tb):
        assert (ta.name, tb.name) == ("run.csv", "run.json") and ta.parent != tmp_path
        ta.write_text("new csv")
        tb.write_text("new json")
        assert not a.exists() and not b.exists()
    assert (a.read_text(), b.read_text()) == ("new csv", "new json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json"]


def test_set_failing_in_the_body_leaves_the_old_set(tmp_path):
    a, b = tmp_path / "run.csv", tmp_path / "run.json"
    a.write_text("old csv")
    b.write_text("old json")
    with pytest.raises(RuntimeError, match="plot failed"):
        with atomic_set(a, b) as (ta, tb):
            ta.write_text("new csv")
            raise RuntimeError("plot failed")
    assert (a.read_text(), b.read_text()) == ("old csv", "old json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json"]


def test_set_failing_leaves_no_folder_it_made(tmp_path):
    (tmp_path / "kept").mkdir()
    a, b = tmp_path / "new" / "deeper" / "run.csv", tmp_path / "kept" / "run.json"
    with pytest.raises(RuntimeError, match="plot failed"):
        with atomic_set(a, b) as (ta, tb):
            ta.write_text("new csv")
            raise RuntimeError("plot failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept"]  # a folder there before stays
    assert list((tmp_path / "kept").iterdir()) == []
    with atomic_set(a, b) as (ta, tb):
        ta.write_text("csv")
        tb.write_text("json")
    assert a.read_text() == "csv" and b.read_text() == "json"


def test_set_whose_second_rename_fails_restores_the_first_and_names_the_target(tmp_path, monkeypatch):
    a, b, c = tmp_path / "run.csv", tmp_path / "run.json", tmp_path / "run.png"
    a.write_text("old csv")  # b did not exist; c's rename fails
    real = os.replace

    def replace(src, dst):
        if str(dst) == str(c):
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match=r"cannot write '.*run\.png'") as info:
        with atomic_set(a, b, c) as temps:
            for t in temps:
                t.write_text("new")
    assert ".run." not in str(info.value)
    assert a.read_text() == "old csv" and not b.exists() and not c.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_single_file_failing_rename_names_the_target(tmp_path, monkeypatch):
    def replace(src, dst):
        raise OSError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match=r"cannot write '.*out\.csv'"):
        with atomic_path(tmp_path / "out.csv") as tmp:
            tmp.write_text("x")
    assert list(tmp_path.iterdir()) == []


# -- trajectory files that other tools read, and that fail clearly when damaged ---------

import csv  # noqa: E402
import zipfile  # noqa: E402

import numpy as np  # noqa: E402

from sloshsim import BauerModel, CylindricalTank, Harmonic, LiquidModel, Trajectory, reference  # noqa: E402

_FIELDS = ("t", "eta", "zeta", "eta_dot", "zeta_dot", "vertical", "force", "energy", "tank", "moment", "pitch")
_FIELDS += ("modes", "mode_vertical", "sphere_rate")


@pytest.fixture(scope="module")
def runs():
    tank = CylindricalTank(0.15, 0.3)
    one = BauerModel.from_tank(tank, gamma=0.01)
    two = LiquidModel.from_tank(tank, n_modes=2, gamma=0.01)
    ex = Harmonic.from_ratio(one, 0.9, 0.01)
    return [reference.simulate(m, ex, 0.3) for m in (one, two)]


@pytest.mark.parametrize("k", [0, 1], ids=["bauer", "two-modes"])
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_trajectory_round_trip_is_exact(tmp_path, runs, k, suffix):
    tr = runs[k]
    back = Trajectory.load(tr.save(tmp_path / f"run{suffix}"))
    for name in _FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name), err_msg=name)
    assert back.model == tr.model and back.engine == tr.engine


def test_trajectory_csv_columns_are_found_by_genfromtxt_and_dictreader(tmp_path, runs):
    tr = runs[1]
    path = tr.save(tmp_path / "run.csv")
    table = np.genfromtxt(path, delimiter=",", names=True, comments="#")
    assert table.dtype.names[:3] == ("t_s", "eta", "zeta") and "mode2_eta" in table.dtype.names
    np.testing.assert_array_equal(table["t_s"], tr.t)
    np.testing.assert_array_equal(table["force_y_N"], tr.force[:, 0])
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    assert len(rows) == len(tr)
    assert float(rows[-1]["eta"]) == tr.eta[-1] and float(rows[0]["mode2_zeta"]) == tr.modes[0, 1, 1]


def test_trajectory_csv_of_the_first_layout_still_loads(tmp_path, runs):
    tr = runs[1]
    lines = tr.save(tmp_path / "new.csv").read_text().splitlines()
    header, meta, body = lines[0], lines[1], lines[2:]
    assert meta.startswith("# sloshsim {")
    old = tmp_path / "old.csv"
    old.write_text("\n".join([meta, "# " + header, *body]) + "\n")  # metadata first, labels commented
    back = Trajectory.load(old)
    for name in _FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name), err_msg=name)


def _damaged(tmp_path: Path, runs, kind: str) -> Path:
    good_npz = runs[0].save(tmp_path / "good.npz")
    good_csv = runs[0].save(tmp_path / "good.csv")
    npz, csvp = tmp_path / "bad.npz", tmp_path / "bad.csv"
    if kind == "npz-truncated":
        npz.write_bytes(good_npz.read_bytes()[: good_npz.stat().st_size // 2])
    elif kind == "npz-empty":
        npz.write_bytes(b"")
    elif kind == "npz-random":
        npz.write_bytes(np.random.default_rng(0).bytes(4096))
    elif kind == "npz-no-metadata":
        with np.load(good_npz) as z:
            np.savez(npz, **{k: z[k] for k in z.files if k != "metadata"})
    elif kind == "npz-bad-json":
        with np.load(good_npz) as z:
            np.savez(npz, **{k: z[k] for k in z.files if k != "metadata"}, metadata=np.array("{not json"))
    elif kind == "npz-one-array":
        with open(npz, "wb") as fh:
            np.save(fh, np.zeros(3))
    elif kind == "npz-zip-of-text":
        with zipfile.ZipFile(npz, "w") as zf:
            zf.writestr("readme.txt", "hello")
    elif kind == "csv-bad-json":
        lines = good_csv.read_text().splitlines()
        csvp.write_text("\n".join([lines[0], "# sloshsim {broken", *lines[2:]]) + "\n")
    elif kind == "csv-other-format":
        csvp.write_text("a,b,c\n1,2,3\n")
    elif kind == "csv-cut-mid-row":
        text = good_csv.read_text()
        csvp.write_text(text[: len(text) - 20])
    elif kind == "csv-empty":
        csvp.write_text("")
    elif kind == "csv-missing-column":
        lines = good_csv.read_text().splitlines()
        csvp.write_text("\n".join([lines[0].replace("energy_J", "energy"), *lines[1:]]) + "\n")
    return npz if kind.startswith("npz") else csvp


@pytest.mark.parametrize(
    ("kind", "what"),
    [
        ("npz-truncated", "truncated or damaged"),
        ("npz-empty", "the file is empty"),
        ("npz-random", "truncated or damaged"),
        ("npz-no-metadata", "no 'metadata' entry"),
        ("npz-bad-json", "not valid JSON"),
        ("npz-one-array", "not an NPZ archive"),
        ("npz-zip-of-text", "no 'metadata' entry"),
        ("csv-bad-json", "not valid JSON"),
        ("csv-other-format", "neither a sloshsim metadata line"),
        ("csv-cut-mid-row", "cut mid-row"),
        ("csv-empty", "the file is empty"),
        ("csv-missing-column", "lacks the columns energy_J"),
    ],
)
def test_damaged_trajectory_file_is_named_with_what_is_wrong(tmp_path, runs, kind, what):
    path = _damaged(tmp_path, runs, kind)
    with pytest.raises(ValueError, match="is not a readable sloshsim trajectory") as info:
        Trajectory.load(path)
    msg = str(info.value)
    assert repr(str(path)) in msg and what in msg and "\n" not in msg


def test_the_sample_calibration_record_is_named_as_one():
    sample = Path(__file__).resolve().parent.parent / "examples" / "record.csv"
    with pytest.raises(ValueError, match=r"record\.csv.*is a calibration record .*not a trajectory"):
        Trajectory.load(sample)


def test_missing_trajectory_file_stays_an_oserror(tmp_path):
    with pytest.raises(FileNotFoundError):
        Trajectory.load(tmp_path / "none.npz")
    with pytest.raises(FileNotFoundError):
        Trajectory.load(tmp_path / "none.csv")


def test_set_spanning_folders_moves_each_file_within_its_own_folder(tmp_path, monkeypatch):
    # A rename across file systems fails (EXDEV); here every folder counts as its own file
    # system, so a set whose files were staged beside only one of its targets would fail.
    import errno

    (tmp_path / "one").mkdir()
    (tmp_path / "two").mkdir()
    a, b = tmp_path / "one" / "run.csv", tmp_path / "two" / "run.json"
    b.write_text("old json")
    real = os.replace

    def replace(src, dst):
        if Path(src).parent.parent != Path(dst).parent:
            raise OSError(errno.EXDEV, "Invalid cross-device link")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with atomic_set(a, b) as (ta, tb):
        assert ta.parent.parent == a.parent and tb.parent.parent == b.parent
        ta.write_text("new csv")
        tb.write_text("new json")
    assert (a.read_text(), b.read_text()) == ("new csv", "new json")
    assert [p.name for p in (tmp_path / "one").iterdir()] == ["run.csv"]
    assert [p.name for p in (tmp_path / "two").iterdir()] == ["run.json"]


@pytest.mark.skipif(
    not Path("/dev/shm").is_dir() or os.stat("/dev/shm").st_dev == os.stat(tempfile.gettempdir()).st_dev,
    reason="needs /dev/shm on a file system of its own",
)
def test_set_spanning_two_real_file_systems(tmp_path):
    shm = Path(tempfile.mkdtemp(dir="/dev/shm"))
    try:
        a, b = tmp_path / "run.csv", shm / "run.json"
        with atomic_set(a, b) as (ta, tb):
            ta.write_text("csv")
            tb.write_text("json")
        assert (a.read_text(), b.read_text()) == ("csv", "json")
        assert [p.name for p in shm.iterdir()] == ["run.json"]
    finally:
        shutil.rmtree(shm, ignore_errors=True)
