"""Nodes: thin wrappers that connect the algorithms to topics (report Fig. 5).

Topic names are constants here so that every runtime uses the same ones.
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
CMD_NOMINAL = "/seahelm/cmd_vel_nominal"
CMD_SAFE = "/seahelm/cmd_vel"
SAFETY = "/seahelm/safety"
