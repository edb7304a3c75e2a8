"""cosim's TOML files: :func:`read` (every way a file can be unreadable, as one :class:`InputError`
line) and a minimal writer for what ``tomllib`` reads from a scenario: ``tomllib.loads(dumps(d)) == d``.

Values: strings, booleans, integers, finite floats (``repr``, which round-trips exactly), lists of
those; tables (written as ``[a.b]`` sections); lists of tables (``[[actors]]``, ``[[actors.script]]``).
Dates and times are not part of any cosim file and are refused.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

from cosim.errors import InputError

BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def read(path: str | Path, what: str) -> dict:
    """The TOML table of the file at ``path`` (a ``what``: "scenario file", "sweep file"); raises
    :class:`InputError` naming the file when it is missing, unreadable, not UTF-8 or not TOML."""
    src = Path(path)
    try:
        if src.exists() and not src.is_dir() and not src.is_file():  # a FIFO or a device: reading could block
            raise InputError(f"{src}: not a regular file (a {what} is one)")
        return tomllib.loads(src.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{src}: no such {what}") from None
    except OSError as e:
        raise InputError(f"{src}: cannot read the {what} ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise InputError(f"{src}: not UTF-8 text ({e.reason})") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{src}: not valid TOML: {e}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise InputError(f"{src}: not valid TOML: arrays or inline tables nested too deep") from None


def dumps(table: dict) -> str:
    """The TOML text of ``table`` (keys in their order)."""
    lines: list[str] = []
    _section(lines, [], table, None)
    return "\n".join(lines).lstrip("\n") + "\n"


def _is_table_list(v: object) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(e, dict) for e in v)


def _section(lines: list[str], path: list[str], table: dict, header: str | None) -> None:
    if header is not None:
        lines.append("")
        lines.append(header)
    for k, v in table.items():
        if not isinstance(v, dict) and not _is_table_list(v):
            lines.append(f"{key(k)} = {value(v)}")
    for k, v in table.items():
        if isinstance(v, dict):
            sub = [*path, k]
            _section(lines, sub, v, f"[{'.'.join(map(key, sub))}]")
    for k, v in table.items():
        if _is_table_list(v):
            sub = [*path, k]
            for element in v:
                _section(lines, sub, element, f"[[{'.'.join(map(key, sub))}]]")


def key(k: str) -> str:
    return k if BARE_KEY.fullmatch(k) else string(k)


def string(s: str) -> str:
    """A TOML basic string: JSON's escapes are TOML's, but DEL must be escaped too."""
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return string(v)
    if isinstance(v, list):
        return "[" + ", ".join(value(e) for e in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{key(k)} = {value(e)}" for k, e in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML: {v!r}")
