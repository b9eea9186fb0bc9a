"""The inner-loop controllers by name (report IV-D): ``mrac`` and ``pi``."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import fields
from typing import Any

from seahelm.control.inner_loop import InnerLoopController, NominalModel
from seahelm.control.mrac import MRACController
from seahelm.control.pi_baseline import PIController
from seahelm.errors import UnknownNameError

__all__ = ["INNER_LOOP_CONTROLLERS", "make_inner_loop"]


INNER_LOOP_CONTROLLERS: dict[str, type[MRACController] | type[PIController]] = {
    "mrac": MRACController,
    "pi": PIController,
}
"""Inner-loop controllers by name; each class has ``params_type`` and ``create``."""


def make_inner_loop(name: str, nominal: NominalModel, **params: Any) -> InnerLoopController[Any]:
    """Build the inner-loop controller ``name`` (``"mrac"`` or ``"pi"``) for ``nominal``.

    ``params`` are fields of :class:`MRACParams` or :class:`PIParams`. An unknown controller or
    parameter name raises :class:`~seahelm.errors.UnknownNameError` that lists the options
    (and suggests a close match); a bad value raises :class:`~seahelm.errors.ScenarioError`.
    """
    cls = INNER_LOOP_CONTROLLERS.get(name)
    if cls is None:
        options = sorted(INNER_LOOP_CONTROLLERS)
        raise UnknownNameError(
            f"inner loop controller {name!r}: expected one of "
            f"{', '.join(options)}{_did_you_mean(name, options)}"
        )
    allowed = [f.name for f in fields(cls.params_type)]
    for key in params:
        if key not in allowed:
            raise UnknownNameError(
                f"inner loop controller {name!r}: unknown parameter {key!r}, expected one of "
                f"{', '.join(allowed)}{_did_you_mean(key, allowed)}"
            )
    return cls.create(nominal, **params)


def _did_you_mean(name: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
