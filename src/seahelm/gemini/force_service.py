"""Gemini's force service over gRPC: a server that receives forces, a client that sends them.

Njord's ROS bridge forwards each ``/force_control`` message to Gemini (Njord's Unity simulator)
as one unary call ``gemini.forcecontrol.ForceControl/ApplyForce(ForceRequest{vesselId,
generalizedForce{x y z k m n}}) -> ForceResponse{success}``; ``force_control.proto`` beside this
module is that interface. The six values travel as proto3 ``float`` (32-bit) and are passed
through unchanged in both directions: no sign or frame conversion happens here (the forces on
``/force_control`` are in Njord's boundary convention).

The message classes are generated from the ``.proto`` when this module is imported
(``grpc.protos_and_services``, with the protoc compiler that the grpcio-tools wheel carries):
the shipped ``.proto`` is the only definition, so there is no generated copy to regenerate or to
drift from it, and nothing is downloaded. The package's root must be on ``sys.path``, as it is
for an installed or editable seahelm.

:class:`ForceServer` listens on 127.0.0.1 unless given another host, accepts only finite
forces for its vessel id and hands each accepted one, as :class:`seahelm.messages.
GeneralizedForce`, to a callback before it answers; :class:`ForceClient` wraps the call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent import futures
from types import ModuleType, TracebackType
from typing import Any

import grpc

from seahelm.errors import SeahelmError
from seahelm.messages import GeneralizedForce

__all__ = [
    "LOOPBACK",
    "PROTO",
    "VESSEL_ID",
    "ForceClient",
    "ForceServer",
    "GeminiError",
    "force_control_modules",
]

PROTO = "seahelm/gemini/force_control.proto"  # relative to a sys.path entry, as protoc sees it
VESSEL_ID = "Milliampere"  # the vessel id Njord's bridge sends
LOOPBACK = "127.0.0.1"
_FIELDS = ("x", "y", "z", "k", "m", "n")


class GeminiError(SeahelmError):
    """The force service cannot be served or reached, or it refused a force."""


def force_control_modules() -> tuple[ModuleType, ModuleType]:
    """The ``_pb2`` (messages) and ``_pb2_grpc`` (stub, servicer) modules of the ``.proto``."""
    try:
        protos, services = grpc.protos_and_services(PROTO)
    except ModuleNotFoundError as exc:
        raise GeminiError(
            f"{PROTO}: expected it under a sys.path entry (install seahelm), got {exc}"
        ) from None
    return protos, services


_pb2, _pb2_grpc = force_control_modules()


class _Servicer:
    """The generated servicer's one method (the registration only calls ``ApplyForce``)."""

    def __init__(self, handle: Callable[[Any], bool]) -> None:
        self._handle = handle

    def ApplyForce(self, request: Any, context: grpc.ServicerContext) -> Any:  # noqa: N802
        return _pb2.ForceResponse(success=self._handle(request))


class ForceServer:
    """Serves ``ApplyForce`` on ``host:port`` (port 0: a free one; :attr:`port` tells which).

    A request is refused (``success=false``, the callback not called) when its vessel id is
    not ``vessel_id``, it has no force, or any of the six values is not finite. Otherwise
    ``on_force`` gets the force, fields as received, and the call returns once it has: a client
    whose blocking call returned knows the force has been handed over. Calls are handled one
    at a time on the server's own thread, so ``on_force`` must be safe to call from it.
    """

    def __init__(
        self,
        on_force: Callable[[GeneralizedForce], None],
        port: int = 0,
        host: str = LOOPBACK,
        vessel_id: str = VESSEL_ID,
    ) -> None:
        self.on_force = on_force
        self.vessel_id = vessel_id
        self.host = host
        self.accepted = 0
        self.refused = 0
        # one worker: calls never overlap; no SO_REUSEPORT: a port in use is an error, not shared
        self._server = grpc.server(
            futures.ThreadPoolExecutor(max_workers=1), options=[("grpc.so_reuseport", 0)]
        )
        _pb2_grpc.add_ForceControlServicer_to_server(_Servicer(self._apply), self._server)
        address = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
        try:
            bound = self._server.add_insecure_port(address)
        except RuntimeError:
            bound = 0
        if bound == 0:
            raise GeminiError(f"ApplyForce server: cannot listen on {address} (port in use?)")
        self.port: int = bound
        self._server.start()

    @property
    def address(self) -> str:
        """``host:port`` as a client dials it."""
        return f"[{self.host}]:{self.port}" if ":" in self.host else f"{self.host}:{self.port}"

    def _apply(self, request: Any) -> bool:
        if request.vesselId != self.vessel_id or not request.HasField("generalizedForce"):
            self.refused += 1
            return False
        values = [float(getattr(request.generalizedForce, f)) for f in _FIELDS]
        if not all(math.isfinite(v) for v in values):
            self.refused += 1
            return False
        self.on_force(GeneralizedForce(*values))
        self.accepted += 1
        return True

    def close(self, grace_s: float | None = None) -> None:
        """Stop serving (calls in flight get ``grace_s`` to finish)."""
        self._server.stop(grace_s).wait()

    def __enter__(self) -> ForceServer:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class ForceClient:
    """Calls ``ApplyForce`` on ``target`` (``host:port``) as Njord's bridge does.

    The first call waits up to ``timeout_s`` for the server to come up; a call that fails
    (no server, deadline passed, an error in the server) raises :class:`GeminiError`.
    """

    def __init__(self, target: str, vessel_id: str = VESSEL_ID, timeout_s: float = 10.0) -> None:
        self.target = target
        self.vessel_id = vessel_id
        self.timeout_s = timeout_s
        self._channel = grpc.insecure_channel(target)
        self._stub = _pb2_grpc.ForceControlStub(self._channel)

    def apply_force(self, force: GeneralizedForce) -> bool:
        """Send ``force`` (fields unchanged, as 32-bit floats: beyond their range a value
        goes as infinite, which a seahelm server refuses); whether the server accepted it."""
        request = _pb2.ForceRequest(
            vesselId=self.vessel_id,
            generalizedForce=_pb2.GeneralizedForce(**{f: getattr(force, f) for f in _FIELDS}),
        )
        try:
            response = self._stub.ApplyForce(request, timeout=self.timeout_s, wait_for_ready=True)
        except grpc.RpcError as exc:
            code = exc.code() if isinstance(exc, grpc.Call) else None
            details = exc.details() if isinstance(exc, grpc.Call) else str(exc)
            raise GeminiError(f"ApplyForce to {self.target}: {code}: {details}") from None
        return bool(response.success)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> ForceClient:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
