"""A checkpoint's random and learner state as a file that cannot run code: JSON plus arrays in one ``.npz``.

A state tree (the trainer's random states, a synthetic participant's memory) is written as one NumPy
``.npz`` archive: the member ``state.json`` holds the tree as JSON (UTF-8 bytes in a ``uint8`` array), and
every NumPy array in the tree is its own member, named in the JSON. It is read with
``numpy.load(allow_pickle=False)`` (an object array is refused, never unpickled) and decoded without
importing or calling anything the caller did not name:

- plain values (``None``, bool, int, float including NaN/inf, str) are JSON values;
- lists, tuples, sets, dicts (any hashable keys), bytes, NumPy scalars and arrays are tagged JSON
  objects (bytes and arrays as members of their own);
- a :class:`numpy.random.Generator` is its bit generator's name (one of :data:`BIT_GENERATORS`) and its
  ``state`` dict (JSON integers);
- an enum member, a pydantic model (``model_dump(mode="json")``, rebuilt with ``model_validate``) or any
  other object (its ``__getstate__`` dict, or ``__dict__`` and ``__slots__``; rebuilt with ``__new__``,
  no ``__init__``) only of a class in the ``classes`` the caller passes, named by ``module.qualname``.

Objects, containers and generators keep their identity: a second reference to one is written as a
reference, so a generator shared by several parts of a model comes back shared (as ``pickle`` would).
"""

from __future__ import annotations

import enum
import io
import json
import zipfile
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel

from coadapt_study.errors import RecordingError

#: The member holding the JSON tree.
STATE_MEMBER = "state.json"
#: The bit generators a state file may name (NumPy's own).
BIT_GENERATORS: dict[str, type] = {
    name: getattr(np.random, name) for name in ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
}
_TAG = "$"  # the key of a tagged JSON object; plain dicts are always tagged, so no clash


def class_name(cls: type) -> str:
    """``module.qualname``: how a state file names a class."""
    return f"{cls.__module__}.{cls.__qualname__}"


def class_table(classes: Iterable[type]) -> dict[str, type]:
    """The ``classes`` argument of :func:`encode_state`/:func:`decode_state`, keyed by :func:`class_name`."""
    return {class_name(c): c for c in classes}


class _Encoder:
    def __init__(self, classes: Mapping[str, type]) -> None:
        self.classes = classes
        self.memo: dict[int, int] = {}
        self.keep: list[Any] = []  # keeps encoded objects alive, so their ids stay unique
        self.arrays: dict[str, np.ndarray] = {}

    def _ref(self, obj: Any) -> dict[str, Any] | None:
        ref = self.memo.get(id(obj))
        return None if ref is None else {_TAG: "ref", "id": ref}

    def _new_id(self, obj: Any) -> int:
        n = len(self.memo)
        self.memo[id(obj)] = n
        self.keep.append(obj)
        return n

    def encode(self, obj: Any) -> Any:
        if obj is None or isinstance(obj, bool | str) or type(obj) in (int, float):
            return obj
        ref = self._ref(obj)
        if ref is not None:
            return ref
        if isinstance(obj, bytes):
            name = f"a{len(self.arrays)}"
            self.arrays[name] = np.frombuffer(obj, dtype=np.uint8)
            return {_TAG: "bytes", "member": name}
        if isinstance(obj, np.ndarray):
            if obj.dtype.hasobject:
                raise RecordingError(f"state: an object array ({obj.dtype}) cannot be saved")
            name = f"a{len(self.arrays)}"
            self.arrays[name] = obj
            return {_TAG: "array", "id": self._new_id(obj), "member": name}
        if isinstance(obj, np.generic):
            return {_TAG: "scalar", "dtype": obj.dtype.str, "value": obj.item()}
        if isinstance(obj, np.random.Generator):
            bits = type(obj.bit_generator).__name__
            if bits not in BIT_GENERATORS:
                raise RecordingError(f"state: bit generator {bits} is not one a state file may hold")
            n = self._new_id(obj)
            return {_TAG: "generator", "id": n, "bits": bits, "state": self.encode(obj.bit_generator.state)}
        if isinstance(obj, tuple):
            return {_TAG: "tuple", "items": [self.encode(v) for v in obj]}
        if isinstance(obj, frozenset):
            return {_TAG: "frozenset", "items": [self.encode(v) for v in obj]}
        if isinstance(obj, list | set | dict):
            n = self._new_id(obj)
            if isinstance(obj, dict):
                items = [[self.encode(k), self.encode(v)] for k, v in obj.items()]
                return {_TAG: "dict", "id": n, "items": items}
            return {_TAG: type(obj).__name__, "id": n, "items": [self.encode(v) for v in obj]}
        return self._object(obj)

    def _object(self, obj: Any) -> dict[str, Any]:
        cls = type(obj)
        name = class_name(cls)
        if self.classes.get(name) is not cls:
            raise RecordingError(f"state: an object of class {name} is not one this state may hold")
        if isinstance(obj, enum.Enum):
            return {_TAG: "enum", "class": name, "value": self.encode(obj.value)}
        n = self._new_id(obj)
        if isinstance(obj, BaseModel):
            return {_TAG: "model", "id": n, "class": name, "data": obj.model_dump(mode="json")}
        fields = _object_state(obj)
        return {_TAG: "object", "id": n, "class": name, "fields": [[k, self.encode(v)] for k, v in fields]}


def _object_state(obj: Any) -> list[tuple[str, Any]]:
    """An object's attributes: the dict its class's own ``__getstate__`` gives (e.g. a device saved
    closed), else its ``__dict__`` and every ``__slots__`` attribute that is set."""
    cls = type(obj)
    if getattr(cls, "__getstate__", object.__getstate__) is not object.__getstate__:
        state = obj.__getstate__()
        if isinstance(state, dict):
            return list(state.items())
    fields = list(vars(obj).items()) if hasattr(obj, "__dict__") else []
    for klass in cls.__mro__:
        for slot in klass.__dict__.get("__slots__", ()):
            if slot not in ("__dict__", "__weakref__") and hasattr(obj, slot):
                fields.append((slot, getattr(obj, slot)))
    return fields


class _Decoder:
    def __init__(self, classes: Mapping[str, type], arrays: Mapping[str, np.ndarray], where: str) -> None:
        self.classes = classes
        self.arrays = arrays
        self.where = where
        self.memo: dict[int, Any] = {}

    def fail(self, what: str) -> RecordingError:
        return RecordingError(f"{self.where}: {what}")

    def _cls(self, name: Any) -> type:
        cls = self.classes.get(name) if isinstance(name, str) else None
        if cls is None:
            raise self.fail(f"names class {name!r}, which this state may not hold")
        return cls

    def _keep(self, node: dict[str, Any], obj: Any) -> Any:
        n = node.get("id")
        if not isinstance(n, int) or n in self.memo:
            raise self.fail(f"object id {n!r} is missing or used twice")
        self.memo[n] = obj
        return obj

    def decode(self, node: Any) -> Any:
        if node is None or isinstance(node, bool | int | float | str):
            return node
        if not isinstance(node, dict) or not isinstance(node.get(_TAG), str):
            raise self.fail(f"holds an untagged {type(node).__name__}")
        tag = node[_TAG]
        method = getattr(self, f"_{tag}", None)
        if method is None:
            raise self.fail(f"holds an unknown tag {tag!r}")
        try:
            return method(node)
        except RecordingError:
            raise
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise self.fail(f"a {tag} entry is malformed ({type(exc).__name__}: {exc})") from None

    def _ref(self, node: dict[str, Any]) -> Any:
        if node["id"] not in self.memo:
            raise self.fail(f"refers to object {node['id']!r} before it is defined")
        return self.memo[node["id"]]

    def _array(self, node: dict[str, Any]) -> np.ndarray:
        member = node["member"]
        if member not in self.arrays:
            raise self.fail(f"names array {member!r}, which it does not hold")
        return self._keep(node, self.arrays[member])

    def _bytes(self, node: dict[str, Any]) -> bytes:
        member = self.arrays.get(node["member"])
        if member is None or member.dtype != np.uint8:
            raise self.fail(f"names bytes {node['member']!r}, which it does not hold")
        return member.tobytes()

    def _scalar(self, node: dict[str, Any]) -> Any:
        dtype = np.dtype(node["dtype"])
        if dtype.hasobject:
            raise self.fail("holds an object scalar")
        return dtype.type(node["value"])

    def _generator(self, node: dict[str, Any]) -> np.random.Generator:
        bits = BIT_GENERATORS.get(node["bits"])
        if bits is None:
            raise self.fail(f"names bit generator {node['bits']!r}")
        rng = self._keep(node, np.random.Generator(bits()))
        rng.bit_generator.state = self.decode(node["state"])
        return rng

    def _tuple(self, node: dict[str, Any]) -> tuple:
        return tuple(self.decode(v) for v in node["items"])

    def _frozenset(self, node: dict[str, Any]) -> frozenset:
        return frozenset(self.decode(v) for v in node["items"])

    def _list(self, node: dict[str, Any]) -> list:
        out = self._keep(node, [])
        out.extend(self.decode(v) for v in node["items"])
        return out

    def _set(self, node: dict[str, Any]) -> set:
        out = self._keep(node, set())
        out.update(self.decode(v) for v in node["items"])
        return out

    def _dict(self, node: dict[str, Any]) -> dict:
        out = self._keep(node, {})
        for key, value in node["items"]:
            out[self.decode(key)] = self.decode(value)
        return out

    def _enum(self, node: dict[str, Any]) -> enum.Enum:
        cls = self._cls(node["class"])
        if not issubclass(cls, enum.Enum):
            raise self.fail(f"class {node['class']} is not an enum")
        return cls(self.decode(node["value"]))

    def _model(self, node: dict[str, Any]) -> BaseModel:
        cls = self._cls(node["class"])
        if not issubclass(cls, BaseModel):
            raise self.fail(f"class {node['class']} is not a pydantic model")
        return self._keep(node, cls.model_validate(node["data"]))

    def _object(self, node: dict[str, Any]) -> Any:
        cls = self._cls(node["class"])
        if issubclass(cls, enum.Enum | BaseModel):
            raise self.fail(f"class {node['class']} is not a plain object")
        obj = self._keep(node, cls.__new__(cls))
        for key, value in node["fields"]:
            if not isinstance(key, str):
                raise self.fail(f"an attribute name of {node['class']} is not text")
            object.__setattr__(obj, key, self.decode(value))
        return obj


def encode_state(tree: Any, classes: Mapping[str, type] | None = None) -> bytes:
    """``tree`` as the bytes of a state file (see the module docstring); RecordingError naming what cannot
    be saved (an object of a class not in ``classes``, an object array)."""
    enc = _Encoder(classes or {})
    body = json.dumps(enc.encode(tree), separators=(",", ":")).encode()
    buf = io.BytesIO()
    np.savez(buf, **{STATE_MEMBER: np.frombuffer(body, dtype=np.uint8)}, **enc.arrays)
    return buf.getvalue()


def decode_state(data: bytes, where: str, classes: Mapping[str, type] | None = None) -> Any:
    """The tree of a state file's bytes; ``where`` (the file) names it in every RecordingError: not an
    ``.npz``, an object array in it, malformed JSON, or a class not in ``classes``."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise RecordingError(f"{where}: not a state file ({type(exc).__name__}: {exc})") from None
    body = arrays.pop(STATE_MEMBER, None)
    if body is None or body.dtype != np.uint8 or body.ndim != 1:
        raise RecordingError(f"{where}: not a state file (no {STATE_MEMBER} member)")
    try:
        tree = json.loads(body.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise RecordingError(f"{where}: {STATE_MEMBER} is not JSON ({exc})") from None
    return _Decoder(classes or {}, arrays, where).decode(tree)
