"""SUMO networks: build them with netconvert when their sources change, read them with sumolib.

A network lives in ``networks/<name>/``: plain-XML sources (``<name>.nod.xml``, ``<name>.edg.xml``, and
optionally ``<name>.con.xml``, ``<name>.typ.xml``, ``<name>.tll.xml``, ``<name>.netccfg``) and the built
``<name>.net.xml``. ``<name>.net.sha256`` holds the SHA-256 of the sources and netconvert options the net
was built from (first line), then one line per file; a mismatch means the net is stale, and the per-file
lines say which file changed. A rebuild whose net equals the old one but for netconvert's time stamp
keeps the old file byte for byte. A folder with only ``<name>.net.xml`` (say, edited in netedit) has it
as its source: it runs as it is, never rebuilt.
"""

from __future__ import annotations

import collections
import functools
import hashlib
import math
import os
import re
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
import sumolib

from cosim import lanes
from cosim.errors import InputError

SOURCE_SUFFIXES = (".nod.xml", ".edg.xml", ".con.xml", ".typ.xml", ".tll.xml", ".netccfg")
NETCONVERT_OPTIONS = (
    "--no-warnings",
    "--output.street-names", "true",
    # finer junction-lane shapes: the reference path through a turn follows them (default detail 5)
    "--junctions.internal-link-detail", "20",
)  # fmt: skip


def sumo_binary(name: str) -> str:
    """Path of a SUMO program (``netconvert``, ``sumo``, ``sumo-gui``) from the eclipse-sumo package."""
    import sumo  # the eclipse-sumo package; imported here so that sumolib users need not have it

    path = os.path.join(sumo.SUMO_HOME, "bin", name)
    return path if os.path.exists(path) else name


@dataclass(frozen=True)
class Network:
    name: str
    folder: Path

    @property
    def net_file(self) -> Path:
        return self.folder / f"{self.name}.net.xml"

    @property
    def hash_file(self) -> Path:
        return self.folder / f"{self.name}.net.sha256"

    def sources(self) -> list[Path]:
        return [p for suf in SOURCE_SUFFIXES if (p := self.folder / f"{self.name}{suf}").exists()]

    def source_hash(self, files: list[Path] | None = None) -> str:
        """SHA-256 of the source files (``files``: :meth:`sources`, when the caller has them) and of this
        module's netconvert options. Sources whose paths, inodes, time stamps and sizes are unchanged are
        not read again in this process (a sweep checks every variant)."""
        files = self.sources() if files is None else files
        stats = [p.stat() for p in files]
        key = tuple((str(p.absolute()), s.st_ino, s.st_mtime_ns, s.st_size) for p, s in zip(files, stats, strict=True))
        digest = _source_hash_of.get(key)
        if digest is None:
            h = hashlib.sha256(" ".join(NETCONVERT_OPTIONS).encode())
            for p in files:
                h.update(p.name.encode())
                h.update(p.read_bytes())
            digest = h.hexdigest()
            # a file changed within the file system's time-stamp granularity could change again unseen
            if all(time.time_ns() - st.st_mtime_ns > RACY_NS for st in stats):
                _source_hash_of[key] = digest
        return digest

    def file_hashes(self) -> dict[str, str]:
        """SHA-256 of each source file (by name) and of the netconvert options (``options``)."""
        out = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in self.sources()}
        out["options"] = hashlib.sha256(" ".join(NETCONVERT_OPTIONS).encode()).hexdigest()
        return out

    def _recorded(self) -> tuple[str, dict[str, str]]:
        """The combined hash and the per-file hashes of the last build (``.net.sha256``)."""
        lines = self.hash_file.read_text().split("\n")
        per_file = dict(reversed(ln.split(maxsplit=1)) for ln in lines[1:] if ln.strip())
        return lines[0].strip(), per_file

    def is_stale(self) -> bool:
        """True when the net is missing or was built from other sources than those on disk. A folder with
        only a ``.net.xml`` (edited in netedit, say) has it as its source: never stale."""
        files = self.sources()
        if not files:
            return not self.net_file.exists()
        if not self.net_file.exists() or not self.hash_file.exists():
            return True
        return self._recorded()[0] != self.source_hash(files)

    def changed_files(self) -> list[str]:
        """The sources (or ``options``) that differ from the last build, added or removed ones included."""
        if not self.hash_file.exists():
            return [p.name for p in self.sources()]
        recorded = self._recorded()[1]
        now = self.file_hashes()
        return sorted(n for n in set(recorded) | set(now) if recorded.get(n) != now.get(n))

    def build(self) -> None:
        """Run netconvert on the sources; the net and its hash are replaced only when it succeeds."""
        src = {p.name[len(self.name) :]: p for p in self.sources()}
        if ".nod.xml" not in src or ".edg.xml" not in src:
            raise InputError(f"{self.folder}: network sources need {self.name}.nod.xml and {self.name}.edg.xml")
        opt = {
            ".nod.xml": "--node-files",
            ".edg.xml": "--edge-files",
            ".con.xml": "--connection-files",
            ".typ.xml": "--type-files",
            ".tll.xml": "--tllogic-files",
        }
        tmp = self.net_file.with_suffix(".xml.part")
        cmd = [sumo_binary("netconvert")]
        for suf, p in src.items():
            if suf in opt:
                cmd += [opt[suf], str(p)]
        cmd += ["--output-file", str(tmp), *NETCONVERT_OPTIONS]
        if ".netccfg" in src:
            cmd += ["--configuration-file", str(src[".netccfg"])]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            tmp.unlink(missing_ok=True)
            lines = (proc.stderr + proc.stdout).strip().splitlines()
            errors = [ln for ln in lines if ln.startswith("Error")] or lines or [f"exit {proc.returncode}"]
            raise InputError(f"{self.folder}: netconvert failed: {errors[0]}")
        if self.net_file.exists() and _without_stamp(tmp.read_bytes()) == _without_stamp(self.net_file.read_bytes()):
            tmp.unlink()  # the same net: keep the old file byte for byte (only netconvert's header differs)
        else:
            os.replace(tmp, self.net_file)
        record = [self.source_hash(), *(f"{h}  {name}" for name, h in self.file_hashes().items())]
        self.hash_file.write_text("\n".join(record) + "\n")


def _without_stamp(xml: bytes) -> bytes:
    """A built net without netconvert's leading comment (the time it ran, the paths it read)."""
    return re.sub(rb"<!-- generated on .*?-->", b"", xml, count=1, flags=re.DOTALL)


def find_network(name: str, search: list[Path]) -> Network | None:
    """The network ``name`` in the first folder of ``search`` that has ``<name>/``."""
    for base in search:
        folder = base / name
        if folder.is_dir():
            return Network(name, folder)
    return None


def all_networks(base: Path) -> list[Network]:
    return [Network(p.name, p) for p in sorted(base.iterdir()) if p.is_dir() and not p.name.startswith(".")]


class NetworkData:
    """A parsed network and what cosim derives from it, built once per network and process.

    ``net``: the sumolib network with internal (junction) lanes; ``sha256``: the built net file's hash,
    the cache key; computed on first use: ``drivable`` (:func:`drivable_area` for passenger cars),
    ``lane_areas`` and ``junction_shapes`` (:mod:`cosim.lanes`). ``per_path``: what is derived from it
    along one reference path, keyed by the path's vertices (:func:`cosim.scene.path_areas` fills it), so
    that it goes with the network when the network leaves the cache.
    """

    def __init__(self, net: sumolib.net.Net, sha256: str):
        self.net = net
        self.sha256 = sha256
        self.per_path: collections.OrderedDict[bytes, object] = collections.OrderedDict()

    @functools.cached_property
    def drivable(self) -> shapely.Geometry:
        return drivable_area(self.net)

    @functools.cached_property
    def lane_areas(self) -> list[lanes.LaneArea]:
        return lanes.lane_areas(self.net)

    @functools.cached_property
    def junction_shapes(self) -> list[shapely.Geometry]:
        return lanes.junction_shapes(self.net)


_CACHE_SIZE = 16
_by_hash: collections.OrderedDict[str, NetworkData] = collections.OrderedDict()
_hash_of: dict[tuple[str, int, int, int], str] = {}  # (path, inode, mtime_ns, size) -> sha256: a file hashed once
_source_hash_of: dict[tuple[tuple[str, int, int, int], ...], str] = {}  # (path, inode, mtime_ns, size) of each source
RACY_NS = 2_000_000_000  # files (sources, nets) changed less than this long ago [ns] are hashed on every call
PARSES: collections.Counter[str] = collections.Counter()  # net sha256 -> times parsed in this process


def load_network(net_file: str | Path) -> NetworkData:
    """The parsed network of ``net_file``, from this process's cache when a net of the same hash was read.

    Scenes that share a network (and the variants of a batch or sweep in one worker) parse it once.
    """
    path = Path(net_file)
    st = path.stat()
    key = (str(path.resolve()), st.st_ino, st.st_mtime_ns, st.st_size)
    digest = _hash_of.get(key)
    if digest is None:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if time.time_ns() - st.st_mtime_ns > RACY_NS:  # as for the sources (Network.source_hash)
            _hash_of[key] = digest
    data = _by_hash.get(digest)
    if data is None:
        PARSES[digest] += 1
        try:
            net = sumolib.net.readNet(str(path), withInternal=True)
        except IndexError:  # sumolib's lookup of a lane by index (edge.getLane), where the net lacks it
            raise InputError(f"{path}: {_missing_lane(path)}") from None
        _check_shapes(net, path)
        data = NetworkData(net, digest)
        _by_hash[digest] = data
        if len(_by_hash) > _CACHE_SIZE:
            _by_hash.popitem(last=False)
    return data


def _missing_lane(path: Path) -> str:
    """What a net that sumolib failed to read with an IndexError lacks (a ``<lane>`` taken out by hand): an
    edge whose lanes are not indexed 0, 1, ... in order, else the first ``<connection>`` whose ``fromLane``
    or ``toLane`` is not a lane of its edge."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        return f"cannot read it ({e})"
    lanes_of = {e.get("id"): [ln.get("index") for ln in e.iter("lane")] for e in root.iter("edge")}
    for edge, indices in lanes_of.items():  # sumolib counts an edge's lanes: lane i is its i-th <lane>
        gap = next((str(i) for i, index in enumerate(indices) if index != str(i)), None)
        if gap is not None:
            return f"edge {edge}: no lane of index {gap} (its lanes: {', '.join(map(str, indices))}; a <lane> missing?)"
    for c in root.iter("connection"):
        for end in ("from", "to"):
            edge, index = c.get(end), c.get(f"{end}Lane")
            if edge in lanes_of and index not in lanes_of[edge]:
                return (
                    f"connection from {c.get('from')} to {c.get('to')}: {end}Lane {index}: edge {edge} has no lane "
                    f"of index {index} (a <lane> missing?)"
                )
    return "a lane index that its edge does not have (a <lane> missing?)"


def _check_shapes(net: sumolib.net.Net, path: Path) -> None:
    """Every lane's and junction's shape is finite numbers: sumolib reads ``nan`` and ``inf`` as floats,
    and the geometry built on them (footprints, lane areas) would be silently empty. Every junction with
    edges has a shape: netconvert writes one, and without it the junction's area is no road (lane use)."""
    shapes = [(f"lane {ln.getID()}", ln.getShape()) for e in net.getEdges(withInternal=True) for ln in e.getLanes()]
    shapes += [(f"junction {n.getID()}", n.getShape()) for n in net.getNodes()]
    for what, shape in shapes:
        if not all(math.isfinite(c) for point in shape for c in point):
            raise InputError(f"{path}: {what}: shape has a coordinate that is not a finite number")
    for n in net.getNodes():
        if len(n.getShape()) < 3 and (n.getIncoming() or n.getOutgoing()):
            raise InputError(
                f"{path}: junction {n.getID()}: shape: fewer than 3 points (netconvert writes its outline: build "
                "the net again)"
            )


def clear_cache() -> None:
    """Forget every parsed network (and the parse counts) of this process."""
    _by_hash.clear()
    _hash_of.clear()
    _source_hash_of.clear()
    PARSES.clear()


def lane_position(
    net: sumolib.net.Net, edge: str, lane: int, pos_m: float, lat_m: float = 0.0
) -> tuple[float, float, float]:
    """Network coordinates (x, y) [m] and lane heading [rad] at ``pos_m`` along a lane, ``lat_m`` to its left."""
    shape = net.getEdge(edge).getLane(lane).getShape()
    x, y = sumolib.geomhelper.positionAtShapeOffset(shape, pos_m)
    ang = lane_heading(shape, pos_m)
    return x - lat_m * math.sin(ang), y + lat_m * math.cos(ang), ang


def lane_heading(shape: list[tuple[float, float]], pos_m: float) -> float:
    """Heading [rad] of the shape segment at offset ``pos_m``."""
    s = 0.0
    for (x0, y0), (x1, y1) in zip(shape[:-1], shape[1:], strict=True):
        seg = math.hypot(x1 - x0, y1 - y0)
        if s + seg >= pos_m or (x1, y1) == shape[-1]:
            return math.atan2(y1 - y0, x1 - x0)
        s += seg
    raise ValueError("empty shape")


def route_polyline(net: sumolib.net.Net, edges: list[str], lane: int, vclass: str | None = None) -> np.ndarray:
    """Centre line (N, 2) [m] of a route: the lanes of ``edges`` and the junction lanes between them.

    The first edge uses lane index ``lane``; each next edge the lane a vehicle keeping its lane takes
    (:func:`continuations`: SUMO's choice), with the connection's internal lane(s) in between. With
    ``vclass``, through what is open to that class where that leads along the route (a car leaving the
    driveway of ``driveway`` turns into M2E_2, not into the bike lane M2E_1 next to it), else through any
    connection (a road user that changes lanes on the way).
    """
    try:
        conns = continuations(net, edges, lane, vclass)
    except ValueError:
        if vclass is None:
            raise
        conns = continuations(net, edges, lane)
    pts: list[tuple[float, float]] = list(net.getEdge(edges[0]).getLane(lane).getShape())
    for conn in conns:
        nxt = conn.getToLane().getEdge()
        via = conn.getViaLaneID()
        while via:  # a turn may pass several internal lanes (e.g. an internal junction for left turns)
            vl = net.getLane(via)
            pts.extend(vl.getShape())
            onward = [c for c in vl.getOutgoing() if c.getToLane().getEdge() is nxt]
            via = onward[0].getViaLaneID() if onward else ""
        pts.extend(conn.getToLane().getShape())
    return np.asarray(pts, dtype=float)


def continuations(
    net: sumolib.net.Net, edges: list[str], lane: int, vclass: str | None = None
) -> list[sumolib.net.connection.Connection]:
    """The connections a vehicle starting on lane index ``lane`` of ``edges[0]`` and keeping its lane takes
    along the route, one per edge after the first; ValueError where its lane leads nowhere on the route.

    SUMO's rule (``MSVehicle::updateBestLanes``): of the connections from its lane onto the next edge, the
    one to the lane from which it drives farthest along the rest of the route without changing lanes; of
    equals, the lowest lane index. With ``vclass``, only through connections, internal lanes and lanes
    open to it (SUMO's permissions)."""
    route = [net.getEdge(e) for e in edges]
    if not 0 <= lane < len(route[0].getLanes()):
        raise ValueError(f"edge {route[0].getID()} has no lane {lane}")
    open_to = _open_to(net, vclass) if vclass is not None else (lambda c: True)

    def onto(ln: sumolib.net.lane.Lane, nxt: sumolib.net.edge.Edge) -> list[sumolib.net.connection.Connection]:
        return [c for c in ln.getOutgoing() if c.getToLane().getEdge() is nxt]

    # reach[i][lane id]: how far [m] a vehicle drives from the start of that lane of route[i] to the route's end
    # without changing lanes (backwards over the route)
    reach: list[dict[str, float]] = [{} for _ in route]
    for i in range(len(route) - 1, -1, -1):
        for ln in route[i].getLanes():
            onward = [reach[i + 1][c.getToLane().getID()] for c in onto(ln, route[i + 1]) if open_to(c)] if (
                i + 1 < len(route)) else []  # fmt: skip
            reach[i][ln.getID()] = ln.getLength() + max(onward, default=0.0)
    cur, out = route[0].getLane(lane), []
    for i in range(1, len(route)):
        conns = onto(cur, route[i])
        if not conns:
            raise ValueError(f"lane {cur.getID()} has no connection to edge {route[i].getID()}")
        closed = [c.getToLane().getID() for c in conns if not open_to(c)]
        conns = sorted((c for c in conns if open_to(c)), key=lambda c: c.getToLane().getIndex())
        if not conns:
            raise ValueError(f"lane {cur.getID()} leads to edge {route[i].getID()} only through lanes or "
                             f"connections closed to it (to {', '.join(closed)})")  # fmt: skip
        best = conns[0]
        for c in conns[1:]:  # strictly farther only: of equals, the lowest index
            if reach[i][c.getToLane().getID()] > reach[i][best.getToLane().getID()]:
                best = c
        out.append(best)
        cur = best.getToLane()
    return out


def _open_to(net: sumolib.net.Net, vclass: str) -> Callable[[sumolib.net.connection.Connection], bool]:
    """Whether a connection lets ``vclass`` through: the connection itself, its internal lanes and the lane
    it leads to (SUMO's permissions; a vehicle keeping its lane stops where they end)."""

    def open_to(c: sumolib.net.connection.Connection) -> bool:
        if not (c.allows(vclass) and c.getToLane().allows(vclass)):
            return False
        via, nxt = c.getViaLaneID(), c.getToLane().getEdge()
        while via:  # a turn may pass several internal lanes
            vl = net.getLane(via)
            if not vl.allows(vclass):
                return False
            onward = [o for o in vl.getOutgoing() if o.getToLane().getEdge() is nxt]
            via = onward[0].getViaLaneID() if onward else ""
        return True

    return open_to


def route_lanes(
    net: sumolib.net.Net, edges: list[str], lane: int, vclass: str | None = None
) -> list[sumolib.net.lane.Lane]:
    """The lane on each edge of a route that a vehicle starting on lane index ``lane`` of the first edge and
    keeping its lane takes (:func:`continuations`); ValueError where its lane leads nowhere on the route
    (with ``vclass``: nowhere open to it)."""
    conns = continuations(net, edges, lane, vclass)  # checks the first lane too
    return [net.getEdge(edges[0]).getLane(lane), *(c.getToLane() for c in conns)]


def drivable_area(net: sumolib.net.Net, vclass: str = "passenger") -> shapely.Geometry:
    """Union of the lanes ``vclass`` may use (internal junction lanes included) and the junction areas.

    Sidewalks and bike lanes are not in it (unless they also allow ``vclass``); neither is the verge.
    """
    polys = []
    for edge in net.getEdges(withInternal=True):
        for lane in edge.getLanes():
            if lane.allows(vclass) and len(lane.getShape()) >= 2:
                polys.append(shapely.LineString(lane.getShape()).buffer(0.5 * lane.getWidth(), cap_style="flat"))
    for node in net.getNodes():
        shape = node.getShape()
        if len(shape) >= 3 and any(e.allows(vclass) for e in node.getIncoming()):
            polys.append(shapely.Polygon(shape).buffer(0))
    return lanes.close_slivers(shapely.union_all(polys))
