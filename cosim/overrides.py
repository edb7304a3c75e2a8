"""Dotted paths into a scenario's TOML: ``--set PATH=VALUE`` and the axes of a sweep.

A path names one value of the raw scenario table (what ``tomllib`` read), before it is validated:

- ``ego.speed_mps``, ``gains.cbf_a3``, ``vehicle.tyre``, ``duration_s``: tables and keys by name;
- ``actors.bike.speed_mps``, ``obstacles.barrel.radius_m``: elements of ``[[actors]]`` and
  ``[[obstacles]]`` by their ``id``;
- ``actors.bike.script.1.ego_time_to_conflict_s``: steps of ``[[actors.script]]`` by index, from 0.

A table on the way that the file does not have is created (``gains.cbf_a3`` in a file without
``[gains]``, ``actors.bike.meet.impact_point``); whether the key itself exists in the schema is the
loader's check (an unknown key is the loader's one-line error naming the field). The result is validated
by the normal loader (:func:`cosim.scenario.from_raw`), so a bad value is the same error a file gives.
"""

from __future__ import annotations

import copy
import tomllib

from cosim.errors import InputError

BY_ID = {"actors": "actor", "obstacles": "obstacle"}  # arrays of tables addressed by their `id`
BY_INDEX = {"script": "script step"}  # arrays of tables addressed by index
EXAMPLE_KEY = {"actors": "speed_mps", "obstacles": "radius_m", "script": "at_s"}  # one key of each, for messages

Override = tuple[str, object]  # (dotted path, value)


class PathError(ValueError):
    """A dotted path that does not lead to a value of the scenario; the message says where it stops."""


def parse_value(text: str) -> object:
    """A ``--set`` value: a TOML value (``3``, ``2.5``, ``true``, ``"x"``, ``[1, 2]``, ``{ a = 1 }``), or
    else the text as a string (``vehicle.tyre=linear``)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError):
        return text


def parse_assignment(text: str) -> Override:
    """``PATH=VALUE`` as given to ``--set``; raises :class:`InputError` naming it."""
    path, sep, value = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise InputError(f"--set {text}: expected PATH=VALUE, e.g. ego.speed_mps=12")
    if "\n" in text or "\r" in text:  # TOML would read the first line and drop the rest, silently
        raise InputError(f"--set {text!r}: one PATH=VALUE a --set, without a line break")
    try:
        check_path(path)
    except PathError as e:
        raise InputError(f"--set {text}: {e}") from None
    return path, parse_value(value.strip())


MAX_PATH_PARTS = 16  # deeper than any scenario table (actors.bike.script.1.at_s has 5)


def check_path(path: str) -> list[str]:
    """The parts of a dotted path; raises :class:`PathError` for an empty part or a path deeper than
    :data:`MAX_PATH_PARTS` (it could address nothing, and the copy it builds would recurse that deep)."""
    parts = path.split(".")
    if any(not p for p in parts):
        raise PathError(f"{path!r} is not a dotted path (an empty part)")
    if len(parts) > MAX_PATH_PARTS:
        raise PathError(f"a path of {len(parts)} parts addresses nothing (at most {MAX_PATH_PARTS})")
    return parts


def apply(raw: dict, overrides: list[Override] | tuple[Override, ...]) -> dict:
    """A deep copy of ``raw`` with every override set, in order; raises :class:`PathError`."""
    out = copy.deepcopy(raw)
    for path, value in overrides:
        set_value(out, path, value)
    return out


def set_value(raw: dict, path: str, value: object) -> None:
    """Set ``path`` in ``raw`` (in place), creating the tables on the way that are missing."""
    parts = check_path(path)
    node: object = raw
    where: list[str] = []
    for part in parts[:-1]:
        node = _child(node, part, where)
        where.append(part)
    last = parts[-1]
    kind = where[-1] if where else ""
    if isinstance(node, list) and (kind in BY_ID or kind in BY_INDEX):  # the path names an element itself
        element = _child(node, last, where)  # one the file has (else its own message)
        what = BY_ID.get(kind) or BY_INDEX[kind]
        key = _example_key(element, kind)
        raise PathError(f"{path} is a whole {what}: set one of its keys, e.g. {path}.{key}")
    if not isinstance(node, dict):
        raise PathError(f"{'.'.join(where)} is not a table")
    if last in BY_ID or last in BY_INDEX:
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise PathError(f"{path}: expected a list of tables")
    node[last] = copy.deepcopy(value)


def _example_key(element: object, kind: str) -> str:
    """A key to suggest for a whole actor, obstacle or script step: :data:`EXAMPLE_KEY`'s where the element
    has it or is not a table; else the first it has that holds a value (a step's trigger may be another
    than ``at_s``, and setting a second one is an error)."""
    key = EXAMPLE_KEY[kind]
    if not isinstance(element, dict) or key in element:
        return key
    own = [k for k, v in element.items() if k != "id" and not isinstance(v, (dict, list))]
    return own[0] if own else key


def _child(node: object, part: str, where: list[str]) -> object:
    """The value ``part`` names inside ``node`` (a table, or an array of tables by id or index)."""
    here = ".".join(where) or "the scenario"
    if isinstance(node, list):  # an array of tables: by id (actors, obstacles) or by index (script)
        kind = where[-1] if where else ""
        if kind in BY_ID:
            for element in node:
                if isinstance(element, dict) and element.get("id") == part:
                    return element
            ids = [str(e.get("id")) for e in node if isinstance(e, dict)]
            known = f"; the file has {', '.join(map(repr, ids))}" if ids else ""
            raise PathError(f"no {BY_ID[kind]} {part!r}{known}")
        if kind in BY_INDEX:
            if not node:
                raise PathError(f"{here} has no script steps, got step {part!r}")
            if not part.isdigit() or part != str(int(part)):  # one spelling a step: "00" is not "0"
                raise PathError(f"{here}: expected a step index 0..{len(node) - 1}, got {part!r}")
            k = int(part)
            if not 0 <= k < len(node):
                raise PathError(f"{here} has steps 0..{len(node) - 1}, got {k}")
            return node[k]
        raise PathError(f"{here} is a list, not a table")
    if not isinstance(node, dict):
        raise PathError(f"{here} is not a table")
    if part not in node:
        if part in BY_ID:
            raise PathError(f"the scenario has no [[{part}]]")
        if part in BY_INDEX:
            raise PathError(f"{here} has no script")
        node[part] = {}  # a table the file leaves out (its defaults apply); the loader checks the key
    return node[part]
