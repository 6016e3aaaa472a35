"""Binary wire encoding of every message, so bandwidth can be counted in bytes.

A message is encoded as a compact little-endian struct derived from its frozen
dataclass fields (the layout is documented in ``docs/message_encoding.md``)::

    tag:uint8 | flags (ceil(k/8) bytes, only if the type has k > 0 bool/optional fields)
              | one slot per remaining field, in declaration order

Field wire types follow the annotation (and, for integers, the field name):

==========================  =======================================  ==============
annotation                  wire form                                bytes
==========================  =======================================  ==============
``int`` robot id field      int8 (``-1`` = no robot)                 1
``int`` (counters, orders)  int32                                    4
``float``                   float32                                  4
``bool``                    one bit of the flags byte(s)             0
``Cell``                    2 x uint8 ``(x, y)``                     2
``Cell | None``             2 x uint8, ``(255, 255)`` = none         2
``tuple[X, ...]``/``list``  varint length + elements                 1 + n x |X|
``X | None`` (other X)      presence bit in the flags + X if present 0 or |X|
``str``                     varint length + UTF-8                    1 + n
anything else               varint length + msgpack                  1 + n
==========================  =======================================  ==============

Each message class declares its own wire format; this module only reads the
declarations: ``wire_tag`` (its tag, set on the class itself) and
``wire_robot_fields`` (the fields, or sequences, that hold robot ids; collected over
the class's bases, so every :class:`~mrtabench.allocators.AllocatorMessage` has
``sender``). Varints are unsigned LEB128 (one byte below 128).
The sender id stays in the payload (a broadcast radio frame needs it anyway); link and
MAC headers are not counted. Floats travel as float32, so :func:`decode` returns the
float32-rounded value; sizes do not depend on values except through list lengths.

Tags 1..127 belong to the package's own messages (the bus, the six allocators, the
pre-allocation frames); a plugin declares ``wire_tag`` in 128..254 or calls
:func:`register_message_type`. Any message type gets a layout for
:func:`encoded_size`; only a tagged one can be encoded. This module imports neither the
bus nor any allocator.
"""

from __future__ import annotations

import dataclasses
import struct
import sys
import types
import typing
from typing import Any, Callable

import msgpack

PLUGIN_TAGS = range(128, 255)
PACKAGE_TAGS = range(1, 128)
NO_CELL = 255

_TAGS: dict[type, int] = {}
_TYPES: dict[int, type] = {}
_LAYOUTS: dict[type, "_Layout"] = {}


class EncodingError(ValueError):
    """A value cannot be represented in its wire form, or bytes do not decode."""


# -- wire types ------------------------------------------------------------------------------
class _Wire:
    """One field's wire form: ``size`` (None if value dependent), ``put``, ``get``."""

    size: int | None = None
    flag = False  # carried (wholly or as presence) in the flags bytes

    def sizeof(self, value) -> int:
        return self.size

    def put(self, out: bytearray, value) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def get(self, data: bytes, pos: int):  # pragma: no cover - abstract
        raise NotImplementedError


class _Struct(_Wire):
    def __init__(self, fmt: str, lo=None, hi=None):
        self.fmt = struct.Struct("<" + fmt)
        self.size = self.fmt.size
        self.lo, self.hi = lo, hi

    def put(self, out, value):
        if self.lo is not None and not self.lo <= value <= self.hi:
            raise EncodingError(f"value {value!r} outside {self.lo}..{self.hi}")
        try:
            out += self.fmt.pack(value)
        except (struct.error, OverflowError) as exc:
            raise EncodingError(f"cannot pack {value!r} as {self.fmt.format}: {exc}") from None

    def get(self, data, pos):
        return self.fmt.unpack_from(data, pos)[0], pos + self.size


class _Bool(_Wire):
    size = 0
    flag = True


class _Cell(_Wire):
    size = 2

    def __init__(self, optional: bool):
        self.optional = optional

    def put(self, out, value):
        if value is None:
            if not self.optional:
                raise EncodingError("a cell field cannot be None")
            out += bytes((NO_CELL, NO_CELL))
            return
        x, y = value
        if not (0 <= x < NO_CELL and 0 <= y < NO_CELL):
            raise EncodingError(f"cell {value!r} outside 0..{NO_CELL - 1}")
        out += bytes((int(x), int(y)))

    def get(self, data, pos):
        x, y = data[pos], data[pos + 1]
        if x == NO_CELL and y == NO_CELL:
            if not self.optional:
                raise EncodingError("a cell field cannot be None")
            return None, pos + 2
        return (x, y), pos + 2


def varint_size(n: int) -> int:
    size = 1
    while n >= 0x80:
        n >>= 7
        size += 1
    return size


def _put_varint(out: bytearray, n: int) -> None:
    if n < 0:
        raise EncodingError(f"negative length {n}")
    while n >= 0x80:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)


def _get_varint(data, pos):
    n = shift = 0
    while True:
        if pos >= len(data):
            raise EncodingError("truncated varint")
        byte = data[pos]
        pos += 1
        n |= (byte & 0x7F) << shift
        if byte < 0x80:
            return n, pos
        shift += 7


class _Seq(_Wire):
    def __init__(self, item: _Wire, kind: type):
        self.item, self.kind = item, kind

    def sizeof(self, value):
        item = self.item
        if item.size is not None:
            return varint_size(len(value)) + item.size * len(value)
        return varint_size(len(value)) + sum(item.sizeof(v) for v in value)

    def put(self, out, value):
        _put_varint(out, len(value))
        for v in value:
            self.item.put(out, v)

    def get(self, data, pos):
        n, pos = _get_varint(data, pos)
        items = []
        for _ in range(n):
            v, pos = self.item.get(data, pos)
            items.append(v)
        return self.kind(items), pos


class _Tuple(_Wire):
    def __init__(self, items: list[_Wire]):
        self.items = items
        sizes = [w.size for w in items]
        self.size = None if None in sizes else sum(sizes)

    def sizeof(self, value):
        return sum(w.sizeof(v) for w, v in zip(self.items, value))

    def put(self, out, value):
        if len(value) != len(self.items):
            raise EncodingError(f"expected {len(self.items)} items, got {len(value)}")
        for w, v in zip(self.items, value):
            w.put(out, v)

    def get(self, data, pos):
        out = []
        for w in self.items:
            v, pos = w.get(data, pos)
            out.append(v)
        return tuple(out), pos


class _Optional(_Wire):
    flag = True

    def __init__(self, inner: _Wire):
        self.inner = inner

    def sizeof(self, value):
        return 0 if value is None else self.inner.sizeof(value)

    def put(self, out, value):
        if value is not None:
            self.inner.put(out, value)

    def get(self, data, pos):
        return self.inner.get(data, pos)


class _Bytes(_Wire):
    """Length-prefixed bytes: UTF-8 text or (fallback) msgpack of any plain value."""

    def __init__(self, text: bool):
        self.text = text

    def _raw(self, value) -> bytes:
        if self.text:
            return value.encode("utf-8")
        try:
            return msgpack.packb(value, use_bin_type=True)
        except (TypeError, ValueError) as exc:
            raise EncodingError(f"cannot msgpack {value!r}: {exc}") from None

    def sizeof(self, value):
        if self.text:
            n = len(value.encode("utf-8"))
        else:  # counting never fails: an unpackable value is sized by its repr
            n = len(msgpack.packb(value, use_bin_type=True, default=repr))
        return varint_size(n) + n

    def put(self, out, value):
        raw = self._raw(value)
        _put_varint(out, len(raw))
        out += raw

    def get(self, data, pos):
        n, pos = _get_varint(data, pos)
        raw = bytes(data[pos:pos + n])
        if len(raw) != n:
            raise EncodingError("truncated bytes field")
        value = raw.decode("utf-8") if self.text else msgpack.unpackb(raw, use_list=False)
        return value, pos + n


ROBOT_ID = _Struct("b", -128, 127)
INT32 = _Struct("i", -(2 ** 31), 2 ** 31 - 1)
FLOAT32 = _Struct("f")
BOOL = _Bool()
BYTE_BOOL = _Struct("?")
CELL = _Cell(optional=False)
OPT_CELL = _Cell(optional=True)


def robot_fields(cls: type) -> frozenset[str]:
    """The declared robot-id fields of a message class (``wire_robot_fields`` over its bases)."""
    out: set[str] = set()
    for klass in cls.__mro__:
        out.update(klass.__dict__.get("wire_robot_fields", ()))
    return frozenset(out)


def _is_cell(annotation) -> bool:
    return typing.get_origin(annotation) is tuple and typing.get_args(annotation) == (int, int)


def wire_for(annotation, name: str = "", robot_fields=()) -> _Wire:
    """The wire form of one field annotation (see the module table)."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if annotation is bool:
        return BOOL
    if annotation is int:
        return ROBOT_ID if name in robot_fields else INT32
    if annotation is float:
        return FLOAT32
    if annotation is str:
        return _Bytes(text=True)
    if _is_cell(annotation):
        return CELL
    if origin in (typing.Union, types.UnionType) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            if _is_cell(rest[0]):
                return OPT_CELL
            inner = wire_for(rest[0], name, robot_fields)
            if not inner.flag:
                return _Optional(inner)
    if origin in (tuple, list) and args:
        if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
            return _Seq(_item_wire(args[0], name, robot_fields), tuple)
        if origin is list and len(args) == 1:
            return _Seq(_item_wire(args[0], name, robot_fields), list)
        if origin is tuple and Ellipsis not in args:
            return _Tuple([_item_wire(a, name, robot_fields) for a in args])
    return _Bytes(text=False)


def _item_wire(annotation, name: str, robot_fields=()) -> _Wire:
    """Wire form inside a container: no flag bits there (a bool takes a byte)."""
    wire = wire_for(annotation, name, robot_fields)
    if wire.flag:
        return BYTE_BOOL if annotation is bool else _Bytes(text=False)
    return wire


# -- layouts --------------------------------------------------------------------------------
class _Layout:
    """Per-type layout: fixed byte count plus the fields whose size depends on the value."""

    __slots__ = ("cls", "names", "wires", "flag_fields", "slot_fields", "fixed", "variable", "opaque")

    def __init__(self, cls: type):
        self.cls = cls
        self.opaque = not (dataclasses.is_dataclass(cls) and "__dataclass_fields__" in cls.__dict__)
        if not self.opaque:
            try:
                hints = typing.get_type_hints(cls)
            except Exception:  # unresolvable annotations: still countable, as msgpack
                self.opaque = True
        if self.opaque:
            self.names, self.wires, self.flag_fields, self.slot_fields = [], {}, [], []
            self.fixed, self.variable = 1, (("", _opaque_size),)
            return
        fields = [f for f in dataclasses.fields(cls) if f.init]
        self.names = [f.name for f in fields]
        extra = robot_fields(cls)
        self.wires = {f.name: wire_for(hints[f.name], f.name, extra) for f in fields}
        self.flag_fields = [n for n in self.names if self.wires[n].flag]
        self.slot_fields = [n for n in self.names if not isinstance(self.wires[n], _Bool)]
        flag_bytes = (len(self.flag_fields) + 7) // 8
        self.fixed = 1 + flag_bytes + sum(self.wires[n].size for n in self.slot_fields
                                          if self.wires[n].size is not None
                                          and not isinstance(self.wires[n], _Optional))
        variable = [(n, self.wires[n].sizeof) for n in self.slot_fields
                    if self.wires[n].size is None or isinstance(self.wires[n], _Optional)]
        self.variable: tuple[tuple[str, Callable[[Any], int]], ...] | None = tuple(variable) or None

    def size(self, message) -> int:
        variable = self.variable
        if variable is None:
            return self.fixed
        if self.opaque:
            return self.fixed + _opaque_size(message)
        return self.fixed + sum(sizeof(getattr(message, name)) for name, sizeof in variable)


def _opaque_state(message) -> list:
    """Every attribute of a message that is not a dataclass of its own, in a stable order."""
    names: list[str] = []
    for klass in reversed(type(message).__mro__):
        for name in getattr(klass, "__slots__", ()):
            if name not in names and not name.startswith("__"):
                names.append(name)
    names += sorted(n for n in getattr(message, "__dict__", {}) if n not in names)
    return [[n, getattr(message, n)] for n in names if hasattr(message, n)]


def _opaque_size(message) -> int:
    raw = msgpack.packb(_opaque_state(message), use_bin_type=True, default=repr)
    return varint_size(len(raw)) + len(raw)


def layout(cls: type) -> _Layout:
    """The (cached) layout of a message class."""
    found = _LAYOUTS.get(cls)
    if found is None:
        found = _LAYOUTS[cls] = _Layout(cls)
    return found


def encoded_size(message) -> int:
    """Bytes of ``message`` on the wire; cached per type when its size is fixed."""
    found = _LAYOUTS.get(type(message))
    if found is None:
        found = layout(type(message))
    if found.variable is None:
        return found.fixed
    return found.size(message)


# -- tags -------------------------------------------------------------------------------------
def _declared_tag(cls: type) -> int | None:
    return cls.__dict__.get("wire_tag")


def register_message_type(cls: type, tag: int | None = None) -> type:
    """Give a message type its wire tag so it can be encoded and decoded.

    ``tag`` defaults to the class's own ``wire_tag`` declaration. Tags 1..127 are kept
    for the package's own message classes, plugins use 128..254.

    Raises:
        ValueError: no tag, a tag outside its range, or one already used by another type.
    """
    if tag is None:
        tag = _declared_tag(cls)
        if tag is None:
            raise ValueError(f"{cls.__qualname__} declares no wire_tag; pass a tag in 128..254")
    own = cls.__module__.startswith("mrtabench.") and tag == _declared_tag(cls)
    allowed = PACKAGE_TAGS if own else PLUGIN_TAGS
    if tag not in allowed:
        raise ValueError(f"{'package' if own else 'plugin'} message tags are {allowed.start}..{allowed.stop - 1}, "
                         f"got {tag} for {cls.__qualname__}")
    other = _TYPES.get(tag)
    if other is not None and other is not cls:
        raise ValueError(f"tag {tag} is already used by {other.__qualname__}")
    known = _TAGS.get(cls)
    if known is not None and known != tag:
        raise ValueError(f"{cls.__qualname__} already has tag {known}")
    layout(cls)
    _TAGS[cls] = tag
    _TYPES[tag] = cls
    return cls


def tag_of(cls: type) -> int:
    """Wire tag of a message class (its registered tag, else its own ``wire_tag``).

    Raises:
        EncodingError: the type declares no tag and was not registered.
    """
    tag = _TAGS.get(cls)
    if tag is None:
        if _declared_tag(cls) is None:
            raise EncodingError(f"message type {cls.__qualname__} has no wire tag; declare wire_tag or call "
                                f"register_message_type(cls, tag) with a tag in 128..254")
        register_message_type(cls)
        tag = _TAGS[cls]
    return tag


def type_of(tag: int) -> type:
    """Message class of a wire tag: a registered one, else a loaded class declaring it."""
    cls = _TYPES.get(tag)
    if cls is not None:
        return cls
    for module in list(sys.modules.values()):
        for value in list(getattr(module, "__dict__", {}).values()):
            if isinstance(value, type) and _declared_tag(value) == tag and value.__module__ == module.__name__:
                register_message_type(value)
                return value
    raise EncodingError(f"unknown message tag {tag} (is the module defining it imported?)")


# -- encode / decode ---------------------------------------------------------------------------
def encode(message) -> bytes:
    """The wire bytes of ``message`` (``len(encode(m)) == encoded_size(m)``).

    Raises:
        EncodingError: unregistered type or a value outside its wire range.
    """
    lay = layout(type(message))
    if lay.opaque:
        raise EncodingError(f"{type(message).__qualname__} is not a frozen dataclass of its own: "
                            f"only its size can be counted")
    out = bytearray((tag_of(type(message)),))
    flags = 0
    for bit, name in enumerate(lay.flag_fields):
        value = getattr(message, name)
        if (value is True) if isinstance(lay.wires[name], _Bool) else (value is not None):
            flags |= 1 << bit
    if lay.flag_fields:
        out += flags.to_bytes((len(lay.flag_fields) + 7) // 8, "little")
    for name in lay.slot_fields:
        lay.wires[name].put(out, getattr(message, name))
    return bytes(out)


def decode(data: bytes):
    """Rebuild a message from :func:`encode` output (floats come back float32-rounded).

    Raises:
        EncodingError: unknown tag, truncated or trailing bytes.
    """
    if not data:
        raise EncodingError("empty message")
    lay = layout(type_of(data[0]))
    pos = 1
    flag_bytes = (len(lay.flag_fields) + 7) // 8
    if len(data) < 1 + flag_bytes:
        raise EncodingError("truncated flags")
    flags = int.from_bytes(data[1:1 + flag_bytes], "little")
    pos += flag_bytes
    present = {name: bool(flags >> bit & 1) for bit, name in enumerate(lay.flag_fields)}
    values = {}
    try:
        for name in lay.names:
            wire = lay.wires[name]
            if isinstance(wire, _Bool):
                values[name] = present[name]
            elif isinstance(wire, _Optional) and not present[name]:
                values[name] = None
            else:
                values[name], pos = wire.get(data, pos)
    except (struct.error, IndexError) as exc:
        raise EncodingError(f"truncated {lay.cls.__qualname__}: {exc}") from None
    if pos != len(data):
        raise EncodingError(f"{len(data) - pos} trailing byte(s) after {lay.cls.__qualname__}")
    return lay.cls(**values)


__all__ = [
    "EncodingError", "PACKAGE_TAGS", "PLUGIN_TAGS", "decode", "encode", "encoded_size", "layout",
    "register_message_type", "robot_fields", "tag_of", "type_of", "varint_size", "wire_for",
]
