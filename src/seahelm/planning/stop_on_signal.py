"""IPOPT's iteration callback that ends a solve when the run is asked to stop.

A run asked to stop (Ctrl-C, SIGTERM: `seahelm.interrupt`) ends a solve of the spline planner
at its next iteration (IPOPT's status "User_Requested_Stop"); otherwise the callback does
nothing, so the solve is unchanged.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from seahelm import interrupt

__all__ = ["StopOnSignal"]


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
