"""The Meshcat replay: the path and the contact force in the recording, offline, inline.

The page is read back the way the browser reads it: Meshcat's commands are msgpack
messages embedded as base64 ``data:`` URLs, so the test decodes them and checks what was
drawn against the run's own signals.
"""

import re

import numpy as np
import pytest

from drake_grind.cell.replay import (
    ARROW_OFFSET_M,
    FORCE_SCALE_M_PER_N,
    OVERLAY_PREFIX,
    inline_replay,
)
from drake_grind.cell.simulation import simulate_cell
from drake_grind.scenarios import load_scenario


@pytest.fixture(scope="module")
def reorient(tmp_path_factory):
    """arm-reorient shortened: the tool sweeps around the trough in contact."""
    path = tmp_path_factory.mktemp("replay") / "replay.html"
    scenario = load_scenario("arm-reorient", ["duration=2.2", "sweep.start_time=1.0",
                                              "sweep.duration=1.0"])
    result = simulate_cell(scenario, meshcat_html=path)
    return result, path.read_text()


def test_the_page_opens_offline(reorient):
    _, html = reorient
    assert not re.findall(r"<script[^>]*\bsrc=", html), "a script is loaded from elsewhere"
    assert not re.findall(r"<link[^>]*\bhref=\"https?:", html)


def test_the_force_arrow_follows_the_contact_force(reorient, replay_commands):
    result, html = reorient
    cmds = replay_commands(html)
    anim = next(c for c in cmds if c["type"] == "set_animation")["animations"]
    tracks = {(a["path"], tr["name"]): tr["keys"] for a in anim for tr in a["clip"]["tracks"]}
    scale = tracks[(f"{OVERLAY_PREFIX}/force/shaft", ".scale")]
    fps = 1.0 / 0.02  # the cell's replay period
    frames = np.array([k["time"] for k in scale])
    assert frames[0] == 0 and np.all(np.diff(frames) == 1)
    assert frames[-1] == int(np.floor(result.t[-1] * fps + 1e-9))
    # Each frame's length is the force at that frame's time, 5 mm per newton.
    idx = np.clip(np.searchsorted(result.t, frames / fps, side="right") - 1, 0, None)
    length = np.array([k["value"][2] for k in scale])
    expected = np.maximum(FORCE_SCALE_M_PER_N * np.maximum(result.force[idx], 0.0), 1e-6)
    np.testing.assert_allclose(length, expected, rtol=1e-12, atol=0)
    assert length.max() > FORCE_SCALE_M_PER_N * 8.0  # 10 N held: the arrow is drawn
    tip = np.array([k["value"] for k in tracks[(f"{OVERLAY_PREFIX}/force/tip", ".position")]])
    np.testing.assert_allclose(tip[:, 2], length, rtol=0, atol=1e-15)
    # The arrow stands beside the wheel and moves with the sweep (40 deg around R 0.5 m).
    foot = np.array([k["value"] for k in tracks[(f"{OVERLAY_PREFIX}/force", ".position")]])
    assert np.linalg.norm(foot[-1] - foot[0]) > 0.2
    assert ARROW_OFFSET_M > 0.0375


def test_the_paths_are_drawn(reorient, replay_commands):
    _, html = reorient
    objs = {c["path"]: c for c in replay_commands(html) if c["type"] == "set_object"}
    for name in ("path", "tcp", "force/shaft/unit", "force/tip", "force/f_d"):
        assert f"{OVERLAY_PREFIX}/{name}" in objs, name


def test_inline_replay_embeds_the_page(reorient, tmp_path):
    _, html = reorient
    page = tmp_path / "r.html"
    page.write_text(html)
    shown = inline_replay(page)._repr_html_()
    assert shown.startswith("<iframe srcdoc=\"") and "&lt;html" in shown.lower()
    assert len(shown) > len(html)
