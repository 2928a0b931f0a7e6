"""What the command line hands back is true: the exit-status contract, interrupted runs that
never look complete, duplicate names refused, -q, a user's YAML named after its file, the
Meshcat line only with -v, progress bars that close when their step ends."""

import json
import logging

import pytest

from drake_grind.cli import EXIT_STATUS_HELP, build_parser, main
from drake_grind.cli.common import Progress, _campaign_exit, _table_status


@pytest.mark.parametrize("statuses, complete, strict, code", [
    (["completed", "completed"], True, False, 0),
    (["completed", "failed at t = 1 s: x"], True, False, 0),  # found, not failed to run
    (["completed", "stopped: force limit"], True, False, 0),
    (["completed", "failed at t = 1 s: x"], True, True, 1),
    (["completed", "stopped: force limit"], True, True, 3),
    (["stopped: force limit", "failed at t = 1 s: x"], True, True, 1),  # failed first
    (["completed", "interrupted at t = 2 s"], True, False, 1),
    (["completed", None], True, False, 1),  # a row that never ran
    (["completed", "not run (interrupted)"], True, False, 1),  # experiment's word for it
    (["completed", "completed"], False, False, 1),  # the table misses rows
    # a run that ran to its end and found its work undone: a finding, not a missing row
    (["completed", "incomplete: out of contact 44 % of the grinding time"], True, False, 0),
    (["completed", "incomplete: out of contact 44 % of the grinding time"], True, True, 1),
    (["stopped: force limit", "incomplete: never reached contact"], True, True, 1),
])
def test_campaign_exit_status(statuses, complete, strict, code):
    assert _campaign_exit(statuses, complete=complete, strict=strict) == code


def test_a_campaign_folder_is_complete_once_its_table_is():
    assert _table_status(["completed", "failed at t = 1 s: x", "stopped: y"], True) == \
        "completed"
    assert _table_status(["completed", "interrupted at t = 2 s", None], True) == \
        "incomplete: 2 row(s) interrupted or not run"
    assert _table_status(["completed"], False) == "incomplete: the table is missing rows"


def test_the_contract_is_in_every_help(capsys):
    assert "3 stopped by the safety supervisor" in build_parser().format_help()
    for command in ("run", "simulate", "faults", "compare", "experiment", "paper", "show"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert " ".join(EXIT_STATUS_HELP.split()) in text, command


def test_an_interrupted_run_exits_1_into_out_incomplete(tmp_path, capsys,
                                                        interrupt_third_advance):
    out = tmp_path / "ps"
    assert main(["simulate", "position-step", "--out", str(out), "--set", "duration=2"]) == 1
    assert not out.exists()
    m = json.loads((tmp_path / "ps.incomplete" / "metrics.json").read_text())
    assert m["status"].startswith("interrupted at t = ") and m["completed"] is False
    text = capsys.readouterr()
    assert f"wrote {tmp_path / 'ps.incomplete' / 'signals.npz'}" in text.out
    assert "ps.incomplete" in text.err


def test_overwrite_keeps_the_old_run_when_the_new_one_is_interrupted(tmp_path, monkeypatch):
    out = tmp_path / "ps"
    assert main(["simulate", "position-step", "--out", str(out), "--set", "duration=0.2",
                 "-q"]) == 0
    before = (out / "metrics.json").read_text()
    from pydrake.systems.analysis import Simulator

    def interrupted(self, t):
        raise KeyboardInterrupt

    monkeypatch.setattr(Simulator, "AdvanceTo", interrupted)
    assert main(["simulate", "position-step", "--out", str(out), "--set", "duration=0.2",
                 "--overwrite", "-q"]) == 1
    assert (out / "metrics.json").read_text() == before
    assert (tmp_path / "ps.incomplete").is_dir()


def test_ctrl_c_outside_the_simulation_is_one_line_and_exit_1(tmp_path, capsys, monkeypatch):
    import drake_grind.line.simulation as line_simulation

    def ctrl_c(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(line_simulation, "simulate_line", ctrl_c)
    assert main(["simulate", "position-step", "--out", str(tmp_path / "ps")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["drake-grind: interrupted; nothing was left looking complete"]
    assert list(tmp_path.iterdir()) == []  # nothing was written: no folder at all


@pytest.mark.parametrize("argv, match", [
    (["compare", "--controllers", "rls", "fixed", "rls"], "--controllers: rls given more"),
    (["compare", "--scenarios", "position-step", "position-step"],
     "--scenarios: position-step given more"),
    (["faults", "position-step", "--classes", "spike", "spike"], "--classes: spike given more"),
    (["experiment", "--forces", "8", "8"], "--forces: 8 given more"),
])
def test_a_name_given_twice_is_refused(argv, match, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_a_users_yaml_without_a_name_is_named_after_its_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for stem in ("soft_part", "hard_part"):
        (tmp_path / f"{stem}.yaml").write_text("duration: 0.2\ncontroller: {f_d: 4}\n")
        assert main(["simulate", f"{stem}.yaml", "-q"]) == 0
        assert (tmp_path / "grind_out" / stem / "metrics.json").is_file()
    assert sorted(p.name for p in (tmp_path / "grind_out").iterdir()) == \
        ["hard_part", "soft_part"]
    assert capsys.readouterr().out.startswith("soft_part: completed")


@pytest.mark.parametrize("verbosity, shown", [(0, False), (1, True)])
def test_drake_info_lines_only_with_verbose(verbosity, shown):
    from drake_grind.cli.common import _setup_logging

    _setup_logging(verbosity)
    try:
        drake = logging.getLogger("drake")
        assert drake.isEnabledFor(logging.INFO) is shown
    finally:
        _setup_logging(0)


def test_the_meshcat_line_is_not_printed_for_a_replay_file(tmp_path, capfd):
    # 0.2 s ends before the tool reaches the part: the run is incomplete (exit 1)
    assert main(["simulate", "arm-position-step", "--set", "duration=0.2", "--out",
                 str(tmp_path / "a"), "--meshcat-html", str(tmp_path / "replay.html"),
                 "-q"]) == 1
    assert "Meshcat listening" not in capfd.readouterr().err
    assert (tmp_path / "replay.html").stat().st_size > 1000


def test_a_progress_bar_ends_at_its_last_step(caplog, monkeypatch):
    bar = Progress("identifying the tool", report_s=1e9)
    bar._tty = False
    with caplog.at_level(logging.INFO, logger="drake_grind"):
        bar(0.5)
        bar(1.0)
        bar(1.0)  # a later call (the job goes on) adds nothing
    assert [r.getMessage().split(":")[0] for r in caplog.records] == ["identifying the tool"]
    tty = Progress("grinding")
    tty._tty = True
    tty(0.3)
    assert tty._bar is not None
    tty(1.0)
    assert tty._bar is None  # closed when the step ended, not when the run ends


@pytest.mark.parametrize("after_s", [1.0, 2.0, 3.5])
def test_ctrl_c_at_any_time_is_one_line_and_exit_1(tmp_path, after_s):
    """A terminal's Ctrl-C (SIGINT) while pydrake loads, the job is planned or it runs: no
    traceback (pydrake turns an interrupted import into ImportError and a 30-line trace
    unless the signal waits for the import), exit 1, nothing that looks complete."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "drake_grind", "run", "--out", str(out),
                          "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(after_s)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 1, stderr
    assert "Traceback" not in stderr and "ImportError" not in stderr, stderr
    assert "Could not initialize pydrake" not in stderr, stderr
    assert not (out / "blade-patch").exists()
    assert "interrupted" in stderr.strip().splitlines()[-1]


def test_ctrl_c_inside_an_import_waits_for_it(monkeypatch):
    import os
    import signal
    import types

    from drake_grind.cli.common import _install_interrupt_handler

    previous = signal.getsignal(signal.SIGINT)
    sent = []
    monkeypatch.setattr(os, "kill", lambda pid, sig: sent.append((pid, sig)))
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        _install_interrupt_handler()
        handler = signal.getsignal(signal.SIGINT)
        assert handler is not signal.default_int_handler
        code = types.SimpleNamespace(co_filename="<frozen importlib._bootstrap>")
        importing = types.SimpleNamespace(f_code=code, f_back=None)
        user = types.SimpleNamespace(
            f_code=types.SimpleNamespace(co_filename="drake_grind/cli/runs.py"),
            f_back=importing)
        handler(signal.SIGINT, user)  # inside an import: deferred, no exception
        import time

        time.sleep(0.2)
        assert sent == [(os.getpid(), signal.SIGINT)]
        plain = types.SimpleNamespace(f_code=user.f_code, f_back=None)
        with pytest.raises(KeyboardInterrupt):
            handler(signal.SIGINT, plain)
        # inside numba's compiler (llvmlite's ctypes callbacks): deferred as well
        for where in ("/venv/site-packages/llvmlite/binding/executionengine.py",
                      "/venv/site-packages/numba/core/compiler.py"):
            compiling = types.SimpleNamespace(
                f_code=types.SimpleNamespace(co_filename=where), f_back=None)
            handler(signal.SIGINT, types.SimpleNamespace(f_code=user.f_code,
                                                         f_back=compiling))
        time.sleep(0.2)
        assert len(sent) == 3
        # a module merely named like them is not the compiler
        with pytest.raises(KeyboardInterrupt):
            handler(signal.SIGINT, types.SimpleNamespace(
                f_code=types.SimpleNamespace(co_filename="/home/u/numba_notes.py"), f_back=None))
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_reader_that_stops_reading_gets_no_error_line(tmp_path):
    """``drake-grind list | head -1``: the listing is cut, which is no error to report, but
    the output is not all there is (exit 1), and no 'Broken pipe' line nor traceback. The
    reader goes away before the command prints (it imports for a second first), so that
    the write always finds the pipe closed."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "drake_grind", "list"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 1
    assert err == "", err
