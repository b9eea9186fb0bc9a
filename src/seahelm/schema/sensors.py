"""The simulated sensors: GNSS fix and heading, body velocity, dropouts and faults."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from seahelm.schema.base import NonNegativeFloat, Probability, Rate, Section

__all__ = [
    "Dropout",
    "Fault",
    "Gnss",
    "Sensors",
    "VelocitySensor",
]


class Gnss(Section):
    rate_hz: Rate = 5.0
    noise_std_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.5
    bias_walk_m_per_sqrt_s: Annotated[float, Field(ge=0.0, le=10.0)] = 0.01
    heading_noise_std_deg: Annotated[float, Field(ge=0.0, le=180.0)] = 1.0


class VelocitySensor(Section):
    rate_hz: Rate = 10.0
    noise_std_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 0.05
    yaw_rate_noise_std_rps: Annotated[float, Field(ge=0.0, le=10.0)] = 0.01


class Dropout(Section):
    """No message on ``topic`` between ``start_s`` and ``end_s`` (the GNSS fix and heading,
    the body twist, or one camera's frames); with ``frozen`` the last message before it
    again and again instead, under new stamps (a hung receiver or driver). A dropout of a
    camera that ``perception.cameras`` leaves out has nothing to silence."""

    topic: Literal[
        "/nav/pose",
        "/nav/twist",
        "/optical/Front/image_raw",
        "/optical/Starboard/image_raw",
        "/optical/Back/image_raw",
        "/optical/Port/image_raw",
    ] = "/nav/pose"
    start_s: NonNegativeFloat
    end_s: NonNegativeFloat
    frozen: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> Dropout:
        if self.end_s < self.start_s:
            raise ValueError(f"expected end_s >= start_s, got {self.end_s} < {self.start_s}")
        return self


class Fault(Section):
    """Corrupted messages on ``topic`` between ``start_s`` and ``end_s``: ``nan`` (every value
    NaN), ``bias`` (every message off by ``size``: metres east on ``/nav/pose``'s fix, m/s on
    ``/nav/twist``'s surge) or ``spike`` (one message in five, drawn from the run's seed, off by
    ``size`` in a random direction: multipath outliers)."""

    topic: Literal["/nav/pose", "/nav/twist"] = "/nav/pose"
    start_s: NonNegativeFloat
    end_s: NonNegativeFloat
    kind: Literal["nan", "bias", "spike"]
    size: Annotated[float, Field(ge=0.0, le=1e5)] = 0.0

    @model_validator(mode="after")
    def _ordered(self) -> Fault:
        if self.end_s < self.start_s:
            raise ValueError(f"expected end_s >= start_s, got {self.end_s} < {self.start_s}")
        return self


class Sensors(Section):
    gnss: Gnss = Gnss()
    velocity: VelocitySensor = VelocitySensor()
    drop_probability: Probability = 0.0
    dropouts: tuple[Dropout, ...] = ()
    faults: tuple[Fault, ...] = ()
