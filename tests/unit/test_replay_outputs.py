"""The replay page is self-contained, the command writes its files, the GIF animates."""

import json
import re

import pytest

from mrtabench.allocators import resolve_setting
from mrtabench.cli import main
from mrtabench.replay import Trace, render_gif, render_html, traced_trial
from mrtabench.replay.gif import frame_times
from mrtabench.replay.html import _script_safe_json, render_html_text
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec


@pytest.fixture(scope="module")
def trace():
    spec = TrialSpec(nominal_scenarios(4).by_id(3), resolve_setting("cbaa"), "bernoulli:0.25")
    return traced_trial(spec)[1]


def _embedded(page: str):
    match = re.search(r'<script type="application/json" id="trace-data">(.*?)</script>', page, re.S)
    assert match, "no embedded trace"
    return json.loads(match.group(1))


def test_page_is_self_contained(trace):
    page = render_html_text(trace)
    assert not re.search(r"""(src|href)\s*=\s*["'](?!#|data:)""", page), "page references an external resource"
    assert "http://" not in page and "https://" not in page
    assert "default-src 'none'" in page  # the browser itself refuses any fetch
    assert page.count("<script") == 2 and page.count("<style>") == 1
    data = _embedded(page)
    assert data["header"] == trace.header and data["events"] == trace.events


def test_embedded_json_cannot_close_its_script_element():
    text = _script_safe_json({"a": "</script><script>alert(1)</script>", "b": "x&y"})
    assert "</" not in text and "<" not in text
    assert json.loads(text) == {"a": "</script><script>alert(1)</script>", "b": "x&y"}


def test_page_carries_every_counter_the_panel_shows(trace, tmp_path):
    page = render_html(trace, tmp_path / "r.html").read_text()
    js = page[page.rindex("<script>"):]
    for name in ("s_sum", "s_max", "duplicate_visits", "m_sum", "m_state", "m_intent", "m_alloc",
                 "copies_delivered", "copies_dropped", "alloc_calls", "collision_preventions",
                 "quarantines", "stall_recoveries"):
        assert f"['{name}'," in js, name
    for control in ('id="play"', 'id="slider"', 'id="speed"', 'id="grid"'):
        assert control in page


def test_replay_command_writes_page_trace_and_record(tmp_path, capsys):
    out = tmp_path / "trial.html"
    code = main(["replay", "--algorithm", "cbaa", "--comm", "bernoulli:0.25", "--scenario-id", "3",
                 "--out", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "wrote replay" in printed and "trial.trace.jsonl.gz" in printed
    record = json.loads((tmp_path / "trial.record.json").read_text())
    trace = Trace.load(tmp_path / "trial.trace.jsonl.gz")
    assert trace.disagreements(record) == {}
    assert record["algorithm"] == "cbaa" and record["scenario_id"] == 3
    assert _embedded(out.read_text())["header"]["record"] == record


def test_replay_command_matches_the_trial_command(tmp_path, capsys):
    args = ["--algorithm", "cbaa", "--comm", "gilbert_elliott:0.3", "--scenario-id", "2"]
    assert main(["trial", *args, "--json"]) == 0
    trial = json.loads(capsys.readouterr().out)
    assert main(["replay", *args, "--out", str(tmp_path / "r.html"), "--no-sidecars"]) == 0
    assert not (tmp_path / "r.record.json").exists()
    record = _embedded((tmp_path / "r.html").read_text())["header"]["record"]
    for key in ("s_sum", "s_max", "m_sum", "duplicate_visits", "copies_dropped", "mission_time_s"):
        assert record[key] == trial[key], key


@pytest.mark.parametrize("argv, message", [
    (["--out", "x.txt"], "--out must name a .html or .htm file"),
    (["--out", "{tmp}/x.html", "--trace", "{tmp}"], "is a directory"),
    (["--out", "{tmp}/x.html", "--gif", "{tmp}/x.png"], "--gif must name a .gif file"),
    (["--out", "{tmp}/x.html", "--comm", "carrier-pigeon"], ""),
])
def test_replay_command_rejects_bad_input(tmp_path, capsys, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    base = ["replay", "--algorithm", "cbaa", "--scenario-id", "1"]
    assert main(base + argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and message in err and len(err.strip().splitlines()) == 1


def test_replay_command_rejects_an_unknown_algorithm(tmp_path, capsys):
    assert main(["replay", "--algorithm", "nosuch", "--scenario-id", "1", "--out", str(tmp_path / "x.html")]) == 2
    assert "nosuch" in capsys.readouterr().err


def test_frame_times_end_on_the_final_state():
    times = frame_times(10.0, fps=4, speed=8)
    assert times[0] == 0.0 and times[-1] == 10.0
    assert (times[1:] >= times[:-1]).all()
    with pytest.raises(ValueError):
        frame_times(10.0, fps=0, speed=1)


def test_gif_has_one_frame_per_frame_time(trace, tmp_path):
    from PIL import Image
    path = render_gif(trace, tmp_path / "r.gif", fps=2, speed=20, size_in=3, dpi=60)
    expected = len(frame_times(trace.header["end_s"], 2, 20))
    with Image.open(path) as im:
        assert im.format == "GIF" and 2 <= im.n_frames <= expected
        total_ms = 0
        for k in range(im.n_frames):  # identical held frames are merged, durations add up
            im.seek(k)
            total_ms += im.info["duration"]
        assert total_ms == pytest.approx(expected * 1000 / 2, rel=0.02)
        im.seek(0)
        first = im.convert("RGB").tobytes()
        im.seek(im.n_frames - 1)
        last = im.convert("RGB").tobytes()
    assert first != last  # robots moved and targets changed state
