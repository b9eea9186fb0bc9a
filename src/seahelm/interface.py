"""The signs of Njord's body-frame topics, converted here and nowhere else.

seahelm's body frame is x forward, y to port, yaw counter-clockwise seen from above (positive
yaw rate and yaw moment turn the bow to port). Njord's ``ros_clients/GeneralizedForce`` on
``/force_control`` names its fields after SNAME (x forward, y to starboard, n about the
downward z axis: a positive n turns the bow to starboard), and Njord's joystick client negates
the stick axes for y and n, which fits that convention. Nothing public states the signs of
``/nav/twist`` (geometry_msgs/TwistStamped); seahelm assumes the same SNAME axes there.

:class:`BoundarySigns` says, for each of the four channels that differ between the two
conventions, which way a positive value on the topic points ("starboard") or turns the bow
("starboard": clockwise from above). Its defaults are Njord's; a scenario's ``interface``
section flips any of them (``interface: {twist_yaw_rate: port}``) for a vessel or simulator
that speaks otherwise. Both sides of the built-in simulator speak the boundary convention, so
every run converts both ways: the inner loop (:func:`force_message`), the simulated hull
(:func:`body_force`), the simulated sensors (:func:`twist_message`) and the fusion
(:func:`body_velocity`).

How to check a vessel in one minute: command a pure positive n (``rostopic pub /force_control
ros_clients/GeneralizedForce '{n: 20.0}' -r 10``): with ``force_n: starboard`` the bow must turn
to starboard, the heading in ``/nav/pose`` increasing, and with ``twist_yaw_rate: starboard``
``/nav/twist``'s angular.z must be positive meanwhile.

Njord's cameras (``/optical/{Front,Starboard,Back,Port}/image_raw``, 100 deg each) look
along the bow, to starboard, astern and to port: :data:`CAMERA_YAW_DEG` gives each one's
optical axis in seahelm's body frame (degrees counter-clockwise from the bow, to port).

Njord's message and Gemini's gRPC carry the force as float32: ROS 1 and gRPC round it on the
wire, an in-process run keeps float64 (rounding it there would move the bundled campaigns'
figures by the chaos of the closed loop, not by anything the rounding means:
docs/decisions.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from pydantic import ConfigDict

from seahelm.messages import GeneralizedForce, Header, Twist, TwistStamped, Vector3

__all__ = [
    "CAMERA_NAMES",
    "CAMERA_YAW_DEG",
    "NJORD",
    "BoundarySigns",
    "CameraName",
    "Side",
    "body_force",
    "body_velocity",
    "force_message",
    "twist_message",
]

#: Njord's cameras by name, the ``{name}`` of ``/optical/{name}/image_raw``
CameraName = Literal["Front", "Starboard", "Back", "Port"]
CAMERA_NAMES: tuple[CameraName, ...] = ("Front", "Starboard", "Back", "Port")
#: each camera's optical axis off the bow, counter-clockwise (to port) [deg]: Starboard looks
#: 90 deg to starboard, Back astern, Port 90 deg to port
CAMERA_YAW_DEG: dict[CameraName, float] = {
    "Front": 0.0,
    "Starboard": -90.0,
    "Back": 180.0,
    "Port": 90.0,
}

#: which way a positive value on a topic points (y) or turns the bow (n, yaw rate)
Side = Literal["starboard", "port"]


@dataclass(frozen=True, slots=True)
class BoundarySigns:
    """The side a positive value of each channel points to or turns the bow to (default Njord's:
    SNAME). seahelm's internal frame is "port" on all four."""

    __pydantic_config__: ClassVar[ConfigDict] = ConfigDict(extra="forbid")

    force_y: Side = "starboard"
    force_n: Side = "starboard"
    twist_y: Side = "starboard"
    twist_yaw_rate: Side = "starboard"


#: Njord's convention (SNAME axes), the default
NJORD = BoundarySigns()


def _sign(side: Side) -> float:
    """+1 where the boundary's axis is the internal one (to port), -1 where it is reversed."""
    return 1.0 if side == "port" else -1.0


def force_message(
    surge_n: float, sway_port_n: float, yaw_ccw_nm: float, signs: BoundarySigns
) -> GeneralizedForce:
    """``/force_control`` for a force in seahelm's body frame (sway to port, yaw moment
    counter-clockwise)."""
    return GeneralizedForce(
        x=surge_n, y=_sign(signs.force_y) * sway_port_n, n=_sign(signs.force_n) * yaw_ccw_nm
    )


def body_force(msg: GeneralizedForce, signs: BoundarySigns) -> tuple[float, float, float]:
    """(surge [N], sway to port [N], yaw moment counter-clockwise [N m]) of ``/force_control``."""
    return msg.x, _sign(signs.force_y) * msg.y, _sign(signs.force_n) * msg.n


def twist_message(
    header: Header,
    surge_mps: float,
    sway_port_mps: float,
    yaw_rate_ccw_rps: float,
    signs: BoundarySigns,
) -> TwistStamped:
    """``/nav/twist`` for a body velocity in seahelm's frame (sway to port, yaw rate
    counter-clockwise)."""
    return TwistStamped(
        header,
        Twist(
            Vector3(surge_mps, _sign(signs.twist_y) * sway_port_mps, 0.0),
            Vector3(0.0, 0.0, _sign(signs.twist_yaw_rate) * yaw_rate_ccw_rps),
        ),
    )


def body_velocity(msg: TwistStamped, signs: BoundarySigns) -> tuple[float, float, float]:
    """(surge [m/s], sway to port [m/s], yaw rate counter-clockwise [rad/s]) of ``/nav/twist``."""
    t = msg.twist
    return (
        t.linear.x,
        _sign(signs.twist_y) * t.linear.y,
        _sign(signs.twist_yaw_rate) * t.angular.z,
    )
