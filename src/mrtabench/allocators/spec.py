"""The allocator registry and the one allocator setting shape, :class:`AllocatorSpec`.

An :class:`AllocatorSpec` is what every layer passes around when it means "this
allocator with these parameters under this objective": the CLI builds one, a campaign
plan builds one per setting, a worker receives one inside its trial payload, the
engine builds the robots' allocators from it and the record takes its ``params`` text
and ``implementation`` id from it. It is frozen and made of tuples and strings only, so
it pickles to a process pool or a Dask cluster as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..registry import Registry
from .base import Allocator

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
class AllocatorSpec:
    """One allocator setting: name, objectives, resolved parameters and record views.

    Attributes:
        name: registry name.
        objective: the route objective the robots optimise (``minmax``/``minsum``).
        record_objective: what the trial record carries: ``shared`` for a method with
            one implementation for both objectives (docs/benchmark.md, "Objectives and
            planning depth"), else ``objective``.
        params: every resolved parameter as ``(name, value)`` pairs sorted by name.
        views: the objective views (``minmax``/``minsum``) whose analysis uses this
            setting's records (both for a shared setting by default).
        explicit: the parameters a campaign config sets (sweep, params, overrides); only
            these appear in :attr:`key`, all resolved values are in :attr:`params_text`.
    """

    name: str
    objective: str
    record_objective: str
    params: tuple[tuple[str, Any], ...] = ()
    views: tuple[str, ...] = ()
    explicit: tuple[str, ...] = ()

    @property
    def allocator_class(self) -> type[Allocator]:
        return get_allocator(self.name)

    def build(self) -> Allocator:
        """A fresh allocator (one per robot); its constructor only stores the parameters."""
        return self.allocator_class(**dict(self.params))

    @property
    def param_dict(self) -> dict[str, Any]:
        return dict(self.params)

    @property
    def params_text(self) -> str:
        """``k=v;k=v`` sorted by name: the record's ``params`` column."""
        return ";".join(f"{k}={v}" for k, v in sorted(self.params))

    @property
    def key(self) -> str:
        """``name/record_objective[/k=v;...]`` with the explicitly set parameters (campaign cells)."""
        text = ";".join(f"{k}={v}" for k, v in sorted(self.params) if k in self.explicit)
        return f"{self.name}/{self.record_objective}" + (f"/{text}" if text else "")

    @property
    def implementation(self) -> str:
        """The versioned implementation id, e.g. ``cbaa/1`` (the record's ``implementation``)."""
        return self.allocator_class.implementation_id()


def resolve_setting(name: str, objective: str = "minmax", *, views: tuple[str, ...] | None = None,
                    explicit: tuple[str, ...] = (), **overrides) -> AllocatorSpec:
    """Resolve defaults for ``name`` under ``objective``, apply and validate overrides.

    ``None`` overrides are ignored (an unset CLI flag). Every value is checked by the
    class's :meth:`~.base.Allocator.validate_params`, so a bad value fails here, at
    parse or plan time, before any trial runs.

    Raises:
        UnknownNameError: unknown allocator name.
        ValueError: unknown objective; :class:`~mrtabench.params.ParamError` for an
            unknown parameter or a value outside its declared range.
    """
    cls = get_allocator(name)
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; expected one of {', '.join(OBJECTIVES)}")
    params = {**cls.defaults_for(objective), **{k: v for k, v in overrides.items() if v is not None}}
    params = cls.validate_params(params)
    record_objective = objective if cls.objective_specific else "shared"
    if views is None:
        views = OBJECTIVES if record_objective == "shared" else (objective,)
    return AllocatorSpec(name, objective, record_objective, tuple(sorted(params.items())), tuple(views),
                         tuple(explicit))


def with_params(spec: AllocatorSpec, params: Mapping[str, Any]) -> AllocatorSpec:
    """``spec`` with some parameters replaced (validated like :func:`resolve_setting`)."""
    merged = spec.allocator_class.validate_params({**spec.param_dict, **params})
    return AllocatorSpec(spec.name, spec.objective, spec.record_objective, tuple(sorted(merged.items())),
                         spec.views, spec.explicit)
