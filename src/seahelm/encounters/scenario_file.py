"""A generated encounter as a scenario: the mapping of a normal scenario file (it loads with
``seahelm run FILE``), its YAML, the validated :class:`~seahelm.scenario.Scenario`, and the
parameters it was drawn with (the description and the index of ``seahelm encounters``).

In the file, as in every scenario, angles are headings in degrees clockwise from north and
positions metres east and north of the origin; the relative bearing is degrees clockwise from
the own bow (trafficgen's beta). Numbers are rounded to 1e-6 (m, m/s, deg, s): well inside the
generator's tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import yaml

from seahelm.colreg.encounter import EncounterType
from seahelm.encounters.generator import Encounter, EncounterTarget
from seahelm.geometry import heading_deg_from_yaw
from seahelm.interface import CAMERA_NAMES
from seahelm.scenario import Scenario, parse_scenario
from seahelm.schema.colreg import Colreg

__all__ = ["EncounterScenario"]

DIGITS = 6


def _r(value: float) -> float:
    return round(value, DIGITS) + 0.0  # + 0.0: no -0.0 in the file


def _target_parameters(t: EncounterTarget) -> dict[str, Any]:
    """What was drawn, and where the target starts; for one that turns, also when it turns
    and its heading before (``heading_deg`` is its course on the drawn track, from the turn)."""
    east, north = t.start_m
    out = {
        "type": str(t.kind),
        "bearing_deg": _r(math.degrees(t.bearing_rad)),
        "speed_ratio": _r(t.speed_ratio),
        "speed_mps": _r(t.speed_mps),
        "tcpa_s": _r(t.tcpa_s),
        "dcpa_m": _r(t.dcpa_m),
        "east_m": _r(east),
        "north_m": _r(north),
        "heading_deg": _r(heading_deg_from_yaw(t.course_rad)),
    }
    if t.turn is not None:
        out["turn_s"] = _r(t.turn.at_s)
        out["first_heading_deg"] = _r(heading_deg_from_yaw(t.turn.first_course_rad))
    return out


@dataclass(frozen=True, slots=True)
class EncounterScenario:
    """One generated encounter: its scenario ``name``, the ``family`` it was drawn for, the
    run's ``seed`` and the drawn ``encounter``."""

    name: str
    family: EncounterType
    seed: int
    encounter: Encounter

    def description(self) -> str:
        """The drawn parameters in one line: per target its type, bearing, speed ratio, tcpa
        and dcpa."""
        parts = [
            f"target {i}: {p['type']}, bearing {p['bearing_deg']:.1f} deg, speed ratio "
            f"{p['speed_ratio']:.2f} ({p['speed_mps']:.2f} m/s), tcpa {p['tcpa_s']:.1f} s, "
            f"dcpa {p['dcpa_m']:.1f} m"
            + (
                f", turning onto it at {p['turn_s']:.1f} s from heading "
                f"{p['first_heading_deg']:.1f} deg"
                if "turn_s" in p
                else ""
            )
            for i, p in enumerate(self.parameters()["targets"])
        ]
        n = len(parts)
        return f"{self.family}, {n} target{'s' if n > 1 else ''}: " + "; ".join(parts)

    def parameters(self) -> dict[str, Any]:
        """What was drawn, as the index of ``seahelm encounters`` lists it."""
        e = self.encounter
        return {
            "name": self.name,
            "family": str(self.family),
            "seed": self.seed,
            "own_heading_deg": _r(heading_deg_from_yaw(e.own_course_rad)),
            "own_speed_mps": _r(e.own_speed_mps),
            "goal_east_m": _r(e.goal_m[0]),
            "goal_north_m": _r(e.goal_m[1]),
            "duration_s": e.duration_s,
            "targets": [_target_parameters(t) for t in e.targets],
        }

    def data(self) -> dict[str, Any]:
        """The scenario file's mapping: the own vessel at the origin at its cruise speed, one
        waypoint, the targets on straight courses (rectangles along them), a target that turns
        with its turn as a manoeuvre."""
        e, p = self.encounter, self.parameters()
        obstacles = []
        for t, tp in zip(e.targets, p["targets"], strict=True):
            vx, vy = t.legs()[0][2]
            obstacle: dict[str, Any] = {
                "east_m": tp["east_m"],
                "north_m": tp["north_m"],
                "heading_deg": tp.get("first_heading_deg", tp["heading_deg"]),
                "length_m": _r(t.length_m),
                "width_m": _r(t.width_m),
                "velocity": {"east_mps": _r(vx), "north_mps": _r(vy)},
            }
            if t.turn is not None:
                obstacle["manoeuvres"] = [
                    {
                        "at_s": tp["turn_s"],
                        "heading_deg": tp["heading_deg"],
                        "speed_mps": tp["speed_mps"],
                    }
                ]
            obstacles.append(obstacle)
        return {
            "name": self.name,
            "description": self.description(),
            "seed": self.seed,
            "duration_s": e.duration_s,
            "vessel": {
                "start": {
                    "east_m": 0.0,
                    "north_m": 0.0,
                    "heading_deg": p["own_heading_deg"],
                    "surge_mps": p["own_speed_mps"],
                }
            },
            "mission": {
                "cruise_speed_mps": p["own_speed_mps"],
                "waypoints": [{"east_m": p["goal_east_m"], "north_m": p["goal_north_m"]}],
            },
            "obstacles": obstacles,
            # Njord's four cameras (a boat overtaking from astern is outside the front one's
            # view); the oracle sees as far as the rules look (AIS, radar): the whole encounter
            "perception": {"cameras": list(CAMERA_NAMES), "range_m": Colreg().entry_range_m},
        }

    def yaml(self) -> str:
        """The scenario file's text."""
        head = f"# Generated by `seahelm encounters` ({self.family}); see docs/encounters.md.\n"
        return head + yaml.safe_dump(
            self.data(), sort_keys=False, width=100, default_flow_style=None
        )

    def scenario(self) -> Scenario:
        """The validated scenario, as ``seahelm run`` would load its file."""
        return parse_scenario(self.data(), f"{self.name}.yaml")
