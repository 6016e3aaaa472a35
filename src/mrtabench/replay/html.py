"""One self-contained HTML replay page per trace ("a replay of any single trial").

The page inlines its stylesheet, its viewer script (``assets/replay.js``) and the trace
itself, so it opens from a file, offline, in any modern browser, and can be mailed or
attached to an issue as one file. The viewer reads the raw trace rows and recomputes
every counter it displays, so a page that shows "trace agrees with record" has checked
its own events against the embedded trial record.
"""

from __future__ import annotations

import html
import json
from importlib import resources
from pathlib import Path

from .trace import Trace

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; img-src data:">
<title>{title}</title>
<style>{css}</style>
</head>
<body data-playing="false" data-at-end="false">
<header>
  <h1 id="title">Trial replay</h1>
  <span class="meta" id="meta"></span>
  <span class="badge" id="agreement"></span>
</header>
<main>
  <section id="stage"><canvas id="grid" width="600" height="600" aria-label="grid animation"></canvas></section>
  <aside>
    <div class="col">
    <div class="card"><div id="clock">0.00 s</div></div>
    <div class="card">
      <h2>Running counters</h2>
      <table id="counters"><thead><tr><th></th><th>now</th><th>record</th></tr></thead><tbody></tbody></table>
    </div>
    </div>
    <div class="col">
    <div class="card">
      <h2>Robots</h2>
      <table id="robots"><thead><tr><th>robot</th><th>steps</th><th>firsts</th><th>calls</th><th>goal</th></tr></thead>
      <tbody></tbody></table>
    </div>
    <div class="card">
      <h2>Layers</h2>
      <div id="layers">
        <label><input type="checkbox" id="layer-trails"> trails</label>
        <label><input type="checkbox" id="layer-paths"> A* paths</label>
        <label><input type="checkbox" id="layer-routes"> allocator routes</label>
        <label><input type="checkbox" id="layer-messages"> messages</label>
        <label><input type="checkbox" id="layer-intents"> intents</label>
      </div>
      <div class="legend">
        <span><i style="border-color:#2f6fde"></i>state report</span>
        <span><i style="border-color:#8e44ad"></i>allocator message</span>
        <span><i style="border-color:#9aa3af"></i>intent</span>
        <span><i style="border-color:#d64545;border-top-style:dashed"></i>dropped copy &#x2715;</span><br>
        <span>&#x25c6; open target</span><span>&#x2713; completed (robot colour)</span>
        <span style="color:#d64545">&#x25a1; duplicated &times;k</span><span>&#x25ef; goal</span>
        <span>&#x2460; route order</span>
      </div>
    </div>
    <div class="card grow">
      <h2>Event log (latest first)</h2>
      <div id="log"></div>
    </div>
    </div>
  </aside>
</main>
<footer>
  <div id="controls">
    <button id="play" type="button">&#x25b6; Play</button>
    <button id="prev" type="button" title="previous event (&larr;)">&#x25c0; prev</button>
    <button id="next" type="button" title="next event (&rarr;)">next &#x25b6;</button>
    <select id="speed" title="playback speed (simulated seconds per second)">
      <option value="0.5">0.5&times;</option><option value="1">1&times;</option>
      <option value="2">2&times;</option><option value="4" selected>4&times;</option>
      <option value="8">8&times;</option><option value="16">16&times;</option><option value="32">32&times;</option>
    </select>
    <div id="scrub">
      <input type="range" id="slider" min="0" max="1000" step="1" value="0" aria-label="simulated time">
      <canvas id="strip" title="green: first completions, red: duplicates, orange: collision preventions, purple: quarantines; red bars: dropped copies"></canvas>
    </div>
    <span id="timeText"></span>
  </div>
</footer>
<script type="application/json" id="trace-data">{data}</script>
<script>{js}</script>
</body>
</html>
"""


def _asset(name: str) -> str:
    return resources.files("mrtabench.replay").joinpath("assets", name).read_text(encoding="utf-8")


def _script_safe_json(value) -> str:
    """JSON that cannot end the ``<script>`` element it is embedded in."""
    text = json.dumps(value, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def render_html_text(trace: Trace) -> str:
    """The complete page for ``trace`` as a string."""
    record = trace.record or {}
    title = "mrtabench replay: {} {} scenario {}".format(
        record.get("algorithm", ""), record.get("channel", ""), record.get("scenario_id", ""))
    return _PAGE.format(title=html.escape(title), css=_asset("replay.css"), js=_asset("replay.js"),
                        data=_script_safe_json({"header": trace.header, "events": trace.events}))


def render_html(trace: Trace, path: str | Path) -> Path:
    """Write the self-contained replay page of ``trace`` to ``path``."""
    path = Path(path)
    path.write_text(render_html_text(trace), encoding="utf-8")
    return path
