"""The framework every seahelm node builds on: the node contract (:mod:`~seahelm.runtime.node`:
named, typed ports, a rate, ``initial_state`` and ``step``), the deterministic in-process
executor that checks the wiring (:mod:`~seahelm.runtime.executor`), and the conformance check
of a node (:func:`~seahelm.runtime.check.check_node`). It imports nothing of seahelm but its
errors; the ROS runtimes that host the same nodes live in :mod:`seahelm.ros`.
"""

from seahelm.runtime.check import NodeCheckError, check_node
from seahelm.runtime.executor import Executor, GraphError
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["Executor", "GraphError", "Inputs", "Node", "NodeCheckError", "Step", "check_node"]
