"""Scenario files for fuzzing: shipped scenarios mutated field by field, and whole-file corruptions.

Used by the suite's property-based test (``tests/test_fuzz.py``, hypothesis drives ``rng``) and by the
outside campaign (``tests/fuzz/campaign.py``, a seeded ``random.Random``). Every function takes an
``rng`` with the ``random.Random`` interface, so both share one generator of cases.

A case is ``(label, data)``: ``data`` the bytes of a scenario file, ``label`` what was done to it.
"""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from pathlib import Path

from cosim import tomlfile

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
NETWORKS = ROOT / "networks"


class Raw(str):
    """A TOML literal written as it is (dates, times: types no scenario field has)."""


# --- a TOML writer (tomllib only reads) ------------------------------------------------------------


def _value(v: object) -> str:
    """cosim's TOML writer, plus :class:`Raw` literals (which no scenario field takes) anywhere in a value."""
    if isinstance(v, Raw):
        return str(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    return tomlfile.value(v)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _is_tables(v: object) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dumps(doc: dict, prefix: str = "") -> str:
    """TOML text of ``doc``: scalars first, then tables and arrays of tables (inline tables inside lists)."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in doc.items() if not isinstance(v, dict) and not _is_tables(v)]
    for k, v in doc.items():
        name = f"{prefix}{_key(k)}"
        if isinstance(v, dict):
            lines += ["", f"[{name}]", dumps(v, name + ".")]
        elif _is_tables(v):
            for item in v:
                lines += ["", f"[[{name}]]", dumps(item, name + ".")]
    return "\n".join(line for line in lines if line is not None)


# --- what a mutation may put in a field ------------------------------------------------------------

BAD_NUMBERS = [
    0, 0.0, -0.0, -1, -1.0, -1e9, 1e-300, 5e-324, 2.2250738585072014e-308, 1e-12, 0.0005, 0.999,
    1e308, 1.7976931348623157e308, math.nan, math.inf, -math.inf, 10**400, -(10**400), 2**63, 2**64,
    2**31, -(2**31), 1e18, 1e6, 3601, 100000, 7, 0.1, 60.5,
]  # fmt: skip
BAD_STRINGS = [
    "", " ", "a b", "a;b", "a,b", "a'b", 'a"b', "ego", "../x", "/tmp/x", "x" * 101, "n" * 300, "abc\n",
    "\x00", "\t", "é", "\U0001f6b2", ":internal", "E0 ", "-x", ".x", "nan",
]  # fmt: skip
OTHER_VALUES = [True, False, [], [1, 2], ["E0", 3], {}, {"a": 1}, Raw("1979-05-27T07:32:00Z"), Raw("07:32:00")]


def bad_value(rng) -> object:
    pool = rng.choice((BAD_NUMBERS, BAD_STRINGS, OTHER_VALUES))
    return copy.deepcopy(rng.choice(pool))


def edges(network: str) -> list[str]:
    """The non-internal edge ids of a shipped network (read from its .net.xml); ``["E0"]`` for a name an
    earlier mutation made up (no such network: the case tests the error for it anyway)."""
    path = NETWORKS / network / f"{network}.net.xml"
    if not network or not path.is_file():
        return ["E0"]
    text = path.read_text(encoding="utf-8")
    return [e for e in re.findall(r'<edge id="([^"]+)"', text) if not e.startswith(":")]


def shipped() -> list[Path]:
    return sorted(SCENARIOS.glob("*.toml"))


def load(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


# --- paths into a document -------------------------------------------------------------------------


def leaves(doc: object, path: tuple = ()) -> list[tuple]:
    """Every path to a scalar or a list of scalars (the fields a scenario sets)."""
    if isinstance(doc, dict):
        return [p for k, v in doc.items() for p in leaves(v, (*path, k))]
    if _is_tables(doc):
        return [p for i, v in enumerate(doc) for p in leaves(v, (*path, i))]
    return [path]


def tables(doc: object, path: tuple = ()) -> list[tuple]:
    """Every path to a table (the document itself included)."""
    out = []
    if isinstance(doc, dict):
        out.append(path)
        for k, v in doc.items():
            out += tables(v, (*path, k))
    elif _is_tables(doc):
        for i, v in enumerate(doc):
            out += tables(v, (*path, i))
    return out


def get(doc, path: tuple):
    for p in path:
        doc = doc[p]
    return doc


def put(doc, path: tuple, value) -> None:
    get(doc, path[:-1])[path[-1]] = value


def where(path: tuple) -> str:
    s = ""
    for p in path:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


# --- field mutations (the document stays TOML; most become invalid) --------------------------------


def m_replace(rng, doc, base):
    path = rng.choice(leaves(doc))
    put(doc, path, bad_value(rng))
    return f"replace {where(path)}"


def m_delete(rng, doc, base):
    path = rng.choice(leaves(doc) + [t for t in tables(doc) if t])
    del get(doc, path[:-1])[path[-1]]
    return f"delete {where(path)}"


def m_unknown(rng, doc, base):
    path = rng.choice(tables(doc))
    key = rng.choice(("zzz", "speed", "Speed_mps", "duration", "id ", ""))
    get(doc, path)[key] = rng.choice((1, "x", 1.5))
    return f"unknown key {key!r} at {where(path) or 'top'}"


def m_table_type(rng, doc, base):
    path = rng.choice([t for t in tables(doc) if t] or [("ego",)])
    put(doc, path, rng.choice((1, "x", [1, 2], [], [{}], True)))
    return f"table {where(path)} replaced"


def m_duplicate_id(rng, doc, base):
    actors = doc.setdefault("actors", [])
    if actors and rng.random() < 0.5:
        actors.append(copy.deepcopy(actors[0]))
        return "actor duplicated"
    if actors:
        doc.setdefault("obstacles", []).append(
            {"id": actors[0]["id"], "edge": doc["ego"]["route"][0], "lane": 0, "pos_m": 5.0, "radius_m": 0.5}
        )
        return "obstacle with an actor's id"
    doc["actors"] = [
        {"id": "ego", "route": doc["ego"]["route"], "lane": doc["ego"]["lane"], "depart_pos_m": 1.0, "speed_mps": 3.0}
    ]
    return "actor named ego"


def m_route(rng, doc, base):
    net = edges(doc.get("network", "urban_straight")) if isinstance(doc.get("network"), str) else ["E0"]
    holders = [("ego",)] + [("actors", i) for i in range(len(doc.get("actors", [])))]
    holder = get(doc, rng.choice(holders))
    route = list(holder.get("route", []))
    op = rng.randrange(6)
    if op == 0:
        route = []
    elif op == 1:
        route = route[::-1]
    elif op == 2:
        route = [rng.choice(net) for _ in range(rng.randint(1, 4))]
    elif op == 3:
        route = route + [rng.choice(net)]
    elif op == 4:
        route = [rng.choice(("nowhere", "", ":C_0", "E0;W0"))] + route
    else:
        holder["lane"] = rng.choice((-1, 0, 1, 2, 3, 4, 9, 2**40))
        return "lane of a route"
    holder["route"] = route
    return f"route {route}"


def m_script(rng, doc, base):
    actors = doc.get("actors")
    if not actors:
        return m_replace(rng, doc, base)
    a = rng.choice(actors)
    net = edges(doc["network"]) if isinstance(doc.get("network"), str) else ["E0"]
    triggers = {"at_s": rng.choice((0.0, 0.5, -1.0, 1e9, math.nan)),
                "ego_distance_m": rng.choice((5.0, 0.0, -1.0, math.inf)),
                "ego_time_to_conflict_s": rng.choice((1.0, 0.0, -2.0, 1e-300))}  # fmt: skip
    actions = {"speed_mode": rng.choice((0, 23, 31, 255, 256, -1)),
               "speed_mps": rng.choice((0.0, 5.0, -1.0, 51.0, 1e18)),
               "lane": rng.choice((0, 1, 2, 9, -1)),
               "lane_change_duration_s": rng.choice((0.0, 2.0, -1.0, 1e6)),
               "route": rng.choice(([], [rng.choice(net)], list(a.get("route", [])), ["nowhere"]))}  # fmt: skip
    step = {}
    for k in rng.sample(list(triggers), rng.choice((0, 1, 1, 1, 2))):
        step[k] = triggers[k]
    for k in rng.sample(list(actions), rng.randint(0, 3)):
        step[k] = actions[k]
    if rng.random() < 0.2:
        step["jump"] = 1
    a.setdefault("script", []).append(step)
    return f"script step {step}"


def m_nonfinite(rng, doc, base):
    nums = [p for p in leaves(doc) if isinstance(get(doc, p), int | float) and not isinstance(get(doc, p), bool)]
    path = rng.choice(nums or leaves(doc))
    put(doc, path, rng.choice((math.nan, math.inf, -math.inf, 10**400, 5e-324)))
    return f"non-finite {where(path)}"


FIELD_MUTATIONS = (m_replace, m_replace, m_nonfinite, m_delete, m_unknown, m_table_type, m_duplicate_id,
                   m_route, m_script)  # fmt: skip


# --- plausible perturbations (most stay valid and run) ----------------------------------------------

CHOICES = {
    "tracking": ("sliding", "cross_track", "lookahead", "goal"),
    "vclass": ("bicycle", "passenger"),
    "tyre": ("fiala", "linear"),
    "barrier_model": ("moving", "static"),
}
OPTIONAL_TABLES = {
    "robustness": {"actuation_delay_s": (0.0, 1.0), "position_noise_m": (0.0, 1.0), "velocity_noise_mps": (0.0, 1.0)},
    "sumo": {"lateral_resolution_m": (0.1, 1.0), "lanechange_duration_s": (0.0, 5.0)},
    "gains": {"cbf_a3": (0.5, 10.0), "cbf_a4": (0.5, 25.0), "barrier_margin_m": (0.0, 2.0),
              "sensing_range_m": (5.0, 100.0), "clf_a1": (0.5, 10.0), "clf_a2": (0.5, 10.0)},
    "limits": {"steer_max_rad": (0.1, 1.0), "friction_mu": (0.2, 1.2), "decel_max_mps2": (1.0, 10.0)},
    "vehicle": {"mass_kg": (800.0, 3000.0), "width_m": (1.0, 2.5)},
}  # fmt: skip


def perturb(rng, doc) -> str:
    """A small, usually legitimate change: a number scaled, a choice swapped, an optional field set."""
    if rng.random() < 0.4:
        table = rng.choice(list(OPTIONAL_TABLES))
        key = rng.choice(list(OPTIONAL_TABLES[table]))
        lo, hi = OPTIONAL_TABLES[table][key]
        value = round(rng.uniform(lo, hi), 3)
        if table == "sumo":  # SUMO takes one of the two
            doc["sumo"] = {}
        doc.setdefault(table, {})[key] = value
        return f"{table}.{key} = {value}"
    paths = [p for p in leaves(doc) if p[0] not in ("duration_s", "dt_s", "controllers", "network")]
    path = rng.choice(paths)
    v = get(doc, path)
    if isinstance(v, bool):
        put(doc, path, not v)
    elif isinstance(v, int):
        put(doc, path, max(0, v + rng.choice((-1, 1))))
    elif isinstance(v, float):
        put(doc, path, round(v * rng.uniform(0.5, 1.5) + rng.choice((0.0, 0.0, 0.5, -0.5)), 4))
    elif isinstance(v, str) and path[-1] in CHOICES:
        put(doc, path, rng.choice(CHOICES[path[-1]]))
    else:
        put(doc, path, v)
    return f"perturb {where(path)}"


def shorten(rng, doc) -> None:
    """A short run of one controller: 0.5-1 s at the scenario's tick."""
    if isinstance(doc.get("controllers"), list) and doc["controllers"]:
        doc["controllers"] = [rng.choice(doc["controllers"])]
    dt = doc.get("dt_s", 0.01) if isinstance(doc.get("dt_s"), float) else 0.01
    doc["duration_s"] = round(max(rng.uniform(0.5, 1.0), dt), 3)
    for a in doc.get("actors", []) if isinstance(doc.get("actors"), list) else []:
        if isinstance(a, dict) and isinstance(a.get("depart_s"), float | int):
            a["depart_s"] = min(a["depart_s"], doc["duration_s"])


# --- whole-file corruptions ------------------------------------------------------------------------


def c_truncate(rng, data: bytes):
    n = rng.randrange(len(data))
    return f"truncated at {n}", data[:n]


def c_flip(rng, data: bytes):
    b = bytearray(data)
    k = rng.randint(1, 8)
    for _ in range(k):
        b[rng.randrange(len(b))] = rng.randrange(256)
    return f"{k} bytes changed", bytes(b)


def c_insert(rng, data: bytes):
    n = rng.randrange(len(data))
    junk = rng.choice((b"\xff\xfe", b"\x00", b"\xc3", "é".encode("latin-1"), b"\r", b"[", b"]]", b"=", b'"', b"\\"))
    return f"inserted {junk!r} at {n}", data[:n] + junk + data[n:]


def c_random(rng, data: bytes):
    n = rng.choice((0, 1, 16, 4096))
    return f"{n} random bytes", bytes(rng.randrange(256) for _ in range(n))


def c_encoding(rng, data: bytes):
    text = data.decode("utf-8")
    kind = rng.randrange(4)
    if kind == 0:
        return "latin-1 description", ('description = "Stra\u00dfe \u00e9"\n' + text).encode("latin-1")
    if kind == 1:
        return "UTF-8 BOM", b"\xef\xbb\xbf" + data
    if kind == 2:
        return "UTF-16", text.encode("utf-16")
    return "CRLF", text.replace("\n", "\r\n").encode("utf-8")


def c_nesting(rng, data: bytes):
    n = rng.choice((50, 200, 1000, 20000))
    if rng.random() < 0.5:
        return f"array nested {n} deep", data + f"\n[gains]\nzz = {'[' * n}{']' * n}\n".encode()
    return f"inline table nested {n} deep", (f"deep = {'{a = ' * n}1{'}' * n}\n").encode() + data


def c_huge(rng, data: bytes):
    kind = rng.randrange(3)
    if kind == 0:
        return "8 MB of comments", data + b"# " + b"x" * (8 << 20) + b"\n"
    if kind == 1:
        return "4 MB description", b'description = "' + b"d" * (4 << 20) + b'"\n' + data.replace(b"description", b"#")
    return "50000 unknown keys", data + b"\n" + b"".join(b"k%d = 1\n" % i for i in range(50000))


CORRUPTIONS = (c_truncate, c_flip, c_insert, c_random, c_encoding, c_nesting, c_huge)


def case(rng, kind: str) -> tuple[str, bytes]:
    """One generated scenario file: ``kind`` is 'field' (a mutation), 'file' (a corruption) or 'run'
    (a plausible perturbation of a short run, sometimes with a mutation on top)."""
    base = rng.choice(shipped())
    doc = load(base)
    if kind == "file":
        label, data = rng.choice(CORRUPTIONS)(rng, base.read_bytes())
        return f"{base.stem}: {label}", data
    if kind == "run":
        shorten(rng, doc)
        labels = [perturb(rng, doc) for _ in range(rng.randint(1, 3))]
        if rng.random() < 0.15:
            labels.append(mutate(rng, doc, base))
        return f"{base.stem}: {'; '.join(labels)}", dumps(doc).encode("utf-8")
    labels = [mutate(rng, doc, base) for _ in range(rng.choice((1, 1, 1, 2, 3)))]
    return f"{base.stem}: {'; '.join(labels)}", dumps(doc).encode("utf-8")


def mutate(rng, doc, base) -> str:
    """One field mutation; one that no longer fits a document an earlier one broke is skipped."""
    op = rng.choice(FIELD_MUTATIONS)
    try:
        return op(rng, doc, base)
    except (KeyError, IndexError, TypeError, AttributeError, ValueError):
        return f"{op.__name__} skipped"
