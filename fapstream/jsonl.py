"""JSON-lines view of wire messages (DESIGN §9): one JSON object per message.

``synth --format jsonl`` and ``listen --json`` print these objects, one per
line. The object is the wire message's fields in wire order (``type``/``op``
first, ``v`` second), with the binary fields made readable:

- ``fap``: a list of 68, slot *i* = FAP *i*+1, an ``int`` where the FAP is
  driven (mask bit set) and ``None`` where it is not; slots 0-1 (FAP 1/2, the
  viseme and expression) are always ``None``. ``mask`` is omitted: the
  ``None``\\s carry it.
- ``viseme`` / ``expression``: the wire lists, or ``None`` when mask bit 1 / 2
  says they are not valid.
- ``tongue`` / ``artic``: ``{name: value}`` with the names from the stream's
  ``hello`` (``tongue_names`` / ``artic_names``).
- every other bin field (``pcm`` of ``audio``, and of a ``phonemes``
  request's ``audio``): standard base64 with padding.
- optional fields that are absent on the wire are absent here.

>>> from fapstream.wire import make_frame
>>> f = make_frame(stream="s", utt=1, seq=0, t_ns=0, pts_ns=5, wall_ns=6,
...                fap={3: 120}, viseme=(4, 0, 63), tongue=[0.5])
>>> obj = to_json(f, tongue_names=["tongue_tip_height"])
>>> obj["fap"][:4], obj["viseme"], obj["expression"], obj["tongue"]
([None, None, 120, None], [4, 0, 63], None, {'tongue_tip_height': 0.5})
>>> from_json(obj, tongue_names=["tongue_tip_height"]) == f
True

Next: ``fapstream.wire`` (the messages), ``docs/protocol.md`` (the contract).
"""
from __future__ import annotations

import json
from typing import Any, Sequence

import msgspec
import numpy as np

from . import wire
from .fap import N_FAPS

__all__ = ["to_json", "from_json", "dumps", "loads"]

# Mask bits 1 and 2 (FAP 1 = viseme, FAP 2 = expression) say whether the
# high-level lists are valid (DESIGN §6); index = bit number - 1.
_VISEME_BIT = 0
_EXPRESSION_BIT = 1


def _named(field: str, values: Sequence[float], names: Sequence[str]) -> dict[str, float]:
    if len(values) != len(names):
        raise ValueError(f"frame has {len(values)} {field} values but {len(names)} "
                         f"{field}_names; pass the names from the stream's hello")
    return dict(zip(names, values))


def to_json(msg: Any, tongue_names: Sequence[str] = (), artic_names: Sequence[str] = ()) -> dict:
    """The DESIGN §9 JSON object of any wire message (data, control request or reply).

    Parameters
    ----------
    msg : a ``fapstream.wire`` message struct.
    tongue_names, artic_names : the names from the stream's ``Hello``; needed
        for frames that carry ``tongue`` / ``artic`` values (one name per value).

    Returns
    -------
    dict with JSON-compatible values only (str, int, float, bool, None, list, dict),
    keys in wire order.

    Raises
    ------
    ValueError
        a frame's ``tongue``/``artic`` list and the given names differ in length.
    TypeError
        *msg* is not a wire message.
    """
    if not isinstance(msg, msgspec.Struct):
        raise TypeError(f"{type(msg).__name__} is not a wire message")
    # to_builtins writes the tag first, then fields in declaration order,
    # omits UNSET fields and turns bytes into base64 strings.
    obj = msgspec.to_builtins(msg)
    if isinstance(msg, wire.Frame):
        driven = wire.unpack_mask(msg.mask)
        values = msg.fap_values()
        obj["fap"] = [int(v) if d and i >= 2 else None
                      for i, (v, d) in enumerate(zip(values.tolist(), driven.tolist()))]
        del obj["mask"]
        if not driven[_VISEME_BIT]:
            obj["viseme"] = None
        if not driven[_EXPRESSION_BIT]:
            obj["expression"] = None
        obj["tongue"] = _named("tongue", msg.tongue, tongue_names)
        if msg.artic is not msgspec.UNSET:
            obj["artic"] = _named("artic", msg.artic, artic_names)
    return obj


def from_json(obj: dict, tongue_names: Sequence[str] = (), artic_names: Sequence[str] = ()) -> Any:
    """The wire message of a JSON-lines object (the inverse of ``to_json``).

    Data messages are recognised by ``type``, requests by ``op``. A frame's
    ``None`` FAP slots become undriven zeros and a ``None`` viseme/expression
    becomes zeros with its mask bit clear, so ``from_json(to_json(f)) == f`` for
    every frame whose undriven slots are 0 (what ``make_frame`` builds). Replies
    (no ``type``/``op``) are not accepted: their type depends on the request.

    Raises
    ------
    fapstream.errors.DecodeError
        the object is not a valid message; the text names the field.
    """
    from .errors import DecodeError

    if not isinstance(obj, dict):
        raise DecodeError(f"$: expected an object, got {type(obj).__name__}")
    obj = dict(obj)
    if obj.get("type") == "frame":
        obj = _frame_fields(obj, tongue_names, artic_names)
        target: Any = wire.Frame
    elif "type" in obj:
        target = wire.DataMessage
    elif "op" in obj:
        target = wire.Request
    else:
        raise DecodeError("$: object has neither 'type' nor 'op'")
    try:
        return msgspec.convert(obj, target)
    except msgspec.ValidationError as e:
        raise DecodeError(wire._describe(str(e))) from e


def _frame_fields(obj: dict, tongue_names: Sequence[str], artic_names: Sequence[str]) -> dict:
    from .errors import DecodeError

    fap = obj.get("fap")
    if not isinstance(fap, list) or len(fap) != N_FAPS:
        raise DecodeError(f"$.fap: expected a list of {N_FAPS} ints or nulls")
    values = np.zeros(N_FAPS, dtype="<i4")
    driven = np.zeros(N_FAPS, dtype=bool)
    for i, x in enumerate(fap):
        if x is None:
            continue
        if i < 2:
            raise DecodeError(f"$.fap[{i}]: FAP {i + 1} travels in viseme/expression; must be null")
        if type(x) is not int or not -(2**31) <= x <= 2**31 - 1:
            raise DecodeError(f"$.fap[{i}]: expected an int32 or null, got {x!r}")
        values[i] = x
        driven[i] = True
    for key, bit, zeros in (("viseme", _VISEME_BIT, [0, 0, 0]),
                            ("expression", _EXPRESSION_BIT, [0, 0, 0, 0])):
        if obj.get(key) is None:
            obj[key] = zeros
        else:
            driven[bit] = True
    obj["fap"] = values.tobytes()
    obj["mask"] = wire.pack_mask(driven)
    for key, names in (("tongue", tongue_names), ("artic", artic_names)):
        if key not in obj:
            continue
        named = obj[key]
        if not isinstance(named, dict):
            raise DecodeError(f"$.{key}: expected an object {{name: value}}")
        if list(named) != list(names):
            raise DecodeError(f"$.{key}: names {list(named)} differ from the hello's {list(names)}")
        obj[key] = list(named.values())
    return obj


def dumps(obj: Any) -> str:
    """One line of JSON (no newline inside or at the end) for a ``to_json`` object.

    A wire message may be passed directly when it needs no names (anything but
    a frame with tongue/artic values). NaN and infinities are refused
    (``ValueError``): they are not JSON.
    """
    if isinstance(obj, msgspec.Struct):
        obj = to_json(obj)
    return json.dumps(obj, ensure_ascii=False, separators=(",", ":"), allow_nan=False)


def loads(line: str | bytes) -> dict:
    """Parse one JSON line back into a dict (``from_json`` makes it a message)."""
    from .errors import DecodeError

    try:
        obj = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise DecodeError(f"not a JSON line: {e}") from e
    if not isinstance(obj, dict):
        raise DecodeError(f"$: expected an object, got {type(obj).__name__}")
    return obj

