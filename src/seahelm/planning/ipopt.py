"""How the spline planner drives IPOPT: its options, and the iteration callback that ends a
solve when the run is asked to stop.

A solve is bounded by its iterations (the same problem gives the same answer on any machine),
and by wall time only for a planner that runs against the wall clock. A run asked to stop
(Ctrl-C, SIGTERM: `seahelm.interrupt`) ends a solve at its next iteration (IPOPT's status
"User_Requested_Stop"); otherwise the callback does nothing, so the solve is unchanged.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from seahelm import interrupt

__all__ = ["StopOnSignal", "ipopt_options"]


class StopOnSignal(ca.Callback):
    """IPOPT's iteration callback: stop the solve when the run is asked to stop
    (`seahelm.interrupt`); else nothing, so the solve is unchanged."""

    def __init__(self, n_x: int, n_g: int) -> None:
        ca.Callback.__init__(self)
        self.n_x, self.n_g = n_x, n_g
        self.construct("stop_on_signal", {})

    def get_n_in(self) -> int:
        return int(ca.nlpsol_n_out())

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return str(ca.nlpsol_out(i))

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> Any:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.n_x)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.n_g)
        return ca.Sparsity(0, 0)  # lam_p: not passed

    def eval(self, arg: Any) -> list[int]:
        return [0 if interrupt.requested() is None else 1]


def ipopt_options(
    max_iterations: int, tolerance: float, max_solve_s: float | None, stop: StopOnSignal
) -> tuple[dict[str, Any], dict[str, Any]]:
    """IPOPT's options for a cold and for a warm-started solve (``max_solve_s`` None: no
    wall-time bound)."""
    common: dict[str, Any] = {
        "iteration_callback": stop,
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.max_iter": max_iterations,
        "ipopt.tol": tolerance,
        "ipopt.acceptable_tol": 10 * tolerance,
        "error_on_fail": False,
    }
    if max_solve_s is not None:
        common["ipopt.max_wall_time"] = max_solve_s
    warm: dict[str, Any] = {
        **common,
        "ipopt.warm_start_init_point": "yes",
        "ipopt.warm_start_bound_push": 1e-6,
        "ipopt.warm_start_slack_bound_push": 1e-6,
        "ipopt.warm_start_mult_bound_push": 1e-6,
        "ipopt.mu_init": 1e-4,
    }
    return common, warm
