"""The path planner (report IV-A), its fallbacks and its forced failures."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from seahelm.schema.base import Section, Window

__all__ = ["Emergency", "Planner", "PlannerFault"]


class PlannerFault(Window):
    """Forced planner failures: from ``start_s`` until ``end_s`` every solve of the spline
    planner fails as if the solver had found no usable path, so each attempt takes the
    fallbacks of :mod:`seahelm.planning.replanning` (the path kept while it is still verified
    safe, else hold, a retry every ``retry_s``); its ``/seahelm/planner`` status says
    ``solver_status: forced_failure``. ``kind``: ``fail`` (the only kind)."""

    kind: Literal["fail"] = "fail"


class Emergency(Section):
    """The emergency manoeuvre (seahelm.planning.escape), when no path clears the boats'
    predicted motion and holding would not either: ``courses`` courses evenly around the
    compass, each at every fraction of ``speed_fractions`` of the vessel's top speed (0: a
    crash stop), each flown over ``horizon_s`` by the vessel's limits; the one that passes the
    boats furthest off is held."""

    courses: Annotated[int, Field(ge=4, le=360)] = 24
    speed_fractions: Annotated[
        tuple[Annotated[float, Field(ge=0.0, le=1.0)], ...], Field(min_length=1)
    ] = (0.0, 0.5, 1.0)
    horizon_s: Annotated[float, Field(gt=0.0, le=600.0)] = 60.0


class Planner(Section):
    """Report IV-A: ``spline`` (B-splines and separating hyperplanes, IPOPT) or ``waypoints``
    (a plain spline through the waypoints: only the safety filter avoids obstacles).
    ``faults``: forced failures of the spline planner (:class:`PlannerFault`); none by
    default, and none with ``waypoints`` (no solver to fail)."""

    kind: Literal["spline", "waypoints"] = "spline"
    degree: Annotated[int, Field(ge=2, le=5)] = 3
    intervals: Annotated[int, Field(ge=4, le=30)] = 10
    horizon_m: Annotated[float, Field(gt=0.0, le=1e4)] = 120.0
    # the clearance delta [m] the path keeps from every obstacle's keep-out octagon (eq. 3-6)
    safety_distance_m: Annotated[float, Field(gt=0.0, le=1000.0)] = 2.0
    max_speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 1.6
    max_accel_mps2: Annotated[float, Field(gt=0.0, le=50.0)] = 0.15
    max_obstacles: Annotated[int, Field(ge=0, le=20)] = 5
    # wall time [s] one solve may take when the nodes run free on the wall clock; a run in
    # simulated time is bounded by iterations only (the same result on any machine)
    max_solve_s: Annotated[float, Field(gt=0.0, le=600.0)] = 2.0
    # the NLP (seahelm.planning.spline_planner): IPOPT's iterations per solve and tolerance,
    # and the samples per knot interval of the dense check of every path
    max_iterations: Annotated[int, Field(ge=1, le=100_000)] = 200
    tolerance: Annotated[float, Field(gt=0.0, le=1.0)] = 1e-5
    samples_per_interval: Annotated[int, Field(ge=2, le=10_000)] = 100
    # margins on safety_distance_m (the NLP's clearance delta): a keep-out zone that contains
    # the start is shrunk until the start is safety_distance_m + start_margin_m clear of it; a
    # horizon goal within goal_clearance_m + safety_distance_m of an obstacle slides on until
    # it is clear (room to come round it); the route that sets T and the initial guess keeps
    # route_clearance_factor * safety_distance_m from the obstacles (room to round corners)
    start_margin_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.5
    goal_clearance_m: Annotated[float, Field(ge=0.0, le=1e4)] = 15.0
    route_clearance_factor: Annotated[float, Field(ge=1.0, le=10.0)] = 1.5
    # replanning (seahelm.planning.replanning): the obstacles within obstacle_reach_factor
    # horizons count; a new path when one is moved_m from where the path assumed it, or when
    # renew_fraction of a horizon's path is used; after a failure, the next attempt retry_s
    # later; the second try plans to shorter_fraction of the way along the route
    obstacle_reach_factor: Annotated[float, Field(gt=0.0, le=100.0)] = 1.5
    moved_m: Annotated[float, Field(gt=0.0, le=1e4)] = 1.0
    renew_fraction: Annotated[float, Field(gt=0.0, le=1.0)] = 0.5
    retry_s: Annotated[float, Field(gt=0.0, le=3600.0)] = 1.0
    shorter_fraction: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.5
    emergency: Emergency = Emergency()
    faults: tuple[PlannerFault, ...] = ()

    @model_validator(mode="after")
    def _faults_need_a_solver(self) -> Planner:
        if self.faults and self.kind != "spline":
            raise ValueError(
                f"expected no faults with kind {self.kind} (only the spline planner can fail)"
            )
        return self
