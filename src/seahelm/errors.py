"""The one exception family of seahelm.

A user mistake (a bad scenario file, an unknown name) raises a :class:`SeahelmError` whose
message is one line naming the file, the field and what was expected; the CLI prints it and
exits with code 2. Faults during a run are never raised: each module documents its fallback.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import TypeVar

__all__ = ["ScenarioError", "SeahelmError", "UnknownNameError", "did_you_mean", "lookup"]

T = TypeVar("T")


class SeahelmError(Exception):
    """Base class of every error seahelm raises on purpose."""


class ScenarioError(SeahelmError):
    """A scenario file or value is invalid: `file: field.path: expected ..., got ...`."""


class UnknownNameError(SeahelmError, KeyError):
    """A name looked up in a registry (scenario, model, controller) does not exist."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


def did_you_mean(name: str, options: Iterable[str]) -> str:
    """ "; did you mean NAME?" for the option closest to ``name``, or "" when none is close."""
    close = difflib.get_close_matches(name, list(options), n=1)
    return f"; did you mean {close[0]}?" if close else ""


def lookup(registry: Mapping[str, T], name: str, what: str) -> T:
    """``registry[name]``, or an :class:`UnknownNameError` that names ``what`` (the field or
    option), lists the names and suggests the closest."""
    if name in registry:
        return registry[name]
    raise UnknownNameError(
        f"{what}: expected one of {', '.join(registry)}, got {name!r}{did_you_mean(name, registry)}"
    )
