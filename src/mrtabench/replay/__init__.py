"""Trial replay: an opt-in event trace of one simulation and its viewers (docs/replay.md).

* :class:`Tracer` receives the simulator's hooks (``run_trial(spec, tracer=Tracer())``).
* :class:`Trace` is the stored form (JSON lines beside the record) and recomputes the
  record's counters from the events (:meth:`Trace.totals`).
* :func:`render_html` writes one self-contained animated HTML page;
  :func:`render_gif` a matplotlib animation for slides and papers.
* :func:`replay_trial` runs a traced trial and writes all of them.
"""

from .api import ReplayFiles, replay_trial, sibling_paths, traced_trial
from .html import render_html
from .trace import AGREEING_COLUMNS, Trace
from .events import EVENT_FIELDS
from .tracer import Tracer


def render_gif(trace, path, **options):
    """Animated GIF of ``trace`` (see :func:`mrtabench.replay.gif.render_gif`)."""
    from .gif import render_gif as _render_gif
    return _render_gif(trace, path, **options)


__all__ = ["AGREEING_COLUMNS", "EVENT_FIELDS", "ReplayFiles", "Trace", "Tracer", "render_gif",
           "render_html", "replay_trial", "sibling_paths", "traced_trial"]
