"""The graph's nodes take their parameters from the scenario's fields, and each variant is named
through one registry whose unknown names get a suggestion."""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any

import pytest
from pydantic import BaseModel

from seahelm.control.inner_loop_registry import INNER_LOOP_CONTROLLERS
from seahelm.control.mrac import MRACController
from seahelm.control.pi_baseline import PIController
from seahelm.errors import ScenarioError, UnknownNameError
from seahelm.graph import PERCEPTION, build_graph
from seahelm.perception.detector import DETECTORS
from seahelm.runtime.node import Node
from seahelm.scenario import Scenario, load_scenario, parse_scenario
from seahelm.schema.control import InnerLoop, MracTuning, PiTuning, SafetyAdvanced
from seahelm.schema.fusion import Fusion, FusionAdvanced
from seahelm.schema.perception import (
    DetectorName,
    ObstacleMapTuning,
    PerceptionAdvanced,
    PerceptionKind,
)

BASE: dict[str, Any] = {
    "name": "graph test",
    "duration_s": 10.0,
    "mission": {"waypoints": [{"east_m": 100.0, "north_m": 0.0}]},
    "perception": {"kind": "oracle", "detector": "oracle-boxes"},
}


def _scenario(**sections: Any) -> Scenario:
    return parse_scenario({**BASE, **sections}, "test.yaml")


def _nodes(scenario: Scenario, perception: str | None = None) -> dict[str, Node[Any]]:
    return {n.name: n for n in build_graph(scenario, perception).nodes}


def test_the_fusion_follows_the_simulated_sensors_when_its_section_is_left_out() -> None:
    sensors = {
        "gnss": {"noise_std_m": 0.9, "heading_noise_std_deg": 2.5, "bias_walk_m_per_sqrt_s": 0.03},
        "velocity": {"noise_std_mps": 0.08, "yaw_rate_noise_std_rps": 0.02},
    }
    p = _nodes(_scenario(sensors=sensors))["sensor_fusion"].params
    assert p.position_std_m == 0.9
    assert p.heading_std_rad == pytest.approx(math.radians(2.5))
    assert (p.velocity_std_mps, p.yaw_rate_std_rps) == (0.08, 0.02)
    assert p.gnss_bias_walk_m_per_sqrt_s == 0.03


def test_noiseless_simulated_sensors_still_give_the_filter_some_noise() -> None:
    sensors = {
        "gnss": {"noise_std_m": 0.0, "heading_noise_std_deg": 0.0},
        "velocity": {"noise_std_mps": 0.0, "yaw_rate_noise_std_rps": 0.0},
    }
    p = _nodes(_scenario(sensors=sensors))["sensor_fusion"].params
    assert min(p.position_std_m, p.heading_std_rad, p.velocity_std_mps, p.yaw_rate_std_rps) > 0.0


def test_the_fusion_section_sets_the_filter_apart_from_the_simulated_sensors() -> None:
    fusion = {
        "position_std_m": 1.5,
        "heading_std_deg": 3.0,
        "velocity_std_mps": 0.2,
        "yaw_rate_std_rps": 0.05,
        "gnss_bias_walk_m_per_sqrt_s": 0.0,
        "advanced": {"gate_probability": 0.99, "max_gap_s": 30.0, "jerk_std_mps3": 0.7},
    }
    nodes = _nodes(_scenario(fusion=fusion))
    p = nodes["sensor_fusion"].params
    assert p.position_std_m == 1.5 and p.heading_std_rad == pytest.approx(math.radians(3.0))
    assert (p.velocity_std_mps, p.yaw_rate_std_rps, p.gnss_bias_walk_m_per_sqrt_s) == (
        0.2,
        0.05,
        0.0,
    )
    assert (p.gate_probability, p.max_gap_s, p.jerk_std_mps3) == (0.99, 30.0, 0.7)
    default_sensors = load_scenario("crossing").sensors
    assert nodes["sensors"].params.gnss_noise_std_m == default_sensors.gnss.noise_std_m


def test_the_safety_fields_reach_the_filter() -> None:
    safety = {
        "alpha_per_s": 0.45,
        "disturbance_bound_mps": 0.35,
        "surge_max_mps": 1.7,
        "advanced": {"slack_weight": 500.0, "active_tolerance": 1e-3},
    }
    p = _nodes(_scenario(control={"safety": safety}))["safety_control"].params
    assert (p.alpha_per_s, p.disturbance_bound_mps, p.surge_max_mps) == (0.45, 0.35, 1.7)
    assert (p.slack_weight, p.active_tolerance) == (500.0, 1e-3)


def test_the_vessel_environment_and_inner_loop_fields_reach_their_nodes() -> None:
    nodes = _nodes(
        _scenario(
            vessel={"mass_kg": 170.0, "force_limit": 80.0, "model": "surge-yaw"},
            environment={"current": {"east_mps": 0.1, "north_mps": -0.2}},
            control={"inner_loop": {"nominal_mass_kg": 160.0, "rate_hz": 25.0}},
        )
    )
    sim = nodes["vessel_sim"]
    assert (sim.params.mass_kg, sim.params.force_limit, sim.params.model) == (
        170.0,
        80.0,
        "surge-yaw",
    )
    assert (sim.env.current_east_mps, sim.env.current_north_mps) == (0.1, -0.2)
    inner = nodes["inner_loop"]
    assert inner.rate_hz == 25.0
    nominal = inner.controller.nominal
    assert nominal.mass_kg == 160.0 and nominal.force_limit == 80.0  # it knows the true limit


@pytest.mark.parametrize(
    ("kind", "tuning", "cls"),
    [
        ("mrac", {"leakage": 0.05, "saturation_feedback": False}, MRACController),
        ("pi", {"antiwindup_gain": 1.5, "yaw_ref_rate_rps": 1.0}, PIController),
    ],
)
def test_the_inner_loop_kind_and_its_tuning_reach_the_controller(
    kind: str, tuning: dict[str, Any], cls: type
) -> None:
    inner_loop = {"kind": kind, kind: tuning}
    controller = _nodes(_scenario(control={"inner_loop": inner_loop}))["inner_loop"].controller
    assert isinstance(controller, cls)
    assert {k: getattr(controller.params, k) for k in tuning} == tuning


def test_the_oracle_sees_as_far_and_as_wide_as_its_fields() -> None:
    perception = {**BASE["perception"], "range_m": 80.0, "fov_deg": 60.0, "rate_hz": 2.0}
    node = _nodes(_scenario(perception=perception))["perception"]
    assert (node.params.range_m, node.rate_hz) == (80.0, 2.0)
    assert node.params.fov_rad == pytest.approx(math.radians(60.0))


def test_each_perception_kind_has_its_own_map_tuning() -> None:
    perception = {
        **BASE["perception"],
        "advanced": {
            "oracle_map": {"forget_after_s": 77.0, "rate_hz": 5.0},
            "camera_map": {"forget_after_s": 42.0, "gain": 0.4},
        },
    }
    scenario = _scenario(perception=perception)
    oracle = _nodes(scenario, "oracle")["obstacle_map"]
    camera = _nodes(scenario, "camera")["obstacle_map"]
    assert (oracle.params.forget_after_s, oracle.rate_hz) == (77.0, 5.0)
    assert (camera.params.forget_after_s, camera.params.gain) == (42.0, 0.4)


def test_the_camera_perception_gets_the_camera_of_the_scenario() -> None:
    camera = {"width_px": 800, "height_px": 450, "mount_m": [0.5, 0.0, 2.0], "rate_hz": 2.0}
    perception = {**BASE["perception"], "camera": camera}
    nodes = _nodes(_scenario(perception=perception), "camera")
    params = nodes["camera"].cameras["Front"]
    assert (params.width_px, params.height_px, params.x_body_m) == (800, 450, (0.5, 0.0, 2.0))
    assert nodes["perception"].rate_hz == 2.0


def test_each_camera_is_the_front_one_turned_to_look_out_its_side() -> None:
    camera = {"mount_m": [0.5, 0.2, 2.0], "pitch_deg": 3.0}
    cameras = ["Front", "Starboard", "Back", "Port"]
    perception = {**BASE["perception"], "camera": camera, "cameras": cameras}
    mounted = _nodes(_scenario(perception=perception), "camera")["camera"].cameras
    # turned about the hull centre's vertical axis (x forward, y to port): starboard is -y
    expected = {
        "Front": ((0.5, 0.2), 0.0),
        "Starboard": ((0.2, -0.5), -90.0),
        "Back": ((-0.5, -0.2), 180.0),
        "Port": ((-0.2, 0.5), 90.0),
    }
    assert list(mounted) == cameras
    for name, ((x, y), yaw_deg) in expected.items():
        p = mounted[name]
        assert p.x_body_m == pytest.approx((x, y, 2.0), abs=1e-12), name
        assert (p.yaw_deg, p.pitch_deg, p.hfov_deg) == (yaw_deg, 3.0, 100.0), name


@pytest.mark.parametrize("cameras", [[], ["Front", "Front"], ["Aft"]])
def test_the_cameras_are_some_of_njords_four_each_once(cameras: list[str]) -> None:
    perception = {**BASE["perception"], "cameras": cameras}
    with pytest.raises(ScenarioError, match=r"perception\.cameras"):
        _scenario(perception=perception)


def test_an_unknown_perception_kind_suggests_the_closest() -> None:
    with pytest.raises(UnknownNameError, match=r"--perception: .*'camra'; did you mean camera"):
        build_graph(_scenario(), "camra")


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"perception": {"kind": "orcale"}}, r"perception\.kind: .*did you mean oracle\?"),
        (
            {"control": {"inner_loop": {"kind": "mracc"}}},
            r"control\.inner_loop\.kind: .*'mracc'; did you mean mrac\?",
        ),
        ({"vessel": {"model": "surge_yaw"}}, r"vessel\.model: .*did you mean surge-yaw\?"),
    ],
)
def test_an_unknown_variant_in_a_file_suggests_the_closest(
    section: dict[str, Any], message: str
) -> None:
    with pytest.raises(ScenarioError, match=rf"^test\.yaml: {message}"):
        _scenario(**section)


def test_an_unknown_detector_name_in_a_file_suggests_the_closest(tmp_path: Path) -> None:
    path = tmp_path / "typo.yaml"
    path.write_text(
        "name: t\nduration_s: 1\nmission: {waypoints: [{east_m: 1, north_m: 0}]}\n"
        "perception: {detector: modle}\n"
    )
    with pytest.raises(ScenarioError, match=r"perception\.detector: .*did you mean model\?"):
        load_scenario(path)


def test_each_variant_named_in_the_schema_has_exactly_one_registry_entry() -> None:
    assert set(PERCEPTION) == set(typing.get_args(PerceptionKind))
    assert set(DETECTORS) == set(typing.get_args(DetectorName))
    kinds = typing.get_args(InnerLoop.model_fields["kind"].annotation)
    assert set(INNER_LOOP_CONTROLLERS) == set(kinds)
    for kind, controller in INNER_LOOP_CONTROLLERS.items():  # each kind's tuning section
        section = InnerLoop.model_fields[kind].annotation
        assert section is not None
        params = {f.name for f in dataclasses.fields(controller.params_type)}
        assert set(section.model_fields) == params, kind


@pytest.mark.parametrize(
    "section",
    [
        Fusion,
        FusionAdvanced,
        SafetyAdvanced,
        ObstacleMapTuning,
        PerceptionAdvanced,
        MracTuning,
        PiTuning,
    ],
)
def test_every_tuning_field_is_documented(section: type[BaseModel]) -> None:
    for name, field in section.model_fields.items():
        assert field.description, f"{section.__name__}.{name}"


ONE_CAMERA_NODES = ["traffic", "vessel_sim", "sensors", "sensor_fusion", "camera", "perception",
                    "obstacle_map", "path_planner", "path_follower", "safety_control",
                    "inner_loop"]  # fmt: skip


def _ports(node: Node[Any]) -> tuple[dict[str, str], dict[str, str], set[str]]:
    return (
        {topic: kind.__name__ for topic, kind in node.inputs.items()},
        {topic: kind.__name__ for topic, kind in node.outputs.items()},
        set(getattr(node, "optional_inputs", ())),
    )


def test_the_front_camera_alone_makes_the_one_camera_graph() -> None:
    """``cameras: [Front]``: the nodes, in order, and the camera's topics of the one-camera
    graph (docs/architecture.md, Topics)."""
    perception = {**BASE["perception"], "cameras": ["Front"]}
    nodes = {n.name: n for n in build_graph(_scenario(perception=perception), "camera").nodes}
    assert list(nodes) == ONE_CAMERA_NODES
    truth = {"/sim/ground_truth": "Odometry", "/sim/obstacles": "ObstacleArray"}
    frames = {"/optical/Front/image_raw": "Image", "/sim/camera_truth": "CameraTruth"}
    assert _ports(nodes["camera"]) == (truth, frames, set())
    seen = {
        "/seahelm/detections": "ObstacleArray",
        "/seahelm/camera_detections": "CameraDetections",
    }
    assert _ports(nodes["perception"]) == (
        {**frames, "/seahelm/state": "Odometry"},
        seen,
        {"/sim/camera_truth"},
    )


def test_four_cameras_add_three_cameras_topics_and_no_node() -> None:
    perception = {**BASE["perception"], "cameras": ["Front", "Starboard", "Back", "Port"]}
    nodes = {n.name: n for n in build_graph(_scenario(perception=perception), "camera").nodes}
    assert list(nodes) == ONE_CAMERA_NODES
    frames = {"/optical/Front/image_raw": "Image", "/sim/camera_truth": "CameraTruth"}
    seen = {
        "/seahelm/detections": "ObstacleArray",
        "/seahelm/camera_detections": "CameraDetections",
    }
    for name in ("Starboard", "Back", "Port"):
        frames[f"/optical/{name}/image_raw"] = "Image"
        frames[f"/sim/camera_truth/{name}"] = "CameraTruth"
        seen[f"/seahelm/camera_detections/{name}"] = "CameraDetections"
    assert _ports(nodes["camera"])[1] == frames
    assert _ports(nodes["perception"]) == (
        {**frames, "/seahelm/state": "Odometry"},
        seen,
        {topic for topic in frames if topic.startswith("/sim/camera_truth")},
    )
