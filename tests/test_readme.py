"""The README's code runs as printed, and its comments state what it gives."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


def _block(containing: str) -> str:
    """The README's ```python block that contains ``containing``."""
    found = [b for b in re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S) if containing in b]
    assert len(found) == 1, containing
    return found[0]


def test_api_and_analog_examples_run_and_agree_as_their_comment_says(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    # The API example makes `run`; the MuJoCo one runs the analog on the same model and compares.
    api, mujoco_block = _block('run.save("run.npz")'), _block("run.compare(mj)")
    scope = {}
    exec(compile(api + mujoco_block, str(README), "exec"), scope)
    assert (tmp_path / "run.npz").exists()
    out = capsys.readouterr().out
    # The comment says {'relative': ~6e-9, ...}: MuJoCo at its default step against the
    # reference at its default rtol 1e-10 (measured 5.8e-9).
    quoted = float(re.search(r"'relative': ~([0-9.e-]+)", mujoco_block).group(1))
    relative = scope["run"].compare(scope["mj"])["relative"]
    assert relative == pytest.approx(quoted, rel=0.5)
    assert "'relative'" in out  # it printed the comparison


@pytest.mark.slow
def test_total_system_and_scale_examples_run_as_printed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    api = _block('run.save("run.npz")')
    total = _block("liquid.rigid_mass")
    scale = _block("simulate_batch")
    scope = {}
    exec(compile(api + total, str(README), "exec"), scope)
    # Its comment: the liquid's F_y and M_z, from both engines.
    assert scope["mj"].n_modes == 3 and scope["run"].moment.shape == (len(scope["run"]), 3)
    exec(compile(scale, str(README), "exec"), scope)
    assert len(scope["runs"]) == 16 and len(scope["sw"].eta) == 41
    assert scope["on_cluster"].labels.tolist() == scope["rm"].labels.tolist()
