"""Figures of a run: trajectory.png (report Fig. 6/8) and control.png (report Fig. 7)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Ellipse, Polygon

from seahelm.geometry import obstacle_corners
from seahelm.planning.path import PathEvaluator
from seahelm.runner import RunResult
from seahelm.summary import COLUMNS

__all__ = ["plot_control", "plot_trajectory"]


def _col(result: RunResult, name: str) -> np.ndarray:
    return result.table[:, COLUMNS.index(name)]


def _draw_scene(ax: Axes, result: RunResult, labels: bool) -> None:
    for i, msg in enumerate(result.paths):
        pts = PathEvaluator.from_message(msg).sample(2000)
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            "--",
            color="tab:gray",
            lw=1,
            label="planned path" if labels and i == 0 else None,
        )
    ax.plot(
        _col(result, "x_est_m"),
        _col(result, "y_est_m"),
        color="tab:orange",
        lw=1,
        label="estimated track" if labels else None,
    )
    ax.plot(
        _col(result, "x_true_m"),
        _col(result, "y_true_m"),
        color="tab:blue",
        lw=1.5,
        label="true track" if labels else None,
    )
    for i, (ob, el) in enumerate(zip(result.obstacles, result.ellipses, strict=False)):
        corners = obstacle_corners(ob)
        ax.add_patch(
            Polygon(
                corners,
                closed=True,
                color="tab:red",
                alpha=0.8,
                label="obstacle" if labels and i == 0 else None,
            )
        )
        ax.add_patch(
            Ellipse(
                tuple(el.center_world_m),
                2 * el.semi_major_m,
                2 * el.semi_minor_m,
                angle=float(np.degrees(el.yaw_rad)),
                fill=False,
                color="tab:red",
                ls=":",
                label="safety ellipse" if labels and i == 0 else None,
            )
        )
    wps = np.array(result.waypoints_world_m)
    ax.plot(wps[:, 0], wps[:, 1], "k*", ms=12, label="waypoints" if labels else None)


def plot_trajectory(result: RunResult, path: Path) -> None:
    """The whole run, with an inset around the closest approach to an obstacle."""
    fig, ax = plt.subplots(figsize=(9, 7))
    _draw_scene(ax, result, labels=True)
    ax.plot(_col(result, "x_true_m")[:1], _col(result, "y_true_m")[:1], "go", label="start")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{result.summary['scenario']} (seed {result.summary['seed']})")
    clearance = _col(result, "clearance_m")
    if result.obstacles and len(clearance) and np.isfinite(clearance).any():
        k = int(np.nanargmin(clearance))
        cx, cy = _col(result, "x_true_m")[k], _col(result, "y_true_m")[k]
        inset = ax.inset_axes((0.58, 0.05, 0.4, 0.4))
        _draw_scene(inset, result, labels=False)
        half = 30.0
        inset.set_xlim(cx - half, cx + half)
        inset.set_ylim(cy - half, cy + half)
        inset.set_aspect("equal")
        inset.set_title(f"closest approach: {clearance[k]:.1f} m", fontsize=8)
        inset.tick_params(labelsize=7)
    fig.tight_layout()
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
