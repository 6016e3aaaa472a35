"""Allocators: the base contract, the registry and the six published methods.

Register a new allocator with :func:`register` (a class decorator) in your own module,
or expose it from a package through the ``mrtabench.allocators`` entry point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from ..registry import Registry
from .base import EPS, REWARD, Allocator, AllocatorMessage, RobotView, make_view

ALLOCATORS: Registry[type[Allocator]] = Registry("allocator", "mrtabench.allocators")
OBJECTIVES = ("minmax", "minsum")


def register(cls: type[Allocator]) -> type[Allocator]:
    """Class decorator: add an :class:`Allocator` subclass to the registry under ``cls.name``."""
    if not (isinstance(cls, type) and issubclass(cls, Allocator)):
        raise TypeError(f"{cls!r} is not an Allocator subclass")
    ALLOCATORS.add(cls.name, cls)
    return cls


def get_allocator(name: str) -> type[Allocator]:
    return ALLOCATORS.get(name)


@dataclass(frozen=True)
class AllocatorSetting:
    """A resolved allocator setting: name, route objective, record label and parameters.

    ``objective`` is the route objective the robots optimise (``minmax``/``minsum``);
    ``record_objective`` is what the trial record carries (``shared`` for methods with
    one implementation for both objectives, SPEC 6).
    """

    name: str
    objective: str
    record_objective: str
    params: Mapping[str, object] = field(default_factory=dict)

    def build(self) -> Allocator:
        return get_allocator(self.name)(**dict(self.params))

    def params_text(self) -> str:
        return ";".join(f"{k}={self.params[k]}" for k in sorted(self.params))


def resolve_setting(name: str, objective: str = "minmax", **overrides) -> AllocatorSetting:
    """Resolve defaults for ``name`` under ``objective`` and apply explicit overrides.

    Raises:
        UnknownNameError: unknown allocator name.
        ValueError: unknown objective or parameter.
    """
    cls = get_allocator(name)
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; expected one of {', '.join(OBJECTIVES)}")
    defaults = cls.default_params
    base = dict(defaults.get(objective, defaults.get("shared", {})))
    for key, value in overrides.items():
        if value is None:
            continue
        if key not in base:
            known = ", ".join(sorted(base)) or "none"
            raise ValueError(f"allocator {name!r} has no parameter {key!r} (parameters: {known})")
        base[key] = value
    record_objective = objective if cls.objective_specific else "shared"
    return AllocatorSetting(name, objective, record_objective, base)


# The six published methods register themselves on import.
from . import acbba, cbaa, dga, dmchba, hipc, pi  # noqa: E402,F401

__all__ = [
    "ALLOCATORS", "EPS", "REWARD", "Allocator", "AllocatorMessage", "AllocatorSetting",
    "OBJECTIVES", "RobotView", "get_allocator", "make_view", "register", "resolve_setting",
]
