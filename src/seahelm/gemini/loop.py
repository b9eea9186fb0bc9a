"""``/force_control`` of an in-process run through Gemini's gRPC force service.

Two halves, each usable alone on an :class:`~seahelm.runtime.executor.Executor`:

- :func:`serve_forces`, the simulator side: seahelm's simulator serves ``ApplyForce`` (as
  Gemini does) and each accepted force becomes the ``/force_control`` input of ``vessel_sim``
  at the start of the next tick; the in-graph edge from the inner loop is cut
  (:meth:`Executor.bridge`), so only forces that came through gRPC move the vessel. Njord's
  bridge, or any Gemini client, can then drive the vessel.
- :func:`forward_forces`, the vessel side: every force the inner loop publishes is sent by
  ``ApplyForce`` to a Gemini (ours or Njord's), without the ROS bridge. A refused force ends
  the run with a fault.

:class:`GeminiLoop` joins them over 127.0.0.1 (``seahelm run --gemini-port``): inner loop ->
client -> server -> ``vessel_sim``. The call is unary and blocking and the server hands the
force over before it answers, so each force is in the inbox before the inner loop's tick ends
and reaches the physics one tick later, as without gRPC: the run stays a function of its seed
(the forces rounded to the wire's 32-bit floats).
"""

from __future__ import annotations

import threading
from types import TracebackType

from seahelm.gemini.force_service import (
    LOOPBACK,
    ForceClient,
    ForceServer,
    GeminiError,
)
from seahelm.messages import GeneralizedForce
from seahelm.nodes import FORCE
from seahelm.runtime.executor import Executor

__all__ = ["ForceInbox", "GeminiLoop", "forward_forces", "serve_forces"]


class ForceInbox:
    """Forces handed over from the server's thread, drained on the executor's."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._forces: list[GeneralizedForce] = []

    def put(self, force: GeneralizedForce) -> None:
        with self._lock:
            self._forces.append(force)

    def drain(self) -> list[GeneralizedForce]:
        """Every force put since the last drain, oldest first."""
        with self._lock:
            forces, self._forces = self._forces, []
        return forces


def serve_forces(executor: Executor, port: int = 0, host: str = LOOPBACK) -> ForceServer:
    """Serve ``ApplyForce`` on ``host:port``; its forces become ``vessel_sim``'s /force_control."""
    inbox = ForceInbox()
    server = ForceServer(inbox.put, port, host)
    executor.bridge(FORCE, inbox.drain)
    return server


def forward_forces(executor: Executor, target: str) -> ForceClient:
    """Send every /force_control published in ``executor`` to ``target`` by ``ApplyForce``."""
    client = ForceClient(target)

    def send(t_s: float, force: GeneralizedForce) -> None:
        if not client.apply_force(force):
            raise GeminiError(f"ApplyForce to {target}: refused the force at t={t_s:.2f} s")

    executor.tap(FORCE, send)
    return client


class GeminiLoop:
    """The closed loop through gRPC: :func:`serve_forces` and :func:`forward_forces` to it."""

    def __init__(self, executor: Executor, port: int = 0) -> None:
        self.server = serve_forces(executor, port)
        try:
            self.client = forward_forces(executor, self.server.address)
        except BaseException:
            self.server.close()
            raise

    @property
    def port(self) -> int:
        return self.server.port

    def close(self) -> None:
        self.client.close()
        self.server.close()

    def __enter__(self) -> GeminiLoop:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
