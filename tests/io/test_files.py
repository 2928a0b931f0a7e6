"""The atomic writers: a failed write leaves nothing that looks complete."""

import pytest

from drake_grind.io.files import write_run_folder, write_text_atomic


def test_text_is_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    p = write_text_atomic(tmp_path / "a.src", "old\n")
    assert p.read_text() == "old\n"
    import os

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_text_atomic(tmp_path / "a.src", "new\n")
    assert p.read_text() == "old\n"
    assert [q.name for q in tmp_path.iterdir()] == ["a.src"]  # no temporary file left


def test_a_run_folder_is_filled_only_when_the_writer_finishes(tmp_path):
    out = tmp_path / "run"

    def fails(d):
        (d / "signals.npz").write_text("x")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_run_folder(out, fails)
    assert list(out.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["run"]

    def writes(d):
        for name in ("metrics.json", "signals.npz", "scenario.yaml"):
            (d / name).write_text(name)

    files = write_run_folder(out, writes)
    assert [f.name for f in files][-1] == "metrics.json"  # moved in last
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.yaml",
                                                     "signals.npz"]
