"""Gemini's gRPC force service (Njord's simulator): serve it, call it, run the loop through it.

``force_control.proto`` is the interface; ``force_service`` the server and client; ``loop`` the
wiring of ``/force_control`` in an in-process run through them. A boundary package: the nodes
and algorithms know nothing of it.
"""

from seahelm.gemini.force_service import (
    LOOPBACK,
    VESSEL_ID,
    ForceClient,
    ForceServer,
    GeminiError,
)
from seahelm.gemini.loop import GeminiLoop, forward_forces, serve_forces

__all__ = [
    "LOOPBACK",
    "VESSEL_ID",
    "ForceClient",
    "ForceServer",
    "GeminiError",
    "GeminiLoop",
    "forward_forces",
    "serve_forces",
]
