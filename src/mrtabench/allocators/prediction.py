"""Peer prediction checking shared by HIPC (Johnson et al. 2016) and DGA (Patel et al. 2020).

A robot that plans for its neighbours predicts each peer's first task. When the
peer's own plan (bundle or committed prefix) arrives and is new, the prediction is
checked: a mismatch adds one bad prediction, a match removes one (floor 0). Peers with
``limit`` (3) or more bad predictions are left out of the planning neighbourhood until
their predictions match again (predictions keep being made for them, so they can be
re-admitted).
"""

from __future__ import annotations

from ..geometry import Cell

_NO_PREDICTION = object()


class PredictionTracker:
    """Per-peer bad-prediction counts and last predicted first tasks."""

    def __init__(self, limit: int = 3):
        if limit < 1:
            raise ValueError(f"prediction limit must be at least 1, got {limit}")
        self.limit = limit
        self.bad: dict[int, int] = {}
        self._predicted: dict[int, object] = {}
        self._last_plan: dict[int, tuple[Cell, ...]] = {}

    def is_empty(self) -> bool:
        """Whether nothing was predicted, received or counted yet."""
        return not (self.bad or self._predicted or self._last_plan)

    def predict(self, peer: int, first_task: Cell | None) -> None:
        """Remember the first task this robot's own planning assigned to ``peer``."""
        self._predicted[peer] = first_task

    def observe(self, peer: int, plan: tuple[Cell, ...]) -> bool:
        """Check a received plan of ``peer``; return True when it was new (and so checked).

        The check runs only when the plan differs from the last one received from that
        peer and a prediction exists; an empty plan's first task is ``None``.
        """
        plan = tuple(plan)
        if self._last_plan.get(peer) == plan:
            return False
        self._last_plan[peer] = plan
        predicted = self._predicted.get(peer, _NO_PREDICTION)
        if predicted is _NO_PREDICTION:
            return True
        first = plan[0] if plan else None
        count = self.bad.get(peer, 0)
        self.bad[peer] = count + 1 if first != predicted else max(0, count - 1)
        return True

    def predictable(self, peer: int) -> bool:
        return self.bad.get(peer, 0) < self.limit

    def reset(self) -> None:
        self.bad.clear()
        self._predicted.clear()
        self._last_plan.clear()
