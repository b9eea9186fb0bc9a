"""A node's conformance to the node contract, checked as a runtime would use it.

:func:`check_node` is to a seahelm node what Gymnasium's ``check_env`` is to an environment:
run it on your own node before putting it in a graph. It checks

- the declaration: a non-empty ``name``; a finite positive ``rate_hz``; ``inputs`` and
  ``outputs`` mapping topic names (``/...``) to message types (frozen dataclasses, as in
  :mod:`seahelm.messages`); ``optional_inputs`` among the inputs;
- the steps: from ``initial_state(rng)``, each ``step`` at ``t = k / rate_hz`` returns a
  :class:`~seahelm.runtime.node.Step` whose outputs are declared outputs of the declared
  types, and does not raise;
- determinism: the same seed and the same inputs give the same outputs, even after an earlier
  run (a node keeps its state in the state, not in itself); fields listed in ``wall_clock``
  (a measured duration, e.g. ``(PlannerStatus, "solve_ms")``) are left out of the comparison.

The inputs of step ``k`` are ``feed[k]`` (topic -> the messages that arrived since the last
step, oldest first), given to the node as the executor does (:class:`Inputs`: ``new`` and
``latest``); without a feed the node steps three times with nothing.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Collection, Mapping, Sequence
from typing import Any

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["NodeCheckError", "check_node", "same_messages"]


class NodeCheckError(SeahelmError):
    """A node does not keep the node contract."""


def _is_message_type(kind: Any) -> bool:
    return (
        isinstance(kind, type)
        and dataclasses.is_dataclass(kind)
        and bool(getattr(kind, "__dataclass_params__").frozen)  # noqa: B009 (dataclass internals)
    )


def _check_ports(name: str, label: str, ports: Any) -> None:
    if not isinstance(ports, Mapping):
        raise NodeCheckError(f"{name}: {label}: expected a mapping topic -> type, got {ports!r}")
    for topic, kind in ports.items():
        if not (isinstance(topic, str) and topic.startswith("/") and len(topic) > 1):
            raise NodeCheckError(f"{name}: {label}: expected a topic name '/...', got {topic!r}")
        if not _is_message_type(kind):
            raise NodeCheckError(
                f"{name}: {label} {topic}: expected a message type (a frozen dataclass), "
                f"got {kind!r}"
            )


def _check_declaration(node: Node[Any]) -> None:
    name = getattr(node, "name", None)
    if not (isinstance(name, str) and name):
        raise NodeCheckError(f"{type(node).__name__}: name: expected a non-empty str, got {name!r}")
    rate = getattr(node, "rate_hz", None)
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0 < rate < math.inf:
        raise NodeCheckError(f"{name}: rate_hz: expected a finite positive number, got {rate!r}")
    _check_ports(name, "inputs", getattr(node, "inputs", None))
    _check_ports(name, "outputs", getattr(node, "outputs", None))
    extra = set(node.optional_inputs) - set(node.inputs)
    if extra:
        raise NodeCheckError(f"{name}: optional_inputs not among the inputs: {sorted(extra)}")


def _run(
    node: Node[Any], seed: int, feed: Sequence[Mapping[str, Sequence[Any]]]
) -> list[dict[str, Any]]:
    """Step ``node`` through ``feed`` from a fresh state; the outputs of every step."""
    state = node.initial_state(np.random.default_rng(seed))
    latest: dict[str, Any] = {topic: None for topic in node.inputs}
    published: list[dict[str, Any]] = []
    for k, delivered in enumerate(feed):
        t_s = k / node.rate_hz
        unknown = set(delivered) - set(node.inputs)
        if unknown:
            raise NodeCheckError(f"{node.name}: feed[{k}]: not inputs: {sorted(unknown)}")
        new = {topic: tuple(delivered.get(topic, ())) for topic in node.inputs}
        for topic, msgs in new.items():
            if msgs:
                latest[topic] = msgs[-1]
        try:
            result = node.step(t_s, state, Inputs(new, dict(latest)))
        except Exception as exc:
            raise NodeCheckError(
                f"{node.name}: step {k} at t={t_s:g} s raised {type(exc).__name__}: {exc}"
            ) from exc
        if not isinstance(result, Step):
            raise NodeCheckError(
                f"{node.name}: step {k}: expected a Step, got {type(result).__name__}"
            )
        for topic, msg in result.outputs.items():
            kind = node.outputs.get(topic)
            if kind is None:
                raise NodeCheckError(f"{node.name}: step {k}: published undeclared {topic}")
            if not isinstance(msg, kind):
                raise NodeCheckError(
                    f"{node.name}: step {k}: published {type(msg).__name__} on {topic}, "
                    f"declared {kind.__name__}"
                )
        state = result.state
        published.append(dict(result.outputs))
    return published


def same_messages(a: Any, b: Any, wall_clock: Collection[tuple[type, str]] = ()) -> bool:
    """Whether two messages (or fields) are equal, NaN equal to NaN, arrays element by element,
    the ``wall_clock`` fields (message type, field name) left out."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            same_messages(getattr(a, f.name), getattr(b, f.name), wall_clock)
            for f in dataclasses.fields(a)
            if (type(a), f.name) not in wall_clock
        )
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        nan = a.dtype.kind in "fc" and b.dtype.kind in "fc"
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=nan))
    if isinstance(a, tuple | list):
        return (
            isinstance(b, tuple | list)
            and len(a) == len(b)
            and all(same_messages(x, y, wall_clock) for x, y in zip(a, b, strict=True))
        )
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def check_node(
    node: Node[Any],
    seed: int = 0,
    feed: Sequence[Mapping[str, Sequence[Any]]] | None = None,
    wall_clock: Collection[tuple[type, str]] = (),
) -> None:
    """Raise :class:`NodeCheckError` naming the first way ``node`` breaks the node contract
    (see the module docstring); return None when it keeps it."""
    _check_declaration(node)
    steps = [{}, {}, {}] if feed is None else list(feed)
    first = _run(node, seed, steps)
    again = _run(node, seed, steps)
    for k, (a, b) in enumerate(zip(first, again, strict=True)):
        if a.keys() != b.keys():
            raise NodeCheckError(
                f"{node.name}: step {k}: not deterministic: published {sorted(a)} once and "
                f"{sorted(b)} from the same seed and inputs"
            )
        for topic, msg in a.items():
            if not same_messages(msg, b[topic], wall_clock):
                raise NodeCheckError(
                    f"{node.name}: step {k}: not deterministic: {topic} differs between two "
                    "runs from the same seed and inputs"
                )
