"""Every code block of the README and of docs/*.md runs as a user runs it.

A ```python block is written to a file and run as ``python block.py`` in a fresh
subprocess, in an empty folder: a plain script, as pasted, without a ``__main__``
guard (a process pool that re-runs the script in its workers fails here, not
under pytest's own process).  A ```sh block runs in ``bash -e`` the same way,
every command line of it, with this environment's ``sloshsim`` and ``python``
first on the PATH (and the checkout's ``scripts/`` beside it, as from a checkout).

A ```toml block whose first line is ``# NAME.toml`` is that file: it is written
into the folder of every block of the same page.  Other languages (``text``,
plain fences: output listings, diagrams) are not code to run.  A python or sh
block is left out only by a visible marker on the line before its fence,
``<!-- not run by tests/test_docs_blocks.py: REASON -->``; the reason is
required.  Blocks that take long are listed in :data:`SLOW` (marked ``slow``),
those that take many minutes in :data:`LONG` with the reason (run only with
``SLOSHSIM_DOCS_LONG=1``); each entry must match exactly one block, so the lists
cannot go stale.

A command line of a sh block that is, word for word, a command line of another
page's sh block is run once, in the block of the page :data:`REPEATS` names: in
the repeating block it stands as a comment.  Only a self-contained command may be
listed (one line, it reads no file, writes only its ``--out``, which no other line
of either block names, and the block that runs it carries no mark the repeating one
lacks, so it runs whenever that one does), so that where it runs proves what it
would prove in either block; the rest of the repeating block runs.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
RUN = {"python": "python", "sh": "sh", "bash": "sh", "console": "sh", "shell": "sh"}
SKIP = re.compile(r"<!--\s*not run by tests/test_docs_blocks\.py:\s*(?P<reason>.*?)\s*-->\s*$")
FENCE = re.compile(r"^```(?P<lang>[\w+-]*)[^\n]*\n(?P<body>.*?)^```[ \t]*$", re.S | re.M)

#: (page, a text of the block) -> why it is slow (> ~5 s).
SLOW = {
    ("README.md", "run.save("): "20 s of both engines",
    ("README.md", "liquid.rigid_mass"): "three modes in both engines",
    ("README.md", "simulate_batch"): "a batch, a sweep and two regime maps, one on a Dask cluster",
    ("README.md", "plan.rest_to_rest"): "planning in the plane",
    ("README.md", "run.compare(mj)"): "both engines",
    ("README.md", "response.planar(model, nu=[0.9"): "periodic orbits, Floquet and a regime map",
    ("README.md", "scripts/arm_carry.py"): "the arm's move and hold in MuJoCo",
    ("docs/analog.md", "build_many"): "five MuJoCo runs",
    ("docs/axisymmetric.md", "fill_sweep(tank, 50)"): "a 50-level fill sweep",
    ("docs/axisymmetric.md", "sloshsim params --tank sphere"): "four tanks and a fill sweep",
    ("docs/cli.md", "--pitch-amplitude"): "a three-mode run and a Bode plot",
    ("docs/cli.md", "--sweep-fill --out capsule.png"): "a fill sweep",
    ("docs/cli.md", "sloshsim plan --radius"): "three planned moves",
    ("docs/cli.md", "--config tank.toml"): "two 120 s runs",
    ("docs/getting_started.md", "ref.compare(sim)"): "both engines",
    ("docs/planning.md", "compare_moves"): "five moves in both engines",
    ("docs/total_system.md", "cylinder_response"): "three modes in both engines",
}
#: (page, a text of the block) -> why it takes minutes (the CPU time of the block's processes,
#: measured one block at a time on the shared 2-core machine): run only with
#: SLOSHSIM_DOCS_LONG=1 (what each command or call does is tested on a small case in
#: tests/test_cli.py, tests/test_figures.py and tests/test_calibrate.py).  The longest first:
#: tests/conftest.py hands them out to the suite's workers in this order.
LONG = {
    ("README.md", "sloshsim figures --out figures/"): (
        "every subcommand, among them the paper's figures (2.5 min), a 90 s swirl movie and the"
        " backbone fit (the points fit runs in docs/cli.md's block): 3.4 min"
    ),
    ("docs/cli.md", "sloshsim calibrate --example points"): (
        "four fits, among them the sample points' with its exact check (1.7 min): 2.0 min"
    ),
    ("README.md", "calibrate.fit_response"): "three fits, among them the sample points' with its exact check: 1.8 min",
    ("docs/cli.md", "sloshsim demo"): (
        "the demo, two movies and the quick figures (the paper's figures and the swirl movie run in"
        " the README's block): 1.7 min"
    ),
}
#: (page, a command line of one of its sh blocks) -> (the page whose sh block runs the same
#: line, why the line is worth running once): the line is run there and not again here.
REPEATS = {
    ("docs/cli.md", "sloshsim figures --out figures/"): ("README.md", "the paper's five figures"),
    # (run in docs/cli.md's block, which has no render mark: a run without rendering fits too)
    ("README.md", "sloshsim calibrate --example points --out calib/"): (
        "docs/cli.md",
        "the sample points' fit with its exact check",
    ),
    (
        "docs/cli.md",
        "sloshsim render --nu 1 --amplitude 0.0015 --initial swirl+ --duration 90 --start 80 --out swirl.mp4",
    ): ("README.md", "a 90 s run rendered"),
}
#: Blocks that draw through OpenGL (EGL): also marked ``render``.
RENDER = ("sloshsim render", "sloshsim demo", "--render")


@dataclass(frozen=True)
class Block:
    page: str  # relative to the repository
    line: int  # of the opening fence
    lang: str  # "python" or "sh"
    body: str
    skip: str | None  # the marker's reason, if the page leaves it out

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}"


def _blocks() -> tuple[list[Block], dict[str, dict[str, str]]]:
    """Every python and sh block of the pages, and each page's named files (toml blocks)."""
    blocks: list[Block] = []
    files: dict[str, dict[str, str]] = {}
    for path in PAGES:
        text = path.read_text(encoding="utf-8")
        page = str(path.relative_to(REPO))
        for m in FENCE.finditer(text):
            lang, body = m["lang"].lower(), m["body"]
            line = text.count("\n", 0, m.start()) + 1
            before = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1]
            if lang == "toml":
                name = re.match(r"#\s*(\S+\.toml)\s*\n", body)
                if name:
                    files.setdefault(page, {})[name[1]] = body
                continue
            if lang not in RUN:
                continue
            marker = SKIP.search(before)
            blocks.append(Block(page, line, RUN[lang], body, marker["reason"] if marker else None))
    return blocks, files


BLOCKS, FILES = _blocks()


def _command(line: str) -> str:
    """A sh line's command, without its comment and the spaces around it."""
    return re.sub(r"(^|\s)#.*", "", line).strip()


def _script(block: Block) -> str:
    """The block as it runs: a command line :data:`REPEATS` lists for its page as a comment."""
    if block.lang != "sh":
        return block.body
    repeats = {text: page for (here, text), (page, _why) in REPEATS.items() if here == block.page}
    lines = [
        f"# (run by {repeats[_command(line)]}'s block) {line}" if _command(line) in repeats else line
        for line in block.body.split("\n")
    ]
    return "\n".join(lines)


def _marks(block: Block) -> list[pytest.MarkDecorator]:
    marks = []
    if any(page == block.page and text in block.body for page, text in (*SLOW, *LONG)):
        marks.append(pytest.mark.slow)
    code = re.sub(r"#.*", "", block.body) if block.lang == "sh" else block.body
    if any(r in code for r in RENDER):
        marks.append(pytest.mark.render)
    long = [why for (page, text), why in LONG.items() if page == block.page and text in block.body]
    if long:
        marks.append(pytest.mark.skipif(not os.environ.get("SLOSHSIM_DOCS_LONG"), reason=long[0]))
    return marks


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env.setdefault("MUJOCO_GL", "egl")
    # This environment's interpreter and its sloshsim script first, as after `pip install`.
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.pop("PYTHONPATH", None)
    return env


def _run(block: Block, folder: Path, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    for name, body in FILES.get(block.page, {}).items():
        (folder / name).write_text(body)
    if block.lang == "python":
        script = folder / "block.py"
        script.write_text(block.body)
        command = [sys.executable, str(script)]
    else:
        # From a checkout: `python scripts/...` finds the scripts.
        (folder / "scripts").symlink_to(REPO / "scripts")
        script = folder / "block.sh"
        script.write_text("set -e -o pipefail\n" + _script(block))
        command = ["bash", str(script)]
    # A session of its own: on a timeout (or an interrupt) every process the block started is
    # stopped with it, not left running, as an orphan, beside the rest of the suite.
    proc = subprocess.Popen(
        command,
        cwd=folder,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except BaseException:
        with contextlib.suppress(ProcessLookupError):  # (all of them may have ended already)
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    return subprocess.CompletedProcess(command, proc.returncode, out, err)


RUNNABLE = [b for b in BLOCKS if b.skip is None]


@pytest.mark.parametrize("block", [pytest.param(b, id=b.id, marks=_marks(b)) for b in RUNNABLE])
def test_block_runs_as_a_plain_script(block, tmp_path):
    # The blocks of many minutes run two at a time on two cores (the suite's workers, and the
    # pools some of them start), so they are given longer before they count as hung.
    long = any(page == block.page and text in block.body for page, text in LONG)
    done = _run(block, tmp_path, timeout=1800 if long else 900)
    assert done.returncode == 0, (
        f"{block.id} ({block.lang}) exited with {done.returncode}\n--- stdout\n{done.stdout[-2000:]}"
        f"\n--- stderr\n{done.stderr[-4000:]}"
    )
    assert "Traceback" not in done.stderr, done.stderr[-4000:]


def test_every_block_is_found_and_every_left_out_one_says_why():
    # The pages hold code: the collector finds it (a broken fence pattern would find nothing).
    assert len(RUNNABLE) >= 25, [b.id for b in RUNNABLE]
    assert {b.page for b in RUNNABLE} >= {"README.md", "docs/cli.md", "docs/analog.md", "docs/control.md"}
    left_out = [b for b in BLOCKS if b.skip is not None]
    assert all(b.skip.strip() for b in left_out), [b.id for b in left_out]
    # What is left out on purpose: the installs into a fresh environment, the docs build, a signature.
    assert len(left_out) <= 8, [(b.id, b.skip) for b in left_out]
    # The one settings file the CLI guide uses is written beside its blocks.
    assert "tank.toml" in FILES["docs/cli.md"]


@pytest.mark.parametrize("key", sorted(SLOW) + sorted(LONG), ids=lambda k: f"{k[0]}:{k[1][:30]}")
def test_every_slow_or_long_entry_names_exactly_one_block(key):
    page, text = key
    assert sum(b.page == page and text in b.body for b in RUNNABLE) == 1, key


def _with_line(page: str, command: str) -> list[Block]:
    return [
        b
        for b in RUNNABLE
        if b.page == page and b.lang == "sh" and any(_command(line) == command for line in b.body.split("\n"))
    ]


@pytest.mark.parametrize("key", sorted(REPEATS), ids=lambda k: f"{k[0]}:{k[1][:30]}")
def test_every_repeated_line_is_run_once_where_it_stands_as_it_is(key):
    page, command = key
    other = REPEATS[key][0]
    here, there = _with_line(page, command), _with_line(other, command)
    # The line stands, word for word, in exactly one block of each page.
    assert len(here) == 1 and len(there) == 1 and other != page, (key, [b.id for b in here + there])
    # Whenever the repeating block runs, so does the one that runs the line: it has no mark
    # (slow, render, the long blocks' skip) that the repeating block has not.
    marks = [{(m.mark.name, m.mark.args) for m in _marks(b)} for b in (here[0], there[0])]
    assert marks[1] <= marks[0], marks
    # Self-contained: one command, no file read, its output named by no other line of either block.
    assert not re.search(r"[|;&<>`$\\]|--config|--trajectory|--record", command), command
    out = re.search(r"--out\s+(\S+)", command)
    assert out, command
    for b in (here[0], there[0]):
        others = [_command(line) for line in b.body.split("\n") if _command(line) != command]
        assert not [line for line in others if out[1] in line], (b.id, out[1])
    # The repeating block runs it as a comment, the other block as a command.
    assert command not in [_command(line) for line in _script(here[0]).split("\n")]
    assert command in [_command(line) for line in _script(there[0]).split("\n")]


def test_a_pool_in_an_unguarded_block_is_caught(tmp_path):
    # The harness runs a block as a plain script: one that starts a spawn pool without a
    # __main__ guard fails here (the workers re-run the script), as it does for a user.
    block = Block(
        "README.md",
        0,
        "python",
        "from concurrent.futures import ProcessPoolExecutor\nimport multiprocessing\n"
        "with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context('spawn')) as ex:\n"
        "    print(ex.submit(abs, -1).result())\n",
        None,
    )
    done = _run(block, tmp_path, timeout=120)
    assert done.returncode != 0 and "BrokenProcessPool" in done.stderr
