"""The one exception family of seahelm.

A user mistake (a bad scenario file, an unknown name) raises a :class:`SeahelmError` whose
message is one line naming the file, the field and what was expected; the CLI prints it and
exits with code 2. Faults during a run are never raised: each module documents its fallback.
"""

from __future__ import annotations

__all__ = ["ScenarioError", "SeahelmError", "UnknownNameError"]


class SeahelmError(Exception):
    """Base class of every error seahelm raises on purpose."""


class ScenarioError(SeahelmError):
    """A scenario file or value is invalid: `file: field.path: expected ..., got ...`."""


class UnknownNameError(SeahelmError, KeyError):
    """A name looked up in a registry (scenario, model, controller) does not exist."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])
