"""Perception: Njord's cameras and the oracle or camera pipeline."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from seahelm.interface import CAMERA_NAMES, CameraName
from seahelm.schema.base import Probability, Section, Window

__all__ = [
    "DEFAULT_CAMERAS",
    "Camera",
    "DetectorFault",
    "DetectorName",
    "Perception",
    "PerceptionKind",
]


#: the perception kinds (seahelm.graph.PERCEPTION builds each one's nodes)
PerceptionKind = Literal["oracle", "camera"]
#: the cameras a scenario sees with when it does not say (``perception.cameras``)
DEFAULT_CAMERAS: tuple[CameraName, ...] = ("Front",)
#: the detectors by name (seahelm.perception.detector.DETECTORS); any other is an .onnx path
DetectorName = Literal["model", "model-varied", "oracle-boxes"]


class Camera(Section):
    """Njord's cameras (100 deg, 3 frames/s); a lower resolution than their 1920x1080. Every
    chosen camera (``perception.cameras``) is this one: ``mount_m`` (forward, port, up from
    the hull centre) and ``pitch_deg`` are the front camera's, and each other camera's mount
    is the front one's turned about the hull centre's vertical axis by that camera's yaw
    (seahelm.interface.CAMERA_YAW_DEG: Starboard 90 deg to starboard, Back 180, Port 90 to
    port), looking outwards: the default (1, 0, 1.5) puts Starboard 1 m to starboard of the
    centre, Back 1 m astern of it, Port 1 m to port, all 1.5 m above the water."""

    width_px: Annotated[int, Field(ge=64, le=4096)] = 640
    height_px: Annotated[int, Field(ge=48, le=4096)] = 360
    hfov_deg: Annotated[float, Field(gt=10.0, lt=170.0)] = 100.0
    rate_hz: Annotated[float, Field(ge=0.01, le=100.0)] = 3.0
    mount_m: tuple[
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(gt=0.0, le=100.0)],
    ] = (1.0, 0.0, 1.5)
    pitch_deg: Annotated[float, Field(ge=-60.0, le=60.0)] = 0.0


class ObstacleMapTuning(Section):
    """The obstacle map (seahelm.perception.obstacle_map): how detections become obstacles.

    The defaults suit exact oracle rectangles; ``PerceptionAdvanced.camera_map`` holds the
    camera's, whose footprints are noisy."""

    forget_after_s: Annotated[
        Annotated[float, Field(gt=0.0, le=1e6)],
        Field(description="a boat not seen for this long is dropped from the map"),
    ] = 300.0
    gain: Annotated[
        Annotated[float, Field(gt=0.0, le=1.0)],
        Field(
            description="alpha of the alpha-beta filter on a boat's centre: 1 takes each detection "
            "as it is; below 1 averages footprints over frames"
        ),
    ] = 1.0
    velocity_gain: Annotated[
        Annotated[float, Field(ge=0.0, le=1.0)],
        Field(
            description="beta: the velocity estimated from the centre's motion (0.005: about "
            "0.02 m/s of velocity noise per metre of position noise at 3 Hz, converged in 5 s)"
        ),
    ] = 0.005
    moving_min_mps: Annotated[
        Annotated[float, Field(ge=0.0, le=50.0)],
        Field(
            description="an estimated velocity is published only while its component across the "
            "line of sight is at least this"
        ),
    ] = 0.1
    moving_min_age_s: Annotated[
        Annotated[float, Field(ge=0.0, le=1e6)],
        Field(description="... and only once the boat has been mapped for this long"),
    ] = 10.0
    gate_fraction: Annotated[
        Annotated[float, Field(gt=0.0, le=10.0)] | None,
        Field(
            description="a new track id within this fraction of its range (at least gate_min_m) "
            "of a mapped boat is that boat; None: ids are never associated"
        ),
    ] = None
    gate_min_m: Annotated[
        Annotated[float, Field(ge=0.0, le=1e4)], Field(description="the least association gate [m]")
    ] = 5.0
    shrink_gain: Annotated[
        Annotated[float, Field(gt=0.0, le=1.0)] | None,
        Field(
            description="gain towards a smaller length or width than mapped (a partial view); "
            "None: the same gain as growth"
        ),
    ] = None
    velocity_min_range_m: Annotated[
        Annotated[float, Field(ge=0.0, le=1e4)],
        Field(
            description="a detection nearer than this corrects the position only, not the "
            "velocity (a near footprint drifts with the view)"
        ),
    ] = 0.0
    rate_hz: Annotated[
        Annotated[float, Field(ge=0.01, le=1000.0)], Field(description="rate of /seahelm/obstacles")
    ] = 10.0


class PerceptionAdvanced(Section):
    """The obstacle map's tuning for each perception kind."""

    oracle_map: Annotated[
        ObstacleMapTuning, Field(description="the map behind --perception oracle")
    ] = ObstacleMapTuning()
    camera_map: Annotated[
        ObstacleMapTuning,
        Field(
            description="the map behind --perception camera: footprints averaged over frames, a "
            "boat's new track ids associated with its entry by position, a false detection "
            "forgotten after a minute, velocities learnt from views beyond 30 m"
        ),
    ] = ObstacleMapTuning(
        forget_after_s=60.0,
        gain=0.3,
        gate_fraction=0.3,
        shrink_gain=0.05,
        velocity_min_range_m=30.0,
    )


class DetectorFault(Window):
    """Detector misses: from ``start_s`` until ``end_s`` each perception update loses its
    detections with ``probability`` (drawn from the run's seed). The oracle publishes no
    obstacle for that update (it saw nothing, as a detector that missed); the camera pipeline
    tracks that frame with no detector box (as a frame where the detector found none), so the
    map's entries go stale and are forgotten as after any miss.

    ``kind``: ``miss`` (the only kind); ``probability``: the chance per update (perception
    frame) that it is lost, 1.0 (the default) every update in the window."""

    kind: Literal["miss"] = "miss"
    probability: Probability = 1.0


class Perception(Section):
    """``cameras``: which of Njord's cameras the vessel sees with, rendered by the simulator and
    read by the camera pipeline (by default ``[Front]``, the front camera alone; Njord's vessel:
    ``[Front, Starboard, Back, Port]``); the oracle covers each chosen camera's sector
    (``fov_deg`` about its axis).
    ``camera`` (the default kind): the camera pipeline of report III on the simulated cameras,
    with ``detector`` "model" (the committed ONNX model), "model-varied" (the one trained under
    varied light: it sees at dusk, docs/detector.md), "oracle-boxes" (ground-truth boxes) or a
    path (relative to the scenario file) to an .onnx file with the same outputs or an
    Ultralytics export (YOLOv8/YOLO11, or the end-to-end YOLOv10/YOLO26).
    ``search_every``: while no boat is ranged (no track's estimate published, or none left in
    view), the detector looks at one camera frame in that many; the tracker carries the boxes
    through the frames between (their features' flow), which give no estimate. Once a boat is
    ranged, it looks at every frame.
    ``oracle``: ground-truth rectangles within range and within the field of view of a chosen
    camera (``range_m``, ``fov_deg`` about each camera's axis, optional noise).
    ``faults``: detector misses (:class:`DetectorFault`) for either kind; none by default."""

    kind: PerceptionKind = "camera"
    cameras: tuple[CameraName, ...] = DEFAULT_CAMERAS
    range_m: Annotated[float, Field(gt=0.0, le=1e5)] = 150.0
    fov_deg: Annotated[float, Field(gt=0.0, le=360.0)] = 100.0
    rate_hz: Annotated[float, Field(ge=0.01, le=100.0)] = 3.0
    noise_std_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.0
    detector: str = "model"
    search_every: Annotated[int, Field(ge=1, le=30)] = 2
    camera: Camera = Camera()
    advanced: PerceptionAdvanced = PerceptionAdvanced()
    faults: tuple[DetectorFault, ...] = ()

    @field_validator("cameras")
    @classmethod
    def _cameras(cls, cameras: tuple[CameraName, ...]) -> tuple[CameraName, ...]:
        if not cameras or len(set(cameras)) < len(cameras):
            raise ValueError(f"expected one or more of {', '.join(CAMERA_NAMES)}, each once")
        return cameras
