"""Side jobs (bonepose.lab.sidejob): the command line's figure and recording written by forked children, beside the solve."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bonepose.exceptions import InputError
from bonepose.lab.sidejob import SideJob, side_jobs_enabled

ROOT = Path(__file__).resolve().parents[2]
MAPS = ROOT / "src" / "bonepose" / "data" / "markermaps"
RES = ROOT / "resources" / "opensim_subject01"
BONEPOSE = str(Path(sys.executable).with_name("bonepose"))

pytestmark = pytest.mark.skipif(
    not side_jobs_enabled(), reason="side jobs fork; this system cannot (or BONEPOSE_SIDE_JOBS=0)"
)


def _gone(pid: int) -> bool:
    """The process has ended (a zombie counts: it runs nothing)."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            return any(line.startswith("State:") and "Z" in line for line in f)
    except FileNotFoundError:
        return True


def test_the_work_runs_in_the_child_and_its_output_is_there(tmp_path):
    job = SideJob("a note", ("json",))
    assert job.pid is not None and job.pid != os.getpid()
    job.submit("bonepose._shared.atomic:atomic_write_text", tmp_path / "note.txt", "written by the child\n")
    job.wait()
    assert (tmp_path / "note.txt").read_text() == "written by the child\n"
    assert _gone(job.pid)


def test_the_childs_input_error_is_raised_here_whole_with_its_traceback():
    job = SideJob("a folder")
    job.submit("bonepose.io.outset:normalise_out", "  ")
    with pytest.raises(InputError) as e:
        job.wait()
    assert (e.value.source, e.value.field) == ("'  '", "--out") and "empty" in e.value.problem
    assert any(
        "raised in a side job's process" in n and "normalise_out" in n for n in getattr(e.value, "__notes__", [])
    )


def test_an_error_that_cannot_be_pickled_comes_back_as_its_text():
    job = SideJob("bad")
    job.submit("bonepose.lab.sidejob:no_such_function")
    with pytest.raises(AttributeError, match="no_such_function"):
        job.wait()


def test_an_import_that_fails_in_the_child_is_reported_at_wait():
    job = SideJob("missing", ("bonepose_no_such_module",))
    job.submit("bonepose._shared.atomic:atomic_write_text", "/nonexistent/x", "")
    with pytest.raises(ModuleNotFoundError, match="bonepose_no_such_module"):
        job.wait()


def test_cancel_stops_a_child_that_waits_for_work_and_one_never_given_work_ends_at_wait():
    a = SideJob("cancelled")
    a.cancel()
    assert _gone(a.pid)
    b = SideJob("idle")
    b.wait()  # never given work: the closed pipe ends it
    assert _gone(b.pid)


def test_without_fork_the_work_runs_here_at_submit(tmp_path):
    job = SideJob("in process", fork=False)
    assert job.pid is None
    job.submit("bonepose._shared.atomic:atomic_write_text", tmp_path / "n.txt", "here\n")
    assert (tmp_path / "n.txt").read_text() == "here\n"
    job.wait()
    job.cancel()


def test_a_killed_parent_leaves_no_child_behind():
    code = "import os, sys, time\nfrom bonepose.lab.sidejob import SideJob\nj = SideJob('orphan', ('time',))\nprint(j.pid, flush=True)\ntime.sleep(60)\n"
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    assert not _gone(child)
    proc.kill()
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while not _gone(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _gone(child), "the side job outlived its killed parent"


@pytest.mark.slow
def test_the_command_line_with_side_jobs_writes_the_same_bytes_as_one_process(tmp_path):
    """subject01's walk by the command line (a process of its own: figure and recording forked) against the library in one process."""
    from bonepose._workflow.regression import recording_digest
    from bonepose.lab.pipeline import reconstruct_files

    inputs = dict(
        static=RES / "subject01_static.trc",
        trial=RES / "subject01_walk1.trc",
        markers=MAPS / "opensim_gait2354.yaml",
    )
    from bonepose.lab.options import TrialInputs

    reconstruct_files(TrialInputs(**inputs), out=tmp_path / "one")
    env = dict(os.environ, BONEPOSE_SIDE_JOBS="1")
    r = subprocess.run(
        [BONEPOSE, "reconstruct", *(f"--{k}={v}" for k, v in inputs.items()), "--out", str(tmp_path / "cli")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    names = sorted(os.listdir(tmp_path / "one"))
    assert names == sorted(os.listdir(tmp_path / "cli")) and {
        "kinematics.png",
        "kinematics.svg",
        "recording.rrd",
    } <= set(names)
    for name in names:
        if name == "recording.rrd":
            assert recording_digest(tmp_path / "one" / name) == recording_digest(tmp_path / "cli" / name)
        elif name != "summary.json":  # it names the inputs as given
            assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_a_failing_figure_leaves_nothing_written(tmp_path, monkeypatch):
    """The figure's child fails (a normative band the figure cannot draw is not the point: any failure there): no --out, no staging."""
    import bonepose.viz.kinematics as figures
    from bonepose.lab.options import OutputOptions, TrialInputs
    from bonepose.lab.pipeline import reconstruct_files

    def broken(*a, **k):
        raise OSError(28, "No space left on device", str(tmp_path / "out" / "kinematics.png"))

    monkeypatch.setattr(figures, "write_kinematics", broken)  # the fork copies this process, the patch with it
    with pytest.raises(OSError, match="No space left"):
        reconstruct_files(
            TrialInputs(
                static=RES / "subject01_static.trc",
                trial=RES / "subject01_walk1.trc",
                markers=MAPS / "opensim_gait2354.yaml",
            ),
            out=tmp_path / "out",
            outputs=OutputOptions(record=False, side_jobs=True),
        )
    assert not (tmp_path / "out").exists()
    assert [p.name for p in tmp_path.iterdir()] == []
