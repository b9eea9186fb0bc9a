"""Figures of a run: trajectory.png (report Fig. 6/8) and control.png (report Fig. 7).

trajectory.png: the whole run (planned paths, true and estimated track, waypoints, every boat's
true track with a dot each ``MARK_EVERY_S`` on it and on the own track, the boats' last
rectangles and safety ellipses), and under it one panel per moving boat at its closest
approach (both hulls there, an arrow along each heading, the hull-to-hull distance drawn and
labelled) and one at the closest static boat. Each boat is labelled with its id and, when the
summary has a ``colreg`` section, its encounter type and COLREG verdict.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, Polygon

from seahelm.geometry import closest_approach, closest_points, obstacle_corners, pose_corners
from seahelm.planning.path import PathEvaluator
from seahelm.runner import RunResult
from seahelm.summary import COLUMNS

__all__ = ["Approach", "approaches", "plot_control", "plot_trajectory", "trajectory_figure"]

MARK_EVERY_S = 60.0  # the time dots on the tracks
MAX_PANELS = 4  # closest-approach panels under the map
STILL_M = 0.1  # a boat whose track spans less than this is static: no track line
OWN = "tab:blue"
STATIC = "tab:red"
MOVING = ("tab:purple", "tab:brown", "tab:green", "tab:pink", "tab:olive", "tab:cyan")


@dataclass(frozen=True)
class Approach:
    """A boat's closest approach to the own vessel, hull to hull."""

    target: int  # the obstacle's id
    row: int  # of the table and of the boat's track
    t_s: float
    distance_m: float  # negative: the hulls overlap (a collision)
    moving: bool


def _col(result: RunResult, name: str) -> np.ndarray:
    return result.table[:, COLUMNS.index(name)]


def _own_poses(result: RunResult) -> np.ndarray:
    return np.column_stack([_col(result, n) for n in ("x_true_m", "y_true_m", "yaw_true_rad")])


def _moving(track: np.ndarray) -> bool:
    return bool(np.hypot(*np.ptp(track[:, 1:3], axis=0)) >= STILL_M)


def approaches(result: RunResult) -> list[Approach]:
    """Each boat's closest approach (those with a track and a known size), by id."""
    sizes = {o.id: (o.length_m, o.width_m) for o in result.obstacles}
    own = _own_poses(result)
    found = []
    for target, track in sorted(result.tracks.items()):
        if target not in sizes or not len(track) or not len(own):
            continue
        row, d = closest_approach(own, result.vessel_size_m, track[:, 1:4], sizes[target])
        found.append(Approach(target, row, float(track[row, 0]), d, _moving(track)))
    return found


def _verdicts(summary: dict[str, Any]) -> dict[int, str]:
    """Per target: its encounters' types and COLREG verdicts (the summary's ``colreg``)."""
    found: dict[int, list[str]] = {}
    for enc in (summary.get("colreg") or {}).get("encounters", []):
        failed = [r for r, v in sorted(enc.get("rules", {}).items()) if not v.get("pass", True)]
        verdict = "pass" if enc.get("pass") else "fail"
        if failed:
            verdict += f" (rule{'s' if len(failed) > 1 else ''} {', '.join(failed)})"
        found.setdefault(enc.get("target"), []).append(f"{enc.get('type')}, COLREG {verdict}")
    return {t: "; ".join(v) for t, v in found.items()}


def _colours(result: RunResult) -> dict[int, str]:
    moving = [i for i, tr in sorted(result.tracks.items()) if len(tr) and _moving(tr)]
    found = {i: MOVING[k % len(MOVING)] for k, i in enumerate(moving)}
    return {o.id: found.get(o.id, STATIC) for o in result.obstacles} | found


def _mark_rows(t_s: np.ndarray) -> np.ndarray:
    """The rows at which each whole ``MARK_EVERY_S`` is first reached."""
    if not len(t_s):
        return np.zeros(0, dtype=int)
    return np.searchsorted(t_s, np.arange(MARK_EVERY_S, t_s[-1] + 1e-9, MARK_EVERY_S))


@dataclass
class _Minutes:
    """The minute labels of the time dots, each left out where it would cover one already
    placed (closer than ``spacing_m``): tracks on top of each other stay readable."""

    spacing_m: float
    placed: list[tuple[float, float]]

    def draw(
        self, ax: Axes, t_s: np.ndarray, xy: np.ndarray, colour: str, label: str | None
    ) -> None:
        rows = _mark_rows(t_s)
        ax.plot(xy[rows, 0], xy[rows, 1], ".", color=colour, ms=5, label=label)
        for k in rows:
            x, y = float(xy[k, 0]), float(xy[k, 1])
            if any(np.hypot(x - u, y - v) < self.spacing_m for u, v in self.placed):
                continue
            self.placed.append((x, y))
            ax.annotate(
                f"{t_s[k] / 60.0:.0f}",
                (x, y),
                color=colour,
                fontsize=6,
                xytext=(2, -8),
                textcoords="offset points",
            )


def _draw_boats(ax: Axes, result: RunResult, minutes: _Minutes | None) -> None:
    """The moving boats' tracks (with their time dots), their last rectangles and safety
    ellipses; with ``minutes`` (the map), their names and the dots' minutes."""
    colours, verdicts = _colours(result), _verdicts(result.summary)
    labels = minutes is not None
    for target, track in sorted(result.tracks.items()):
        if not len(track) or not _moving(track):
            continue
        colour = colours[target]
        name = f"boat {target}" + (f": {verdicts[target]}" if target in verdicts else "")
        ax.plot(track[:, 1], track[:, 2], color=colour, lw=1.2, label=name if labels else None)
        if minutes is None:
            ax.plot(*track[_mark_rows(track[:, 0]), 1:3].T, ".", color=colour, ms=5)
            continue
        minutes.draw(ax, track[:, 0], track[:, 1:3], colour, None)
        ax.annotate(
            f"boat {target}",
            (track[0, 1], track[0, 2]),
            color=colour,
            fontsize=8,
            xytext=(4, 4),
            textcoords="offset points",
        )
    moving = {i for i, tr in result.tracks.items() if len(tr) and _moving(tr)}
    for i, ob in enumerate(result.obstacles):
        colour = colours.get(ob.id, STATIC)
        entry = "boat (last seen)" if labels and i == 0 else None
        ax.add_patch(
            Polygon(obstacle_corners(ob), closed=True, color=colour, alpha=0.8, label=entry)
        )
        if labels and ob.id not in moving:
            ax.annotate(
                f"boat {ob.id}",
                (ob.x_world_m, ob.y_world_m),
                color=colour,
                fontsize=8,
                xytext=(6, 6),
                textcoords="offset points",
            )
    for i, (ob, el) in enumerate(zip(result.obstacles, result.ellipses, strict=False)):
        colour = colours.get(ob.id, STATIC)
        ax.add_patch(
            Ellipse(
                tuple(el.center_world_m),
                2 * el.semi_major_m,
                2 * el.semi_minor_m,
                angle=float(np.degrees(el.yaw_rad)),
                fill=False,
                color=colour,
                ls=":",
                label="safety ellipse" if labels and i == 0 else None,
            )
        )


def _draw_scene(ax: Axes, result: RunResult, labels: bool) -> None:
    """The run on ``ax``: the map (``labels``: with the legend's names) or a panel."""
    for i, msg in enumerate(result.paths):
        pts = PathEvaluator.from_message(msg).sample(2000)
        label = "planned path" if labels and i == 0 else None
        ax.plot(pts[:, 0], pts[:, 1], "--", color="tab:gray", lw=1, label=label)
    x_est, y_est = _col(result, "x_est_m"), _col(result, "y_est_m")
    ax.plot(x_est, y_est, color="tab:orange", lw=1, label="estimated track" if labels else None)
    own = _own_poses(result)[:, :2]
    ax.plot(own[:, 0], own[:, 1], color=OWN, lw=1.5, label="true track" if labels else None)
    t_s = _col(result, "t_s")
    minutes = None
    if labels:
        tracks = [own, *(tr[:, 1:3] for tr in result.tracks.values() if len(tr))]
        span = float(np.ptp(np.vstack(tracks), axis=0).max()) if len(own) else 0.0
        minutes = _Minutes(0.025 * span, [])
        minutes.draw(ax, t_s, own, OWN, f"every {MARK_EVERY_S:.0f} s (label: minute)")
    else:
        ax.plot(*own[_mark_rows(t_s)].T, ".", color=OWN, ms=5)
    _draw_boats(ax, result, minutes)
    wps = np.array(result.waypoints_world_m)
    ax.plot(wps[:, 0], wps[:, 1], "k*", ms=12, label="waypoints" if labels else None)


def _draw_hulls(ax: Axes, result: RunResult, a: Approach, colour: str, text: bool) -> None:
    """Both hulls at the closest approach ``a``; with ``text`` (a panel), an arrow along each
    hull's heading and the gap between them, drawn and labelled."""
    size = {o.id: (o.length_m, o.width_m) for o in result.obstacles}[a.target]
    poses = (_own_poses(result)[a.row], result.tracks[a.target][a.row, 1:4])
    own, other = pose_corners(poses[0], result.vessel_size_m), pose_corners(poses[1], size)
    ax.add_patch(Polygon(own, closed=True, facecolor=OWN, edgecolor="k", lw=0.6, alpha=0.9))
    ax.add_patch(Polygon(other, closed=True, facecolor=colour, edgecolor="k", lw=0.6, alpha=0.6))
    if not text:
        return
    if a.moving:
        for (x, y, yaw), length, c in zip(
            poses, (result.vessel_size_m[0], size[0]), (OWN, colour), strict=True
        ):
            tip = (x + length * np.cos(yaw), y + length * np.sin(yaw))
            ax.annotate("", tip, (x, y), arrowprops={"arrowstyle": "->", "color": c, "lw": 1.2})
    if a.distance_m > 0.0:
        p, q = closest_points(own, other)
        ax.plot([p[0], q[0]], [p[1], q[1]], "k-", lw=1)
        where, label = 0.5 * (p + q), f"{a.distance_m:.1f} m"
    else:
        where, label = own.mean(axis=0), f"collision (overlap {-a.distance_m:.1f} m)"
    ax.annotate(
        label,
        (float(where[0]), float(where[1])),
        fontsize=8,
        xytext=(6, -10),
        textcoords="offset points",
        bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8},
    )


def _panels(result: RunResult) -> list[Approach]:
    """The closest approaches drawn under the map: the moving boats' (the closest first when
    more than fit), then the closest static boat's."""
    found = approaches(result)
    static = [a for a in found if not a.moving]
    moving = sorted((a for a in found if a.moving), key=lambda a: a.distance_m)
    room = MAX_PANELS - (1 if static else 0)
    chosen = sorted(moving[:room], key=lambda a: a.target)
    return [*chosen, min(static, key=lambda a: a.distance_m)] if static else chosen


def _draw_panel(ax: Axes, result: RunResult, a: Approach) -> None:
    colour = _colours(result).get(a.target, STATIC)
    _draw_scene(ax, result, labels=False)
    _draw_hulls(ax, result, a, colour, text=True)
    own = _own_poses(result)[a.row, :2]
    other = result.tracks[a.target][a.row, 1:3]
    centre = 0.5 * (own + other)
    half = max(15.0, 0.6 * float(np.hypot(*(other - own))) + 10.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal", adjustable="box")
    verdict = _verdicts(result.summary).get(a.target)
    head = f"boat {a.target}" + (f": {verdict}" if verdict else "" if a.moving else " (static)")
    ax.set_title(f"{head}\nclosest {a.distance_m:.1f} m at {a.t_s:.0f} s", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, alpha=0.3)


def _map_aspect(result: RunResult) -> float:
    """The map's height over its width: the run's extent's, within 0.35-0.8."""
    points = [_own_poses(result)[:, :2], np.array(result.waypoints_world_m).reshape(-1, 2)]
    points += [tr[:, 1:3] for tr in result.tracks.values() if len(tr)]
    width, height = np.ptp(np.vstack(points), axis=0)
    return float(np.clip(height / max(width, 1.0), 0.35, 0.8))


def trajectory_figure(result: RunResult) -> Figure:
    """The figure of trajectory.png (the caller closes it): the map, and under it a panel at
    each closest approach of :func:`_panels`."""
    panels = _panels(result)
    map_h = 13.0 * _map_aspect(result)
    if panels:
        fig = plt.figure(figsize=(13.0, map_h + 4.6))
        grid = fig.add_gridspec(2, MAX_PANELS, height_ratios=(map_h, 3.6))
        ax = fig.add_subplot(grid[0, :])
    else:
        fig, ax = plt.subplots(figsize=(13.0, map_h + 1.0))
    _draw_scene(ax, result, labels=True)
    colours = _colours(result)
    for a in panels:
        _draw_hulls(ax, result, a, colours.get(a.target, STATIC), text=False)
    ax.plot(_col(result, "x_true_m")[:1], _col(result, "y_true_m")[:1], "go", label="start")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{result.summary['scenario']} (seed {result.summary['seed']})")
    for i, a in enumerate(panels):
        _draw_panel(fig.add_subplot(grid[1, i]), result, a)
    handles, names = ax.get_legend_handles_labels()
    if 0 < len(panels) < MAX_PANELS:  # the legend in the row's free cells, off the map
        free = fig.add_subplot(grid[1, len(panels) :])
        free.axis("off")
        free.legend(handles, names, loc="upper left", fontsize=9, ncol=2 if len(names) > 10 else 1)
        fig.tight_layout()
    elif panels:  # under the panels, off the map
        fig.legend(handles, names, loc="lower center", fontsize=9, ncol=3, frameon=False)
        rows = -(-len(names) // 3)
        fig.tight_layout(rect=(0.0, 0.2 * rows / fig.get_figheight() + 0.01, 1.0, 1.0))
    else:
        ax.legend(handles, names, loc="upper left", fontsize=8, ncol=2 if len(names) > 8 else 1)
        fig.tight_layout()
    return fig


def plot_trajectory(result: RunResult, path: Path) -> None:
    """trajectory.png: :func:`trajectory_figure`, written to ``path``."""
    fig = trajectory_figure(result)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_control(result: RunResult, path: Path, force_limit: float) -> None:
    t = _col(result, "t_s")
    fig, axes = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    axes[0].plot(t, _col(result, "path_error_m"))
    axes[0].set_ylabel("||e|| [m]")
    axes[0].set_title("path-following error (eq. 9)")
    axes[1].plot(t, _col(result, "surge_cmd_mps") - _col(result, "surge_true_mps"))
    axes[1].set_ylabel("v_d - v [m/s]")
    axes[2].plot(t, _col(result, "yaw_rate_cmd_rps") - _col(result, "yaw_rate_true_rps"))
    axes[2].set_ylabel("w_d - w [rad/s]")
    for ax, name, label in (
        (axes[3], "surge_force_n", "u_f [N]"),
        (axes[4], "yaw_moment_nm", "u_tau [N m]"),
    ):
        ax.plot(t, _col(result, name))
        ax.axhline(force_limit, color="tab:red", ls=":", lw=1)
        ax.axhline(-force_limit, color="tab:red", ls=":", lw=1)
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
