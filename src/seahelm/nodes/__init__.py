"""Nodes: thin wrappers that connect the algorithms to topics (report Fig. 5).

Topic names are constants here so that every runtime uses the same ones. Each of Njord's
cameras (seahelm.interface.CAMERA_NAMES) has its image topic, and in the simulator its truth and
the perception's view of it: the front camera's are the constants below, the others' are named
by :func:`camera_topic`, :func:`camera_truth_topic` and :func:`camera_detections_topic`.
"""

POSE = "/nav/pose"
TWIST = "/nav/twist"
FORCE = "/force_control"
GROUND_TRUTH = "/sim/ground_truth"
TRUE_OBSTACLES = "/sim/obstacles"
CAMERA = "/optical/Front/image_raw"
CAMERA_TRUTH = "/sim/camera_truth"
STATE = "/seahelm/state"
FUSION = "/seahelm/fusion"
DETECTIONS = "/seahelm/detections"
CAMERA_DETECTIONS = "/seahelm/camera_detections"
OBSTACLES = "/seahelm/obstacles"
PATH = "/seahelm/path"
MISSION = "/seahelm/mission"
GOAL = "/seahelm/goal"
PLANNER = "/seahelm/planner"
PROGRESS = "/seahelm/progress"
CMD_NOMINAL = "/seahelm/cmd_vel_nominal"
CMD_SAFE = "/seahelm/cmd_vel"
SAFETY = "/seahelm/safety"


def camera_topic(name: str) -> str:
    """Njord's image topic of the camera ``name`` ("Front": :data:`CAMERA`)."""
    return f"/optical/{name}/image_raw"


def camera_truth_topic(name: str) -> str:
    """The simulator's truth of the camera ``name``'s frames (``/sim/camera_truth`` for the
    front camera, ``/sim/camera_truth/NAME`` for the others)."""
    return CAMERA_TRUTH if name == "Front" else f"{CAMERA_TRUTH}/{name}"


def camera_detections_topic(name: str) -> str:
    """What the camera perception saw in the camera ``name``'s frames
    (``/seahelm/camera_detections`` for the front camera, ``.../NAME`` for the others)."""
    return CAMERA_DETECTIONS if name == "Front" else f"{CAMERA_DETECTIONS}/{name}"
