"""seahelm on ROS: the message bridge (:mod:`seahelm.ros.convert`), the lock-step protocol that
keeps a ROS run equal to the in-process one (:mod:`seahelm.ros.lockstep`), and the orchestration
of ``seahelm graph`` (:mod:`seahelm.ros.launch`), and what a node does with a message it
cannot read (:mod:`seahelm.ros.drops`). The runtimes are :mod:`seahelm.ros.ros1` and
:mod:`seahelm.ros.ros2` (``python -m seahelm.ros.ros1|ros2 NODE SCENARIO``).
"""
