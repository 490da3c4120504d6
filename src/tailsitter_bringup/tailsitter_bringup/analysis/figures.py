"""Paper-style PNG figures of one recorded run (matplotlib, Agg backend, no display needed).

Each figure is a column of subplots over sim time, like the paper's Figures 5-19: one
subplot per variable, SI units on the axes, events drawn as vertical lines and a mission's
modes (``mode:<name>`` events) as shaded spans. Input is a
``bagread.RunData``; each ``figure_*`` function writes one PNG and returns its path, or
``None`` when the run lacks the topics it needs.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402

from tailsitter_awpid.mission import MODE_EVENT, SEGMENT_EVENT  # noqa: E402  (a mission's modes, route segments)
from tailsitter_bringup.analysis.bagread import Event, RunData, Series  # noqa: E402

DPI = 120
UNITS = {"pn": "m", "pe": "m", "pd": "m", "u": "m/s", "v": "m/s", "w": "m/s",
         "p": "rad/s", "q": "rad/s", "r": "rad/s", "phi": "rad", "theta": "rad", "psi": "rad",
         "Va": "m/s", "h": "m", "delta_a": "rad", "delta_e": "rad", "delta_t": "0..1",
         "delta_r": "rad"}
SYMBOLS = {"pn": "$p_n$", "pe": "$p_e$", "pd": "$p_d$", "phi": r"$\phi$", "theta": r"$\theta$",
           "psi": r"$\psi$", "Va": "$V_a$", "delta_a": r"$\delta_a$", "delta_e": r"$\delta_e$",
           "delta_t": r"$\delta_t$", "delta_r": r"$\delta_r$"}
GROUPS = {
    "position": ("pn", "pe", "pd"),
    "velocity": ("u", "v", "w"),
    "rates": ("p", "q", "r"),
    "attitude": ("phi", "theta", "psi"),
}
GROUP_TITLES = {"position": "inertial position (NED)", "velocity": "body velocity (FRD)",
                "rates": "body rates", "attitude": "attitude (ZYX Euler)"}
#: Graph bookkeeping on the events topic, not part of the flight: not drawn.
GRAPH_EVENTS = ("ready",)
#: A mission's mode changes (shaded spans) and route segments (in the top view only).
MODE_EVENT, SEGMENT_EVENT = "mode:", "segment:"
_MODE_COLORS = matplotlib.colormaps["Pastel1"].colors
MAX_EVENT_LINES = 10
_EVENT_COLORS = matplotlib.colormaps["Dark2"].colors


@dataclass(frozen=True)
class Figure:
    """A written figure: file path and the caption used in report.md."""

    path: Path
    caption: str


def _label(name: str) -> str:
    return f"{SYMBOLS.get(name, '$' + name + '$')} [{UNITS.get(name, '-')}]"


def mode_spans(events: Sequence[Event], t_end: float) -> list[tuple[str, float, float]]:
    """(mode, start s, end s) of each mode a mission flew, from its ``mode:`` events."""
    starts = [(e.kind[len(MODE_EVENT):], e.t) for e in events if e.kind.startswith(MODE_EVENT)]
    return [(name, t, starts[i + 1][1] if i + 1 < len(starts) else t_end) for i, (name, t) in enumerate(starts)]


def _shade_modes(axes: Sequence, events: Sequence[Event]) -> None:
    """Each mode's span shaded on every subplot, one legend entry per mode on the first."""
    t_end = axes[0].get_xlim()[1]
    colors: dict[str, tuple] = {}
    for name, t0, t1 in mode_spans(events, t_end):
        new = name not in colors
        color = colors.setdefault(name, _MODE_COLORS[len(colors) % len(_MODE_COLORS)])
        for ax in axes:
            ax.axvspan(t0, t1, color=color, alpha=0.5, lw=0, zorder=0,
                       label=name if new and ax is axes[0] else None)


def _mark_events(axes: Sequence, events: Sequence[Event]) -> None:
    """Flight events on every subplot, one legend entry per kind on the first: a dotted line
    per event, or for a kind with more than MAX_EVENT_LINES a shaded span from its first to
    its last occurrence; a mission's modes as shaded spans (:func:`_shade_modes`)."""
    _shade_modes(axes, events)
    by_kind: dict[str, list[float]] = {}
    for e in events:
        if e.kind not in GRAPH_EVENTS and not e.kind.startswith((MODE_EVENT, SEGMENT_EVENT)):
            by_kind.setdefault(e.kind, []).append(e.t)
    for ax in axes:
        for i, (kind, times) in enumerate(by_kind.items()):
            color = _EVENT_COLORS[i % len(_EVENT_COLORS)]
            first = ax is axes[0]
            if len(times) > MAX_EVENT_LINES:
                ax.axvspan(min(times), max(times), color=color, alpha=0.12, lw=0,
                           label=f"{kind} ({len(times)}x)" if first else None)
                continue
            for j, t in enumerate(times):
                ax.axvline(t, color=color, lw=0.8, ls=":", label=kind if first and j == 0 else None)


def _column(series: Series, name: str) -> np.ndarray:
    """A column to plot; roll and yaw read from a quaternion (within [-pi, pi]) are unwrapped
    so a crossing of +-pi is not drawn as a jump. Estimates outside that range are the
    network's own values and are drawn as they are."""
    values = series.column(name)
    if name in ("phi", "psi") and np.all(np.abs(values) <= np.pi):
        return np.unwrap(values)
    return values


def _finish(fig, axes: Sequence, events: Sequence[Event], title: str, path: Path) -> Path:
    """Events, title, legend, time label; write the PNG and free the figure."""
    _mark_events(axes, events)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    axes[0].legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _time_plot(path: Path, title: str, names: Sequence[str], curves: Sequence[tuple[str, Series, dict]],
               events: Sequence[Event]) -> Path:
    """One subplot per name; ``curves`` are (legend label, series, plot kwargs)."""
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7.5, 2.1 * len(names) + 0.6),
                             squeeze=False, layout="constrained")
    axes = list(axes[:, 0])
    for ax, name in zip(axes, names):
        for label, series, style in curves:
            if name in series.labels:
                ax.plot(series.t, _column(series, name), label=label, **style)
        ax.set_ylabel(_label(name))
        ax.grid(True, lw=0.3)
    return _finish(fig, axes, events, title, path)


def identification_figures(run: RunData, out: Path) -> list[Figure]:
    """True state vs WNN estimate per group (paper Figures 5-8 and 12-15)."""
    true, estimate = run.y12("state"), run.wnn_y12()
    if estimate is None:
        return []
    figures = []
    for group, names in GROUPS.items():
        path = _time_plot(out / f"identification_{group}.png",
                          f"Online identification: {GROUP_TITLES[group]}", names,
                          [("true", true, {"color": "k", "lw": 1.2}),
                           ("WNN estimate", estimate, {"color": "tab:red", "lw": 1.0, "ls": "--"})],
                          run.events)
        figures.append(Figure(path, f"True state vs WNN estimate, {GROUP_TITLES[group]}"))
    return figures


def _airspeed_altitude(series: Series) -> Series:
    """Va = |body velocity| (no wind) and h = -pd of an x13 series."""
    va = np.linalg.norm(series.values[:, 3:6], axis=1)
    return Series(series.t_ns, np.column_stack((va, -series.values[:, 2])), ("Va", "h"))


def tracking_figures(run: RunData, out: Path) -> list[Figure]:
    """Reference vs output per group, and Va / h (paper Figures 9-11 and 16-19)."""
    reference = run.y12("reference")
    if reference is None:
        return []
    true = run.y12("state")
    curves = [("reference", reference, {"color": "tab:blue", "lw": 1.2, "ls": "--"}),
              ("output (true state)", true, {"color": "k", "lw": 1.0})]
    figures = []
    for group, names in GROUPS.items():
        path = _time_plot(out / f"tracking_{group}.png", f"Tracking: {GROUP_TITLES[group]}", names,
                          curves, run.events)
        figures.append(Figure(path, f"Reference vs output, {GROUP_TITLES[group]}"))
    path = _time_plot(out / "tracking_airspeed_altitude.png", "Tracking: airspeed and altitude",
                      ("Va", "h"),
                      [("reference", _airspeed_altitude(run.reference), curves[0][2]),
                       ("output (true state)", _airspeed_altitude(run.state), curves[1][2])],
                      run.events)
    figures.append(Figure(path, "Reference vs output, airspeed and altitude"))
    return figures


def gains_figure(run: RunData, out: Path) -> list[Figure]:
    """kp, ki, kd of every channel over time (one subplot per gain)."""
    gains = run.gains
    if gains is None:
        return []
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.5, 6.9), layout="constrained")
    for ax, (k, gain) in zip(axes, enumerate(("kp", "ki", "kd"))):
        for j, label in enumerate(gains.labels[k::3]):
            ax.plot(gains.t, gains.values[:, 3 * j + k], label=label.split(".")[0])
        ax.set_ylabel(f"${gain[0]}_{gain[1]}$ [act. unit / err. unit]")
        ax.grid(True, lw=0.3)
    path = _finish(fig, list(axes), run.events, "Adaptive PID gains", out / "gains.png")
    return [Figure(path, "Adaptive PID gains kp, ki, kd per channel")]


Limits = dict[str, dict[str, tuple[float, float]]]
"""Actuator bounds by source ("vehicle", "controller") and input name: (lower, upper)."""
_LIMIT_STYLES = {"vehicle": {"color": "tab:red", "ls": "--"}, "controller": {"color": "tab:orange", "ls": "-."}}


def actuators_figure(run: RunData, out: Path, limits: Limits) -> list[Figure]:
    """Actuator commands with their limits: the vehicle's (what the plant clips to) and the
    controller's channel bounds where given."""
    act = run.actuators
    if act is None:
        return []
    fig, axes = plt.subplots(len(act.labels), 1, sharex=True, figsize=(7.5, 2.0 * len(act.labels) + 0.6),
                             squeeze=False, layout="constrained")
    axes = list(axes[:, 0])
    for ax, name in zip(axes, act.labels):
        ax.step(act.t, act.column(name), where="post", color="k", lw=1.0, label="command")
        for source, bounds in limits.items():
            if name in bounds:
                for i, bound in enumerate(bounds[name]):
                    ax.axhline(bound, lw=0.8, label=f"{source} limit" if i == 0 else None,
                               **_LIMIT_STYLES.get(source, {"color": "tab:gray", "ls": ":"}))
        ax.set_ylabel(_label(name))
        ax.grid(True, lw=0.3)
    path = _finish(fig, axes, run.events, "Actuator commands", out / "actuators.png")
    return [Figure(path, "Actuator commands and limits")]


def _equal_box(ax, points: np.ndarray) -> None:
    """Equal scales on the three axes: the box's sides in proportion to the data's extents
    (a 1 cm altitude wobble over a 200 m cruise stays flat)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = np.maximum(hi - lo, 1e-3 * max(float(np.max(hi - lo)), 1.0))
    for setter, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, lo + extent):
        setter(a, b)
    ax.set_box_aspect(tuple(extent))


def trajectory_figure(run: RunData, out: Path) -> list[Figure]:
    """3-D trajectory (north, east, altitude) with equal scales on all three axes, with the
    reference path when recorded."""
    fig = plt.figure(figsize=(7.0, 6.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    x = run.state.values
    ax.plot(x[:, 0], x[:, 1], -x[:, 2], color="k", lw=1.2, label="flown")
    points = [np.column_stack((x[:, 0], x[:, 1], -x[:, 2]))]
    if run.reference is not None:
        r = run.reference.values
        ax.plot(r[:, 0], r[:, 1], -r[:, 2], color="tab:blue", ls="--", lw=1.0, label="reference")
        points.append(np.column_stack((r[:, 0], r[:, 1], -r[:, 2])))
    ax.scatter(*x[0, :2], -x[0, 2], color="tab:green", label="start")
    ax.scatter(*x[-1, :2], -x[-1, 2], color="tab:red", label="end")
    finite = np.concatenate(points)
    finite = finite[np.all(np.isfinite(finite), axis=1)]
    if len(finite):
        _equal_box(ax, finite)
    ax.set_xlabel("north $p_n$ [m]")
    ax.set_ylabel("east $p_e$ [m]")
    ax.set_zlabel("altitude $h$ [m]")
    ax.set_title("3-D trajectory (equal scales)")
    ax.legend(loc="best", fontsize=8)
    path = out / "trajectory_3d.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return [Figure(path, "3-D trajectory, equal scales on all axes")]


def route_figure(run: RunData, out: Path, waypoints: Sequence[tuple[float, float]] | None) -> list[Figure]:
    """Top view (east right, north up, equal scales) of the flight against a route's waypoints,
    the modes coloured along the track; none without a route."""
    if not waypoints:
        return []
    fig, ax = plt.subplots(figsize=(7.0, 6.0), layout="constrained")
    x, t = run.state.values, run.state.t
    w = np.array(waypoints, dtype=float)
    ax.plot(w[:, 1], w[:, 0], color="tab:gray", ls="--", marker="s", lw=0.8, label="waypoints (legs)")
    if run.reference is not None:
        r = run.reference.values
        ax.plot(r[:, 1], r[:, 0], color="tab:blue", lw=0.8, alpha=0.6, label="reference")
    spans = mode_spans(run.events, float(t[-1]) + 1.0) or [("flown", float(t[0]), float(t[-1]) + 1.0)]
    colors = matplotlib.colormaps["tab10"].colors
    for i, (name, t0, t1) in enumerate(spans):
        keep = (t >= t0) & (t <= t1)
        ax.plot(x[keep, 1], x[keep, 0], color=colors[i % len(colors)], lw=1.4,
                label=name if name not in [s[0] for s in spans[:i]] else None)
    ax.scatter(w[0, 1], w[0, 0], color="k", marker="*", s=80, zorder=3, label="pad / start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east $p_e$ [m]")
    ax.set_ylabel("north $p_n$ [m]")
    ax.set_title("Route: top view")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=8)
    path = out / "route_top_view.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return [Figure(path, "Top view of the flight against the route's waypoints, by mode")]


def all_figures(run: RunData, out: Path, limits: Limits,
                waypoints: Sequence[tuple[float, float]] | None = None) -> list[Figure]:
    """Every figure the run's topics allow, written into ``out`` (the top view with a route's
    ``waypoints``, NED north, east in m)."""
    out.mkdir(parents=True, exist_ok=True)
    return [*identification_figures(run, out), *tracking_figures(run, out), *gains_figure(run, out),
            *actuators_figure(run, out, limits), *trajectory_figure(run, out),
            *route_figure(run, out, waypoints)]
