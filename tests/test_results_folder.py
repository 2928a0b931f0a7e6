"""A run's folder never looks complete when it is not: atomic files, the temporary folder
renamed into place, the lock of one writer, --overwrite that keeps the old run until the
new one has ended, an OSError that names the file and the free space."""

import errno
import json
import os
import subprocess
import sys

import pytest

from drake_grind.outputs import (
    INCOMPLETE_SUFFIX,
    OutputDirError,
    OutputWriteError,
    atomic_write,
    atomic_write_text,
    folder_lock,
    free_space,
    run_folder,
)


def _names(d):
    return sorted(p.name for p in d.iterdir())


def test_a_completed_run_is_renamed_into_place_and_leaves_nothing_beside(tmp_path):
    out = tmp_path / "run"
    with run_folder(out) as folder:
        assert folder.path.parent == tmp_path and folder.path.name.startswith(".run.partial-")
        atomic_write_text(folder.path / "metrics.json", '{"status": "completed"}')
        assert not out.exists()  # nothing under the real name while the run goes on
        folder.finish("completed")
    assert _names(tmp_path) == ["run"] and _names(out) == ["metrics.json"]
    assert folder.final(folder.path / "metrics.json") == out / "metrics.json"


def test_a_stopped_run_is_a_finished_run(tmp_path):
    with run_folder(tmp_path / "run") as folder:
        atomic_write_text(folder.path / "metrics.json", "{}")
        folder.finish("stopped: force limit exceeded")
    assert _names(tmp_path) == ["run"]


@pytest.mark.parametrize("status", ["interrupted at t = 3.000 s", "failed at t = 1.0 s: x",
                                    None])
def test_an_unfinished_run_goes_to_out_incomplete_marked_so(tmp_path, status):
    out = tmp_path / "run"
    with run_folder(out) as folder:
        atomic_write_text(folder.path / "metrics.json",
                          json.dumps({"status": status or "completed", "completed": True}))
        if status is not None:  # None: the run never said it ended
            folder.finish(status)
    assert _names(tmp_path) == ["run" + INCOMPLETE_SUFFIX]
    m = json.loads((tmp_path / "run.incomplete" / "metrics.json").read_text())
    assert m["completed"] is False
    assert m["status"] == (status or "incomplete: the run did not say it ended")


def test_an_exception_marks_the_folder_incomplete_and_propagates(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt), run_folder(out) as folder:
        (folder.path / "signals.csv").write_text("t_s\n0\n")
        raise KeyboardInterrupt
    m = json.loads((tmp_path / "run.incomplete" / "metrics.json").read_text())
    assert m == {"status": "incomplete: interrupted (Ctrl-C)", "completed": False}
    assert _names(tmp_path) == ["run.incomplete"]


def test_a_run_that_wrote_nothing_leaves_no_folder(tmp_path):
    with pytest.raises(RuntimeError, match="boom"), run_folder(tmp_path / "run"):
        raise RuntimeError("boom")
    assert _names(tmp_path) == []


def test_overwrite_replaces_the_old_run_only_once_the_new_one_has_ended(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.json").write_text('{"old": true}')
    (out / "signals.csv").write_text("old")
    (out / "my_notes.txt").write_text("keep me")
    (out / "fig7b_R200mm.png").write_text("an old run's plot that the new one does not draw")
    with pytest.raises(OutputDirError, match=r"already holds a run \(fig7b_R200mm.png, "
                                             r"metrics.json, signals.csv\); pass --overwrite"):
        with run_folder(out):
            pass
    # an interrupted new run: the old run is untouched
    with run_folder(out, overwrite=True) as folder:
        atomic_write_text(folder.path / "metrics.json", '{"new": true}')
        folder.finish("interrupted at t = 1 s")
    assert json.loads((out / "metrics.json").read_text()) == {"old": True}
    # a completed new run replaces it: no file of the old run survives, the notes do
    with run_folder(out, overwrite=True) as folder:
        atomic_write_text(folder.path / "metrics.json", '{"new": true}')
        atomic_write_text(folder.path / "signals.npz", "")
        folder.finish("completed")
    assert _names(out) == ["metrics.json", "my_notes.txt", "signals.npz"]
    assert json.loads((out / "metrics.json").read_text()) == {"new": True}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.incomplete"]


def test_a_second_writer_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "run"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from drake_grind.outputs import folder_lock\n"
         "with folder_lock(sys.argv[1]):\n    print('locked', flush=True); time.sleep(60)",
         str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(OutputDirError, match=rf"--out {out}: another drake-grind "
                                                 rf"\(PID {holder.pid}\) is writing there"):
            with run_folder(out):
                pass
    finally:
        holder.kill()
        holder.wait()
    assert not out.exists()


def test_a_stale_lock_of_a_dead_process_is_taken_over(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (tmp_path / ".run.lock").write_text(dead + "\n")
    (tmp_path / f".run.partial-{dead}").mkdir()  # left by its SIGKILL
    with folder_lock(tmp_path / "run") as lock:
        assert lock.read_text().strip() == str(os.getpid())
    with run_folder(tmp_path / "run") as folder:
        atomic_write_text(folder.path / "metrics.json", "{}")
        folder.finish("completed")
    assert _names(tmp_path) == ["run"]  # the dead writer's partial folder is gone


def test_atomic_write_leaves_no_truncated_file(tmp_path):
    p = tmp_path / "signals.csv"
    p.write_text("the old, whole file")

    def fail_half_way(f):
        f.write(b"t_s\n0\n")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OutputWriteError, match=rf"{p}: cannot be written \(No space left on "
                                               r"device; [0-9.]+ [kMGT]?B free\)"):
        atomic_write(p, fail_half_way)
    assert p.read_text() == "the old, whole file" and _names(tmp_path) == ["signals.csv"]
    atomic_write_text(p, "new", fsync=True)
    assert p.read_text() == "new"


def test_free_space_reads_the_nearest_existing_folder(tmp_path):
    assert free_space(tmp_path / "not" / "yet").endswith(" free")


def test_a_file_as_destination_is_refused(tmp_path):
    f = tmp_path / "f"
    f.write_text("")
    with pytest.raises(OutputDirError, match=rf"--out {f}: is a file, not a folder"):
        with run_folder(f):
            pass
