"""Shared pieces of the scenario schema: the section base class and the bounded number types.

Every number of a scenario file is finite and within the bounds where a run means something.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "Coordinate",
    "Heading",
    "NonNegativeFloat",
    "Physical",
    "PositiveFloat",
    "Probability",
    "Rate",
    "Section",
    "Size",
    "Speed",
    "Window",
]

PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegativeFloat = Annotated[float, Field(ge=0.0)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
#: a position east or north of the origin: within 1000 km (the local ENU plane's reach)
Coordinate = Annotated[float, Field(ge=-1e6, le=1e6)]
#: a heading in degrees: any finite angle, wrapped where used
Heading = Annotated[float, Field(ge=-1e4, le=1e4)]
#: a speed of the water or of a boat
Speed = Annotated[float, Field(ge=-50.0, le=50.0)]
#: a boat's or the vessel's length or width
Size = Annotated[float, Field(gt=0.0, le=500.0)]
#: a sensor's or a loop's rate: from one message in 100 s to 1 kHz
Rate = Annotated[float, Field(ge=0.01, le=1000.0)]
#: a physical parameter of the hull (mass, inertia, drag, force limit)
Physical = Annotated[float, Field(gt=0.0, le=1e9)]


class Section(BaseModel):
    """A section of a scenario file: unknown fields, NaN and infinities are refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Window(Section):
    """A fault's time window in simulated seconds: on from ``start_s`` until ``end_s``
    (``start_s <= t < end_s``, as the sensors' dropouts and faults)."""

    start_s: NonNegativeFloat
    end_s: NonNegativeFloat

    @model_validator(mode="after")
    def _ordered(self) -> Window:
        if self.end_s < self.start_s:
            raise ValueError(f"expected end_s >= start_s, got {self.end_s} < {self.start_s}")
        return self

    def on(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s
