"""Loss models: the pluggable channel components (docs/benchmark.md, "Communication").

A loss model decides, per directed copy ``sender -> receiver``, whether a droppable
publication is delivered. One instance serves one trial (it may keep per-link state,
e.g. the Gilbert-Elliott chains) and draws only from the generator it is bound to.

Write a new model by subclassing :class:`LossModel`, implementing ``deliver`` and
decorating it with :func:`register_loss_model`; ``from_level`` maps the CLI's
``MODEL:LEVEL`` text to constructor parameters. The class also declares what the rest
of the package needs to know about it, so nothing else names a model: its display
``label`` (analysis), an ``example_level`` (conformance), how a campaign severity ``q``
maps to its level (:meth:`LossModel.severity_level`), its extra campaign keys and its
canonical channel text (:meth:`LossModel.channel_text`). Channels are parsed once into a
frozen :class:`~.channel.ChannelSpec`.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..geometry import Cell
from ..registry import Registry
from .randbuf import UniformBuffer

LOSS_MODELS: Registry[type["LossModel"]] = Registry("loss model", "mrtabench.loss_models")


def register_loss_model(cls):
    LOSS_MODELS.add(cls.name, cls)
    return cls


class LossModel:
    """Base class. ``level`` is the scalar the trial record stores as ``comm_level``.

    Class attributes:
        name: registry name, the ``MODEL`` of ``MODEL[:LEVEL]``.
        label: readable name for tables and figures (``Bernoulli``).
        example_level: a level text ``from_level`` accepts (``"0.3"``), ``None`` for a
            model without a level; the conformance suite runs trials with it.
        level_unit: unit appended to a displayed level (``dBm``), ``""`` for none.
        extra_keys: campaign condition keys besides ``model``/``severity``/``level``
            that :meth:`channel_text` accepts (``rho`` for Gilbert-Elliott).
        rank: position among the families in reports (lower first; ties by name).
    """

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    example_level: ClassVar[str | None] = None
    level_unit: ClassVar[str] = ""
    extra_keys: ClassVar[tuple[str, ...]] = ()
    rank: ClassVar[int] = 100

    @classmethod
    def severity_level(cls, severity: float) -> float | None:
        """The level of nominal severity ``q`` (0..100), or ``None`` when a campaign must
        give ``level = [...]`` explicitly (e.g. Rayleigh's calibrated sensitivities)."""
        return None

    @classmethod
    def channel_text(cls, level: float | None, **extra) -> str:
        """The canonical ``MODEL[:LEVEL]`` text of a campaign condition (trial ids, records)."""
        if extra:
            raise ValueError(f"loss model {cls.name!r} takes no {', '.join(sorted(extra))}")
        return cls.name if level is None else f"{cls.name}:{float(level)!r}"

    @classmethod
    def display(cls, level: float) -> str:
        """Readable channel, e.g. ``Bernoulli 0.25`` or ``Rayleigh -50.66 dBm``."""
        label = cls.label or cls.name
        if cls.example_level is None:
            return label
        if cls.level_unit:
            return f"{label} {float(level):.2f} {cls.level_unit}"
        return f"{label} {float(level):g}"

    def bind(self, n_robots: int, rng: np.random.Generator) -> None:
        """Start a trial: ``rng`` is the channel's own stream."""
        self.n_robots = n_robots
        self.rng = rng
        self.uniform = UniformBuffer(rng)

    def deliver(self, sender: int, receiver: int, sender_cell: Cell, receiver_cell: Cell) -> bool:
        raise NotImplementedError  # pragma: no cover

    def deliver_many(self, sender: int, receivers: tuple[int, ...], positions) -> list[int]:
        """The receivers (in the given order) whose copy of one publication is delivered.

        Exactly :meth:`deliver` asked receiver by receiver; a model may override it with
        a batched form that draws the same values in the same order (the bus calls this).
        """
        deliver, sender_cell = self.deliver, positions[sender]
        kept = []
        for receiver in receivers:
            if deliver(sender, receiver, sender_cell, positions[receiver]):
                kept.append(receiver)
        return kept

    @property
    def level(self) -> float:
        return 0.0

    @classmethod
    def from_level(cls, text: str | None) -> "LossModel":
        if text:
            raise ValueError(f"loss model {cls.name!r} takes no level, got {text!r}")
        return cls()


def _probability(value: float, what: str) -> float:
    if not (isinstance(value, (int, float)) and 0.0 <= float(value) <= 1.0) or math.isnan(value):
        raise ValueError(f"{what} must be a probability in [0, 1], got {value!r}")
    return float(value)


def _parse_float(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{what} must be a number, got {text!r}") from None


@register_loss_model
class Ideal(LossModel):
    """Every copy is delivered."""

    name = "ideal"
    label = "ideal"
    rank = 0
    #: The bus may skip calling ``deliver`` for a lossless model (no state, no draws).
    lossless = True

    def deliver(self, sender, receiver, sender_cell, receiver_cell) -> bool:
        return True


@register_loss_model
class Bernoulli(LossModel):
    """Independent loss: each directed copy is dropped with probability ``p_drop``."""

    name = "bernoulli"
    label = "Bernoulli"
    example_level = "0.3"
    rank = 1

    @classmethod
    def severity_level(cls, severity):
        return severity / 100.0

    def __init__(self, p_drop: float):
        self.p_drop = _probability(p_drop, "bernoulli p_drop")

    @property
    def level(self) -> float:
        return self.p_drop

    def deliver(self, sender, receiver, sender_cell, receiver_cell) -> bool:
        return self.uniform() >= self.p_drop

    def deliver_many(self, sender, receivers, positions) -> list[int]:
        """One draw per receiver, in order, taken from the buffer in one slice."""
        p_drop, kept = self.p_drop, []
        for receiver, u in zip(receivers, self.uniform.take(len(receivers))):
            if u >= p_drop:
                kept.append(receiver)
        return kept

    @classmethod
    def from_level(cls, text):
        if not text:
            raise ValueError("bernoulli needs a drop probability, e.g. bernoulli:0.25")
        return cls(_parse_float(text, "bernoulli p_drop"))


@register_loss_model
class GilbertElliott(LossModel):
    """Burst loss: a two-state (GOOD delivers, BAD drops) Markov chain per directed link.

    Parameterised either by stationary drop fraction ``p_drop`` and lag-one state
    correlation ``rho`` (``p_GG = 1-(1-rho) p``, ``p_BB = rho+(1-rho) p``), or directly
    by ``p_gg``/``p_bb`` (the frozen variant of the pre-allocation study). Each link
    starts from its stationary distribution; the state is read, then it transitions,
    once per droppable copy on that link (message-clocked).
    """

    name = "gilbert_elliott"
    label = "Gilbert-Elliott"
    example_level = "0.3"
    extra_keys = ("rho",)
    rank = 2

    @classmethod
    def severity_level(cls, severity):
        return severity / 100.0

    @classmethod
    def channel_text(cls, level, rho: float | None = None):
        if rho is None or level is None:
            return super().channel_text(level)
        return f"{cls.name}:p={float(level)!r},rho={float(rho)!r}"

    def __init__(self, p_drop: float | None = None, rho: float = 0.8,
                 p_gg: float | None = None, p_bb: float | None = None):
        if p_drop is not None:
            if p_gg is not None or p_bb is not None:
                raise ValueError("gilbert_elliott takes either p_drop (and rho) or p_gg and p_bb, not both")
            p = _probability(p_drop, "gilbert_elliott p_drop")
            r = _probability(rho, "gilbert_elliott rho")
            p_gg, p_bb = 1.0 - (1.0 - r) * p, r + (1.0 - r) * p
        elif p_gg is None or p_bb is None:
            raise ValueError("gilbert_elliott needs p_drop, or both p_gg and p_bb")
        self.p_gg = _probability(p_gg, "gilbert_elliott p_gg")
        self.p_bb = _probability(p_bb, "gilbert_elliott p_bb")
        if self.p_gg == 1.0 and self.p_bb == 1.0:
            raise ValueError("gilbert_elliott with p_gg = p_bb = 1 has no stationary distribution")
        self.p_drop_nominal = p_drop
        self.rho = rho if p_drop is not None else None

    @property
    def stationary_bad(self) -> float:
        """Stationary probability of BAD: ``(1-p_GG) / ((1-p_GG) + (1-p_BB))``."""
        leave_good, leave_bad = 1.0 - self.p_gg, 1.0 - self.p_bb
        return leave_good / (leave_good + leave_bad)

    @property
    def level(self) -> float:
        return self.p_drop_nominal if self.p_drop_nominal is not None else self.stationary_bad

    def bind(self, n_robots, rng):
        super().bind(n_robots, rng)
        pi_bad = self.stationary_bad
        self._bad = [[self.uniform() < pi_bad for _ in range(n_robots)] for _ in range(n_robots)]

    def link_states(self) -> list[list[bool]]:
        """Whether each ``(sender, receiver)`` link is in the bad state now (a copy)."""
        return [list(row) for row in self._bad]

    def deliver(self, sender, receiver, sender_cell, receiver_cell) -> bool:
        bad = self._bad[sender][receiver]
        stay = self.p_bb if bad else self.p_gg
        self._bad[sender][receiver] = bad if self.uniform() < stay else not bad
        return not bad

    def deliver_many(self, sender, receivers, positions) -> list[int]:
        """:meth:`deliver` per receiver in order, the draws taken from the buffer in one slice."""
        links, p_bb, p_gg, kept = self._bad[sender], self.p_bb, self.p_gg, []
        for receiver, u in zip(receivers, self.uniform.take(len(receivers))):
            bad = links[receiver]
            links[receiver] = bad if u < (p_bb if bad else p_gg) else not bad
            if not bad:
                kept.append(receiver)
        return kept

    @classmethod
    def from_level(cls, text):
        if not text:
            raise ValueError("gilbert_elliott needs p_drop (e.g. gilbert_elliott:0.25) or pgg=..,pbb=..")
        if "=" not in text:
            return cls(p_drop=_parse_float(text, "gilbert_elliott p_drop"))
        fields = {}
        for part in text.split(","):
            key, _, value = part.partition("=")
            key = key.strip().lower()
            if key not in ("pgg", "pbb", "p", "rho"):
                raise ValueError(f"gilbert_elliott: unknown field {key!r} (use pgg=,pbb= or p=,rho=)")
            fields[key] = _parse_float(value, f"gilbert_elliott {key}")
        if "p" in fields:
            return cls(p_drop=fields["p"], rho=fields.get("rho", 0.8))
        return cls(p_gg=fields.get("pgg"), p_bb=fields.get("pbb"))


@register_loss_model
class Rayleigh(LossModel):
    """Log-distance path loss with Rayleigh fading (docs/benchmark.md, "Communication").

    ``d_m = max(d0, dist * s_c)``, ``PL = L0 + 10 eta log10(d_m/d0)``,
    ``P_rx = P_tx - PL + 10 log10(h)``, ``h ~ Exp(1)``; delivered iff ``P_rx >= P_sens``.
    Equivalent closed form used here: delivered iff ``h >= 10^((P_sens - P_tx + PL)/10)``.
    """

    name = "rayleigh"
    label = "Rayleigh"
    example_level = "-45"
    level_unit = "dBm"
    rank = 3

    def __init__(self, p_sens_dbm: float, l0_db: float = 40.0, eta: float = 3.0,
                 d0_m: float = 1.0, cell_m: float = 1.0, p_tx_dbm: float = 30.0):
        if not math.isfinite(p_sens_dbm) or not -200.0 <= p_sens_dbm <= 100.0:
            raise ValueError(f"rayleigh P_sens must be a dBm value in [-200, 100], got {p_sens_dbm!r}")
        self.p_sens_dbm = float(p_sens_dbm)
        self._thresholds: dict[tuple[int, int], float] = {}  # per cell offset (deliver_many)
        self.l0_db, self.eta, self.d0_m, self.cell_m, self.p_tx_dbm = l0_db, eta, d0_m, cell_m, p_tx_dbm

    @property
    def level(self) -> float:
        return self.p_sens_dbm

    def threshold(self, distance_cells: float) -> float:
        """Fading gain ``h`` needed for delivery at a Euclidean cell distance."""
        d_m = max(self.d0_m, distance_cells * self.cell_m)
        path_loss = self.l0_db + 10.0 * self.eta * math.log10(d_m / self.d0_m)
        return 10.0 ** ((self.p_sens_dbm - self.p_tx_dbm + path_loss) / 10.0)

    def delivery_probability(self, distance_cells: float) -> float:
        return math.exp(-self.threshold(distance_cells))

    def deliver(self, sender, receiver, sender_cell, receiver_cell) -> bool:
        distance = math.hypot(sender_cell[0] - receiver_cell[0], sender_cell[1] - receiver_cell[1])
        # h ~ Exp(1) by inversion of a uniform draw: h = -ln(1 - u).
        return -math.log1p(-self.uniform()) >= self.threshold(distance)

    def deliver_many(self, sender, receivers, positions) -> list[int]:
        """:meth:`deliver` per receiver, with one buffer slice and the thresholds cached.

        The threshold depends only on the cell offset ``(dx, dy)`` between the two robots
        (a few hundred values on a grid), so it is computed once per offset with the same
        expression as :meth:`deliver`, and the same draws decide in the same order.
        """
        cache = self._thresholds
        sx, sy = positions[sender]
        kept, log1p = [], math.log1p
        for receiver, u in zip(receivers, self.uniform.take(len(receivers))):
            rx, ry = positions[receiver]
            offset = (sx - rx, sy - ry)
            threshold = cache.get(offset)
            if threshold is None:
                threshold = cache[offset] = self.threshold(math.hypot(*offset))
            if -log1p(-u) >= threshold:
                kept.append(receiver)
        return kept

    @classmethod
    def from_level(cls, text):
        if not text:
            raise ValueError("rayleigh needs a receiver sensitivity in dBm, e.g. rayleigh:-50.66")
        return cls(_parse_float(text, "rayleigh P_sens"))
