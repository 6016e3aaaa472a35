"""The report's figures with matplotlib: each function draws on a given ``Axes`` and returns it.

The list of figures: docs/benchmark.md, "Outputs".

No function calls ``pyplot`` (so nothing here touches global figure state or needs a
display); callers make a :class:`matplotlib.figure.Figure` (see :func:`new_figure`),
which renders with the Agg/SVG canvases on save. Inputs are the frames of
:class:`run.Analysis`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .config import SEVERITIES, get_outcome
from .frames import channel_label

_MARKERS = "osD^vP*Xh<>"


def new_figure(n_axes: int = 1, width_in: float = 6.4, height_in: float = 4.0, ncols: int | None = None):
    """A pyplot-free figure with ``n_axes`` axes in a grid; returns ``(figure, [axes])``."""
    ncols = ncols or min(n_axes, 3)
    nrows = int(np.ceil(n_axes / ncols))
    fig = Figure(figsize=(width_in * ncols, height_in * nrows), layout="constrained")
    axes = [fig.add_subplot(nrows, ncols, i + 1) for i in range(n_axes)]
    return fig, axes


def _colors(methods) -> dict:
    from matplotlib import colormaps
    cmap = colormaps["tab10"]
    return {m: cmap(i % 10) for i, m in enumerate(sorted(methods))}


def plot_severity(ax: Axes, summary: pd.DataFrame, view: str, outcome: str, family: str,
                  scale: str | None = None) -> Axes:
    """Mean outcome vs severity ``q`` for one channel family, one line per method, 95% CI band.

    Ideal records are drawn at ``q = 0``. ``scale`` (e.g. ``g19|N4|M10``) selects one team
    scale when the summary holds several (default: the most common).
    """
    s = summary[(summary["view"] == view) & (summary["outcome"] == outcome)
                & summary["comm_model"].isin([family, "ideal"])].copy()
    s["scale"] = s["condition"].str.split("|", n=1).str[1]
    if "part" in s.columns and (s["comm_model"] == family).any():
        s = s[s["part"] == s.loc[s["comm_model"] == family, "part"].mode().iloc[0]]
    if scale is None and not s.empty:
        scale = s.loc[s["comm_model"] == family, "scale"].mode().iloc[0]
    s = s[s["scale"] == scale]
    s["q"] = np.where(s["comm_model"] == "ideal", 0.0, s["severity"])
    colors = _colors(s["method"].unique())
    for i, (method, sub) in enumerate(s.sort_values("q").groupby("method", sort=True)):
        ax.plot(sub["q"], sub["mean"], marker=_MARKERS[i % len(_MARKERS)], ms=4, color=colors[method], label=method)
        ax.fill_between(sub["q"], sub["ci_low"], sub["ci_high"], color=colors[method], alpha=0.15, lw=0)
    ax.set_xlabel("severity q" + (" (P_sens index)" if family == "rayleigh" else " (% drop)"))
    ax.set_ylabel(get_outcome(outcome).label)
    ax.set_title(f"{channel_label(family, 0).split(' ')[0]} ({view} view, {scale})", fontsize=10)
    ax.set_xticks([q for q in SEVERITIES if q in set(s["q"])] or list(SEVERITIES))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncols=2)
    return ax


def plot_tradeoff(ax: Axes, summary: pd.DataFrame, view: str = "minmax", conditions=None,
                  outcome: str = "s_max") -> Axes:
    """Mean ``S_max`` vs mean ``M_step`` per method, one marker per condition."""
    s = summary[summary["view"] == view]
    if conditions is None:
        conditions = list(dict.fromkeys(s["condition"]))
    s = s[s["condition"].isin(list(conditions))]
    colors = _colors(s["method"].unique())
    for j, condition in enumerate(conditions):
        c = s[s["condition"] == condition]
        y = c[c["outcome"] == outcome].set_index("method")["mean"]
        x = c[c["outcome"] == "m_step"].set_index("method")["mean"]
        both = y.index.intersection(x.index)
        for method in both:
            ax.scatter(x[method], y[method], color=colors[method], marker=_MARKERS[j % len(_MARKERS)], s=40,
                       edgecolor="k", linewidth=0.4)
        ax.plot([], [], ls="", marker=_MARKERS[j % len(_MARKERS)], color="0.4", label=condition.split("|")[0])
    for method, color in colors.items():
        ax.plot([], [], ls="", marker="s", color=color, label=method)
    ax.set_xlabel(get_outcome("m_step").label)
    ax.set_ylabel(get_outcome(outcome).label)
    ax.set_title(f"travel vs publication intensity ({view} view)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncols=2)
    return ax


def plot_degradation_heatmap(ax: Axes, degradation: pd.DataFrame, view: str, outcome: str,
                             index: str = "prds") -> Axes:
    """Heatmap of PRDS or PRDA: methods x channel families, annotated with the values."""
    d = degradation[(degradation["view"] == view) & (degradation["outcome"] == outcome)]
    table = d.pivot_table(index="method", columns="family", values=index, aggfunc="mean")
    values = table.to_numpy(dtype=float)
    limit = np.nanmax(np.abs(values)) if np.isfinite(values).any() else 1.0
    image = ax.imshow(values, cmap="RdBu_r", vmin=-limit, vmax=limit, aspect="auto")
    ax.set_xticks(range(table.shape[1]), [channel_label(f, 0).split(" ")[0] for f in table.columns], fontsize=8)
    ax.set_yticks(range(table.shape[0]), table.index, fontsize=8)
    for (i, j), v in np.ndenumerate(values):
        if np.isfinite(v):
            ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8,
                    color="white" if abs(v) > 0.6 * limit else "black")
    ax.set_title(f"{index.upper()} of {outcome} ({view} view)", fontsize=10)
    ax.figure.colorbar(image, ax=ax, shrink=0.8, label="% per severity point" if index == "prds" else "PRDA")
    return ax


def plot_prealloc_bars(ax: Axes, reliability: pd.DataFrame, n_targets: int | None = None) -> Axes:
    """Viable (light) and stable (dark) share per method, grouped by treatment."""
    r = reliability if n_targets is None else reliability[reliability["n_targets"] == n_targets]
    treatments = list(dict.fromkeys(r["treatment"]))
    methods = sorted(r["method"].unique())
    colors = _colors(methods)
    width = 0.8 / max(len(methods), 1)
    for i, method in enumerate(methods):
        sub = r[r["method"] == method].set_index("treatment").reindex(treatments)
        x = np.arange(len(treatments)) + (i - (len(methods) - 1) / 2) * width
        ax.bar(x, sub["viable"] / sub["trials"], width, color=colors[method], alpha=0.35)
        ax.bar(x, sub["stable"] / sub["trials"], width, color=colors[method], label=method)
    ax.set_xticks(range(len(treatments)), [t.split(",")[0] for t in treatments], rotation=20, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("share of trials (dark: stable, light: viable)")
    ax.set_title("pre-allocation reliability" + (f" (M={n_targets})" if n_targets else ""), fontsize=10)
    ax.legend(fontsize=8, ncols=3)
    ax.grid(axis="y", alpha=0.3)
    return ax


def plot_c_term(ax: Axes, reliability: pd.DataFrame, by: str = "treatment", n_targets: int | None = 10) -> Axes:
    """Median ``C_term`` per method, by treatment (at ``n_targets``) or vs target count (ideal), log axis."""
    r = reliability
    colors = _colors(r["method"].unique())
    if by == "treatment":
        r = r if n_targets is None else r[r["n_targets"] == n_targets]
        treatments = list(dict.fromkeys(r["treatment"]))
        for i, (method, sub) in enumerate(r.groupby("method", sort=True)):
            sub = sub.set_index("treatment").reindex(treatments)
            ax.plot(range(len(treatments)), sub["median_c_term_s"], marker=_MARKERS[i % len(_MARKERS)],
                    color=colors[method], label=method)
        ax.set_xticks(range(len(treatments)), [t.split(",")[0] for t in treatments], rotation=20, fontsize=8)
        ax.set_title("median C_term per treatment" + (f" (M={n_targets})" if n_targets else ""), fontsize=10)
    elif by == "n_targets":
        ideal = r[r["comm_model"] == "ideal"]
        for i, (method, sub) in enumerate(ideal.groupby("method", sort=True)):
            sub = sub.sort_values("n_targets")
            ax.plot(sub["n_targets"], sub["median_c_term_s"], marker=_MARKERS[i % len(_MARKERS)],
                    color=colors[method], label=method)
        ax.set_xlabel("targets M")
        ax.set_title("median C_term vs target count (ideal)", fontsize=10)
    else:
        raise ValueError(f"by must be 'treatment' or 'n_targets', got {by!r}")
    ax.set_yscale("log")
    ax.set_ylabel("median C_term (s)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncols=2)
    return ax


def plot_computation(ax: Axes, computation: pd.DataFrame, column: str = "median_c_mission_s") -> Axes:
    """Execution-integrated computation (or calls) per method vs target load, log axis."""
    labels = {"median_c_mission_s": "median C_mission (s)", "median_calls": "median allocator calls N_C",
              "median_time_per_call_s": "median time per call (s)"}
    colors = _colors(computation["method"].unique())
    for i, (method, sub) in enumerate(computation.groupby("method", sort=True)):
        sub = sub.groupby("n_targets", as_index=False)[column].median()
        ax.plot(sub["n_targets"], sub[column], marker=_MARKERS[i % len(_MARKERS)], color=colors[method],
                label=method)
    ax.set_yscale("log")
    ax.set_xlabel("targets M")
    ax.set_ylabel(labels.get(column, column))
    ax.set_title(labels.get(column, column) + " vs target load (ideal)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncols=2)
    return ax


def plot_scale_heatmap(ax: Axes, summary: pd.DataFrame, view: str, method: str, comm_model: str = "ideal",
                       comm_level: float = 0.0, outcome: str = "s_max") -> Axes:
    """Grid size x team density (cells per robot ``g^2/N``) heatmap of one method's mean outcome."""
    s = summary[(summary["view"] == view) & (summary["outcome"] == outcome) & (summary["method"] == method)
                & (summary["comm_model"] == comm_model) & np.isclose(summary["comm_level"], comm_level)]
    if "cells_per_robot" in s.columns and s["cells_per_robot"].notna().any():
        s = s[s["cells_per_robot"].notna()]  # the designed sweep, not other parts at the same scale
    nominal = s["cells_per_robot"] if "cells_per_robot" in s.columns else pd.Series(np.nan, index=s.index)
    s = s.assign(density=nominal.fillna(s["grid_size"] ** 2 / s["n_robots"]).round().astype(int))
    table = s.pivot_table(index="grid_size", columns="density", values="mean", aggfunc="mean").sort_index()
    values = table.to_numpy(dtype=float)
    image = ax.imshow(values, cmap="viridis", aspect="auto", origin="lower")
    ax.set_xticks(range(table.shape[1]), [str(c) for c in table.columns], fontsize=8)
    ax.set_yticks(range(table.shape[0]), [str(i) for i in table.index], fontsize=8)
    for (i, j), v in np.ndenumerate(values):
        if np.isfinite(v):
            ax.text(j, i, f"{v:.1f}", ha="center", va="center", fontsize=8, color="white")
    ax.set_xlabel("cells per robot δ (N = ceil(g²/δ))")
    ax.set_ylabel("grid size g")
    ax.set_title(f"{method}: mean {outcome} ({channel_label(comm_model, comm_level)})", fontsize=10)
    ax.figure.colorbar(image, ax=ax, shrink=0.8)
    return ax
