"""Compute-aware timing: allocator computation delays the robot in simulated time.

See docs/reference_and_bandwidth.md, "Compute-aware simulation".

In the baseline shell an allocator call takes no simulated time. An embedded robot
thinks before it acts: with a :class:`ComputeModel` other than ``off``, each call's
cost ``c`` turns the planning wake into a *thinking* interval. The call's result (the
goal and the outgoing messages) takes effect ``c`` seconds later: the robot then
flushes the call's messages and continues its action cycle (A*, turn or intent). A
message or local completion that invalidates the goal meanwhile aborts the thought:
the robot re-plans when the interval ends.

Modes:

* ``off``: the baseline (zero cost, no thinking phase).
* ``measured:FACTOR``: ``c = wall time of the call x FACTOR`` (e.g. 20 for an embedded
  CPU twenty times slower than the host); reads the clock, so not reproducible.
* ``modeled:BASE_S[,PER_PAIR_S]``: ``c = BASE_S + PER_PAIR_S x |valid targets| x N``, a
  deterministic proxy for an allocator's work (bids or insertions over candidates and
  team members), so records stay bit-identical across runs.

A zero cost (``modeled:0``, ``measured:0``) never enters the thinking phase, so it
reproduces ``off`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

OFF, MEASURED, MODELED = "off", "measured", "modeled"
MODES = (OFF, MEASURED, MODELED)
#: Action-cycle phase of a robot that is computing (beside robot.py's PLAN..MOVE = 0..3).
THINKING = 4


def _finite_non_negative(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"compute model {name} must be a number, got {value!r}") from None
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"compute model {name} must be finite and >= 0, got {value}")
    return value


@dataclass(frozen=True)
class ComputeModel:
    """How allocator calls cost simulated time.

    Attributes:
        mode: ``off``, ``measured`` or ``modeled``.
        factor: measured mode: simulated seconds per wall-clock second of the call.
        base_s: modeled mode: cost of every call.
        per_pair_s: modeled mode: cost per (valid target, team member) pair.
    """

    mode: str = OFF
    factor: float = 1.0
    base_s: float = 0.0
    per_pair_s: float = 0.0

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"unknown compute mode {self.mode!r}; expected one of {', '.join(MODES)}")
        for name in ("factor", "base_s", "per_pair_s"):
            object.__setattr__(self, name, _finite_non_negative(name, getattr(self, name)))

    @property
    def measures_wall_time(self) -> bool:
        return self.mode == MEASURED

    @property
    def label(self) -> str:
        """Text for the record's ``compute_mode`` column (parseable by :func:`parse_compute`)."""
        if self.mode == MEASURED:
            return f"measured:{self.factor:g}"
        if self.mode == MODELED:
            return f"modeled:{self.base_s:g},{self.per_pair_s:g}"
        return OFF

    def delay_s(self, elapsed_s: float, n_valid: int, n_robots: int) -> float:
        """Simulated cost of one call that took ``elapsed_s`` wall seconds."""
        if self.mode == MODELED:
            return self.base_s + self.per_pair_s * n_valid * n_robots
        if self.mode == MEASURED:
            return elapsed_s * self.factor
        return 0.0


def parse_compute(text: str) -> ComputeModel:
    """Parse ``off``, ``measured:FACTOR`` or ``modeled:BASE_S[,PER_PAIR_S]``.

    Raises:
        ValueError: a malformed text (the message shows the accepted forms).
    """
    forms = "expected off, measured:FACTOR or modeled:BASE_S[,PER_PAIR_S]"
    mode, _, rest = str(text).strip().lower().partition(":")
    if mode == OFF and not rest:
        return ComputeModel()
    if mode == MEASURED and rest:
        return ComputeModel(MEASURED, factor=_number(rest, forms))
    if mode == MODELED and rest:
        parts = rest.split(",")
        if len(parts) > 2:
            raise ValueError(f"bad compute model {text!r}: {forms}")
        base = _number(parts[0], forms)
        per_pair = _number(parts[1], forms) if len(parts) == 2 else 0.0
        return ComputeModel(MODELED, base_s=base, per_pair_s=per_pair)
    raise ValueError(f"bad compute model {text!r}: {forms}")


def _number(text: str, forms: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"bad number {text!r} in compute model: {forms}") from None
