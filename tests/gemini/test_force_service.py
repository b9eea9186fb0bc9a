"""Gemini's ApplyForce service: the wire interface, what the server accepts, where it listens,
and the vessel moving under forces that came through it."""

from __future__ import annotations

import math
import socket
import struct
from collections.abc import Iterator

import grpc
import numpy as np
import pytest

from seahelm.gemini import VESSEL_ID, ForceClient, ForceServer, GeminiError, serve_forces
from seahelm.messages import GeneralizedForce, Odometry
from seahelm.nodes import GROUND_TRUTH
from seahelm.nodes.simulator import VesselSimNode
from seahelm.parameters import environment_params, vessel_params
from seahelm.runtime.executor import Executor
from seahelm.schema.world import Environment, Vessel
from seahelm.sim.vessel import VesselState

METHOD = "/gemini.forcecontrol.ForceControl/ApplyForce"


def _wire_request(vessel_id: str, values: tuple[float, ...]) -> bytes:
    """ForceRequest encoded by hand from the interface Njord's bridge speaks: vesselId = 1
    (string), generalizedForce = 2 (message of six 32-bit floats x..n, fields 1..6)."""
    force = b"".join(
        bytes([(number << 3) | 5]) + struct.pack("<f", v)
        for number, v in enumerate(values, start=1)
    )
    name = vessel_id.encode()
    return bytes([0x0A, len(name)]) + name + bytes([0x12, len(force)]) + force


@pytest.fixture
def received() -> Iterator[tuple[ForceServer, list[GeneralizedForce]]]:
    got: list[GeneralizedForce] = []
    with ForceServer(got.append) as server:
        yield server, got


def test_the_wire_interface_is_gemini_s(
    received: tuple[ForceServer, list[GeneralizedForce]],
) -> None:
    """A request encoded from the field numbers, not from our .proto, is understood: service,
    method, field numbers and float widths are Gemini's, and the values arrive unchanged."""
    server, got = received
    values = (12.5, -3.25, 0.0, 1.0, -2.0, 7.75)
    with grpc.insecure_channel(server.address) as channel:
        call = channel.unary_unary(METHOD)
        assert call(_wire_request(VESSEL_ID, values), timeout=10) == b"\x08\x01"  # success
        assert call(_wire_request("Gunnerus", values), timeout=10) == b""  # success false
    assert got == [GeneralizedForce(*values)]


def test_forces_pass_unchanged_and_bad_ones_are_refused(
    received: tuple[ForceServer, list[GeneralizedForce]],
) -> None:
    server, got = received
    sent = GeneralizedForce(x=0.1, y=-40.0, z=3.0, k=-0.5, m=2.0, n=-15.3)
    with ForceClient(server.address) as client:
        assert client.apply_force(sent)
        for field in ("x", "y", "z", "k", "m", "n"):
            for bad in (math.nan, math.inf, -math.inf):
                assert not client.apply_force(GeneralizedForce(**{field: bad}))
    with ForceClient(server.address, vessel_id="milliampere") as stranger:
        assert not stranger.apply_force(sent)
    # no sign or frame conversion: each field as sent, rounded to the wire's float32
    assert got == [GeneralizedForce(*(float(np.float32(v)) for v in _values(sent)))]
    assert (server.accepted, server.refused) == (1, 19)


def _values(force: GeneralizedForce) -> tuple[float, ...]:
    return (force.x, force.y, force.z, force.k, force.m, force.n)


def test_a_request_without_a_force_is_refused(
    received: tuple[ForceServer, list[GeneralizedForce]],
) -> None:
    server, got = received
    name = VESSEL_ID.encode()
    with grpc.insecure_channel(server.address) as channel:
        assert channel.unary_unary(METHOD)(bytes([0x0A, len(name)]) + name, timeout=10) == b""
    assert got == []


def _can_connect(host: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(2.0)
        return s.connect_ex((host, port)) == 0


def _other_local_addresses() -> list[str]:
    """Addresses of this machine other than 127.0.0.1 that a listener on every interface
    would answer on: another loopback address, and the address of the default route's
    interface if there is one (a UDP connect sends nothing)."""
    found = []
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("0.0.0.0", 0))
        probe.listen()
        if _can_connect("127.0.0.2", probe.getsockname()[1]):
            found.append("127.0.0.2")
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as udp:
            try:
                udp.connect(("192.0.2.1", 9))  # TEST-NET-1: routing only
                own = udp.getsockname()[0]
            except OSError:
                own = "127.0.0.1"
        if not own.startswith("127.") and _can_connect(own, probe.getsockname()[1]):
            found.append(own)
    return found


def test_the_server_listens_on_127_0_0_1_only(
    received: tuple[ForceServer, list[GeneralizedForce]],
) -> None:
    server, _ = received
    assert server.host == "127.0.0.1" and server.address == f"127.0.0.1:{server.port}"
    assert server.port > 0 and _can_connect("127.0.0.1", server.port)
    others = _other_local_addresses()
    if not others:
        pytest.skip("no local address besides 127.0.0.1 to try")
    for host in others:
        assert not _can_connect(host, server.port), host


def test_a_port_in_use_is_an_error(received: tuple[ForceServer, list[GeneralizedForce]]) -> None:
    server, _ = received
    with pytest.raises(GeminiError, match=f"cannot listen on 127.0.0.1:{server.port}"):
        ForceServer(lambda force: None, server.port)


def test_no_server_is_an_error() -> None:
    with socket.socket() as s:  # a port that nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with (
        ForceClient(f"127.0.0.1:{port}", timeout_s=0.5) as client,
        pytest.raises(GeminiError, match=f"ApplyForce to 127.0.0.1:{port}"),
    ):
        client.apply_force(GeneralizedForce())


def test_the_vessel_moves_as_commanded_over_grpc() -> None:
    """The simulator's vessel_sim alone, driven by a Gemini client: a positive surge force
    speeds it up, a negative one slows it down, a refused one changes nothing."""
    node = VesselSimNode(
        vessel_params(Vessel()), environment_params(Environment()), VesselState(0, 0, 0, 0, 0, 0)
    )
    executor = Executor([node], seed=0)
    truth: list[Odometry] = []
    executor.tap(GROUND_TRUTH, lambda t, msg: truth.append(msg))
    with serve_forces(executor) as server, ForceClient(server.address) as client:
        executor.run(1.0)
        assert truth[-1].surge_mps == 0.0
        assert client.apply_force(GeneralizedForce(x=60.0))
        executor.run(11.0)
        ahead = truth[-1]
        assert ahead.surge_mps > 0.5 and ahead.x_world_m > 2.0
        assert not client.apply_force(GeneralizedForce(x=-60.0, n=math.nan))
        executor.run(21.0)
        assert truth[-1].surge_mps > ahead.surge_mps  # still pushed ahead
        assert client.apply_force(GeneralizedForce(x=-60.0))
        executor.run(31.0)
        assert truth[-1].surge_mps < 0.0
        assert (server.accepted, server.refused) == (2, 1)
