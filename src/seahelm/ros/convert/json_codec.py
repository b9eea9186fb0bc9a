"""seahelm's own messages as JSON: the ``data`` of the std_msgs/String that carries them on ROS.

``{"type": CLASS_NAME, FIELD: VALUE, ...}`` with the dataclass's field names and units; tuples
are arrays, nested messages objects, numpy arrays ``{"shape": [...], "data": [...]}``
(row-major), and floats keep every bit (Python's repr; non-finite values as NaN / Infinity).
:func:`from_json` raises :class:`ConversionError` and nothing else for any text (not JSON,
another type, a missing field, a value of the wrong type or shape, nesting too deep for the
parser), with the field's path and at most :data:`ECHO_CHARS` of the value, and refuses a
non-finite float everywhere but :data:`NON_FINITE_FIELDS`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import types
import typing
from collections.abc import Hashable
from typing import Any, TypeVar, get_args, get_origin

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.messages import CameraDetections, SafetyStatus

__all__ = ["ECHO_CHARS", "NON_FINITE_FIELDS", "ConversionError", "from_json", "to_json"]

T = TypeVar("T")

#: the fields of seahelm's own messages whose floats may be NaN or infinite by design (see
#: their classes' docstrings); every other float of a JSON message must be finite
NON_FINITE_FIELDS: frozenset[tuple[type, str]] = frozenset(
    {
        (SafetyStatus, "barrier_values"),  # NaN when the filter stopped the vessel
        (CameraDetections, "rejected_px"),  # features the tracker lost
    }
)
#: the most characters of an offending value that an error message echoes
ECHO_CHARS = 80


class ConversionError(SeahelmError):
    """A ROS message that cannot become a seahelm message (or the reverse)."""


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return {"shape": list(value.shape), "data": value.ravel().tolist()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _echo(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= ECHO_CHARS else f"{text[: ECHO_CHARS - 3]}..."


def _build(hint: Any, value: Any, where: str, finite: bool) -> Any:
    origin = get_origin(hint)
    args = get_args(hint)
    if origin in (typing.Union, types.UnionType) and len(args) == 2 and type(None) in args:
        if value is None:  # an optional field: ``X | None``
            return None
        return _build(next(a for a in args if a is not type(None)), value, where, finite)
    if dataclasses.is_dataclass(hint):
        return _dataclass_from(typing.cast(type, hint), value, where)
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, list):
            raise ConversionError(f"{where}: expected an array, got {_echo(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_build(args[0], v, f"{where}[{i}]", finite) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConversionError(
                f"{where}: expected an array of {len(args)}, got {len(value)}: {_echo(value)}"
            )
        return tuple(
            _build(a, v, f"{where}[{i}]", finite)
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is np.ndarray:
        return _array(get_args(get_args(hint)[1])[0], value, where, finite)
    if hint is float:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ConversionError(f"{where}: expected float, got {_echo(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise ConversionError(f"{where}: expected float, got {_echo(value)}") from None
        if finite and not math.isfinite(number):
            raise ConversionError(f"{where}: expected a finite float, got {number!r}")
        return number
    if hint in (int, str, bool):
        if isinstance(value, hint) and not (hint is int and isinstance(value, bool)):
            return value
        raise ConversionError(f"{where}: expected {hint.__name__}, got {_echo(value)}")
    raise ConversionError(f"{where}: cannot decode a field of type {hint}")


def _array(dtype: Any, value: Any, where: str, finite: bool) -> np.ndarray:
    if not (isinstance(value, dict) and isinstance(value.get("data"), list)):
        raise ConversionError(
            f"{where}: expected {{'shape': [...], 'data': [...]}}, got {_echo(value)}"
        )
    shape = value.get("shape")
    if not (isinstance(shape, list) and all(type(n) is int and n >= 0 for n in shape)):
        raise ConversionError(f"{where}.shape: expected sizes, got {_echo(shape)}")
    data = value["data"]
    if len(data) != math.prod(shape):
        raise ConversionError(
            f"{where}: expected {math.prod(shape)} values for {shape}, got {len(data)}"
        )
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in data):
        raise ConversionError(f"{where}.data: expected numbers, got {_echo(data)}")
    try:
        out = np.asarray(data, dtype=dtype).reshape(shape)
    except (OverflowError, ValueError, TypeError):
        raise ConversionError(
            f"{where}.data: expected {np.dtype(dtype).name} values, got {_echo(data)}"
        ) from None
    if finite and out.dtype.kind == "f" and not np.isfinite(out).all():
        raise ConversionError(f"{where}.data: expected finite values, got {_echo(data)}")
    return out


@functools.cache
def _hints(kind: Hashable) -> dict[str, Any]:
    return typing.get_type_hints(kind)


def _dataclass_from(kind: type[T], obj: Any, where: str) -> T:
    if not isinstance(obj, dict):
        raise ConversionError(f"{where}: expected a JSON object, got {obj!r}")
    hints = _hints(typing.cast(Hashable, kind))
    values = {}
    for f in dataclasses.fields(kind):  # type: ignore[arg-type]
        if f.name not in obj:
            raise ConversionError(f"{where}.{f.name}: missing")
        finite = (kind, f.name) not in NON_FINITE_FIELDS
        values[f.name] = _build(hints[f.name], obj[f.name], f"{where}.{f.name}", finite)
    return kind(**values)


def to_json(msg: Any) -> str:
    """The JSON text of one of seahelm's own messages (see the module's docstring)."""
    return json.dumps({"type": type(msg).__name__, **_plain(msg)})


def from_json(kind: type[T], text: str) -> T:
    """The seahelm message of class ``kind`` from :func:`to_json`'s text; a
    :class:`ConversionError` for anything else (see the module's docstring)."""
    name = kind.__name__
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConversionError(f"{name}: not JSON: {exc}") from None
    except RecursionError:
        raise ConversionError(f"{name}: not JSON: nested too deep") from None
    if not isinstance(obj, dict) or obj.get("type") != name:
        got = obj.get("type") if isinstance(obj, dict) else obj
        raise ConversionError(f"{name}: type: expected {name!r}, got {_echo(got)}")
    try:
        return _dataclass_from(kind, obj, name)
    except RecursionError:  # nesting the message's fields do not have, in a field of any type
        raise ConversionError(f"{name}: nested too deep") from None
