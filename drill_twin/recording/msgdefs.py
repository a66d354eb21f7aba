"""Full ROS 2 message definitions (``ros2msg`` schema text) and type hashes, read from disk.

rosbag2 stores, for every topic type, the complete definition: the type's own ``.msg`` text
first, then each dependency once, depth first, in sorted order, each preceded by a line of
80 ``=`` and a line ``MSG: <type as written in the field>`` (rosbag2
``docs/message_definition_encoding.md``). The ``.msg`` files come from the installed
interface packages, ``<prefix>/share/<pkg>/msg/<Type>.msg``; the type hash (``RIHS01_...``)
from the ``.json`` type description next to it. Pure Python, no ROS import.
"""

from __future__ import annotations

import json
import os
import sys
from functools import lru_cache
from pathlib import Path

SEPARATOR = "=" * 80
PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})
STAMP_TYPES = frozenset({"std_msgs/Header", "std_msgs/msg/Header",
                         "builtin_interfaces/Time", "builtin_interfaces/msg/Time"})


class DefinitionNotFound(LookupError):
    """No ``.msg`` file for a type in any searched share folder."""


def split_type(type_name: str) -> tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (``pkg``, ``Type``)."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise DefinitionNotFound(f"not a message type name: {type_name!r} (want pkg/msg/Type)")


def canonical_type(type_name: str) -> str:
    pkg, name = split_type(type_name)
    return f"{pkg}/msg/{name}"


def share_dirs() -> list[Path]:
    """Where interface packages may be installed: AMENT_PREFIX_PATH, then this Python's prefix
    (the PyPI ROS wheels put ``share/`` into the venv)."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes += [sys.prefix, sys.base_prefix]
    out: list[Path] = []
    for p in prefixes:
        d = Path(p) / "share"
        if d.is_dir() and d not in out:
            out.append(d)
    return out


def _find(type_name: str, suffix: str) -> Path:
    pkg, name = split_type(type_name)
    for d in share_dirs():
        path = d / pkg / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    raise DefinitionNotFound(
        f"no {pkg}/msg/{name}{suffix} under {', '.join(map(str, share_dirs())) or '(none)'}; "
        "install the interface package or set AMENT_PREFIX_PATH")


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    """The ``.msg`` file of one type, verbatim (comments kept, as rosbag2 does)."""
    return _find(type_name, ".msg").read_text(encoding="utf-8")


def field_types(text: str, constants: bool = True) -> list[str]:
    """Type tokens of the fields (and constants, ``TYPE NAME=VALUE``) of a ``.msg`` text."""
    types = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split(None, 1)
        if not constants and len(words) > 1 and "=" in words[1].split()[0]:
            continue
        types.append(words[0].split("[", 1)[0].split("<=", 1)[0])
    return types


def dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types, qualified with ``package`` where written bare; sorted."""
    deps = set()
    for t in field_types(text):
        if t in PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


@lru_cache(maxsize=None)
def full_definition(type_name: str) -> str:
    """The complete ``ros2msg`` text of ``type_name`` with all its dependencies (rosbag2 form)."""
    seen: set[str] = set()

    def expand(name: str, depth: int) -> str:
        if depth > 50:
            raise DefinitionNotFound(f"definition of {type_name} nests too deep")
        text = msg_text(name)
        out = text
        for dep in dependencies(text, split_type(name)[0]):
            if canonical_type(dep) in seen:
                continue
            seen.add(canonical_type(dep))
            out += f"\n{SEPARATOR}\nMSG: {dep}\n" + expand(dep, depth + 1)
        return out

    return expand(type_name, 0)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The ``RIHS01_...`` type description hash, or "" if the ``.json`` file is missing."""
    try:
        doc = json.loads(_find(type_name, ".json").read_text(encoding="utf-8"))
    except (DefinitionNotFound, ValueError):
        return ""
    want = canonical_type(type_name)
    for entry in doc.get("type_hashes", []):
        if entry.get("type_name") == want:
            return str(entry.get("hash_string", ""))
    return ""


@lru_cache(maxsize=None)
def has_leading_stamp(type_name: str) -> bool:
    """True when the first field is a ``std_msgs/Header`` or a ``builtin_interfaces/Time``.

    Then the CDR payload holds ``int32 sec, uint32 nanosec`` right after the 4-byte
    encapsulation header (bytes 4..12): the message's own time, which we record as
    ``publish_time`` (JointState ``header.stamp``, Clock ``clock``).
    """
    try:
        fields = field_types(msg_text(type_name), constants=False)
    except DefinitionNotFound:
        return False
    if not fields:
        return False
    first = fields[0] if "/" in fields[0] else f"{split_type(type_name)[0]}/{fields[0]}"
    return first in STAMP_TYPES
