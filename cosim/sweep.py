"""Sweeps: families of variants of one scenario, run on the engine, with rate tables.

A sweep file (TOML, README "Sweeps")::

    description = "..."                            # optional
    base = "../ncap_cbna.toml"                     # the scenario, relative to this file
    controllers = ["hoclf", "hoclf-hocbf"]         # optional (default: the base's)
    heatmap = ["ego.speed_mps", "actors.bike.speed_mps"]   # optional: the two axes of the heatmaps
    time_budget_s = 60.0                           # optional: wall time of one run [s]
    [grid]                                         # dotted paths (cosim.overrides): a list or a range
    "ego.speed_mps" = { start = 2.0, stop = 16.0, step = 2.0 }   # stop included when on the grid
    "actors.bike.speed_mps" = [4.0, 5.0]
    [random]                                       # optional: n draws on top of every grid point
    n = 10
    seed = 1
    "actors.bike.script.0.ego_time_to_conflict_s" = { uniform = [3.0, 4.0] }
    "gains.cbf_a3" = { normal = [3.0, 0.3] }
    "vehicle.tyre" = { choice = ["fiala", "linear"] }

Variants: every grid point (the product of the axes in file order, the last axis fastest) times ``n``
draws, numbered ``v0000``, ``v0001``, ... in that order; draw ``j`` of grid point ``g`` comes from a
generator seeded with ``(seed, g, j)``, so a variant's values do not depend on how many there are.
Each variant is a complete scenario file ``variants/<id>.toml`` (the base with its values set), named
``<base name>.<id>``; its runs (x controllers) are keyed by id, controller and the SHA-256 of that file,
so a rerun into the same folder runs only what is missing or changed.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import hashlib
import itertools
import json
import math
import re
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim import batch, engine, report, scenario, scene, tables, tomlfile
from cosim.config import CONTROLLERS
from cosim.errors import InputError
from cosim.overrides import Override, PathError, set_value

KEYS = ("description", "base", "controllers", "grid", "random", "heatmap", "time_budget_s")
DRAWS = ("uniform", "normal", "choice")
MAX_VARIANTS = 100_000
RANDOM_DECIMALS = 6  # drawn numbers are rounded to this many decimals (readable files and columns)
VARIANT_FILE = re.compile(r"v[0-9]+\.toml")  # variants/<id>.toml, the id of :func:`variants`
WRITE_EVERY_S = 1.0  # runs.csv is rewritten (atomically) at most this often while the sweep runs
FINAL_STATUSES = ("ok", "error")  # the rows a rerun keeps; the rest (interrupted, worker died, timeout) run again


@dataclass(frozen=True)
class Draw:
    kind: str  # uniform | normal | choice
    args: tuple  # (low, high) | (mean, sd) | the choices


@dataclass(frozen=True)
class Spec:
    path: Path  # the sweep file
    base: Path  # the base scenario file
    description: str
    controllers: tuple[str, ...]  # empty: the base's
    grid: tuple[tuple[str, tuple], ...]  # (dotted path, values)
    n_random: int
    seed: int
    random: tuple[tuple[str, Draw], ...]
    heatmap: tuple[str, str] | None
    time_budget_s: float | None

    @property
    def axes(self) -> list[str]:
        return [p for p, _ in self.grid] + [p for p, _ in self.random]


@dataclass(frozen=True)
class Variant:
    id: str
    values: tuple[Override, ...]  # (dotted path, value) in axis order
    grid_index: int


@dataclass
class Plan:
    spec: Spec
    out: Path
    variants: list[Variant]
    files: dict[str, Path]  # variant id -> its scenario file
    sha: dict[str, str]  # variant id -> SHA-256 of its file (12 hex digits)
    controllers: dict[str, tuple[str, ...]]  # variant id -> its controllers
    base_name: str = ""
    texts: dict[str, str] = field(default_factory=dict)  # variant id -> its file's text
    networks: Path | None = None  # the base scenario's networks folder: where the variants' network is
    keep_runs: bool = False  # full run folders in runs/ (else only the summary rows)

    @functools.cached_property
    def values(self) -> dict[str, dict[str, object]]:
        """Variant id -> {swept path: value}."""
        return {v.id: dict(v.values) for v in self.variants}


# --- the sweep file --------------------------------------------------------------------------------


def is_sweep_file(path: Path) -> bool:
    """A TOML file with ``base`` and no ``network``: a sweep, not a scenario."""
    try:
        raw = tomlfile.read(path, "file")
    except InputError:
        return False
    return "base" in raw and "network" not in raw


def _number(src: Path, where: str, v: object) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InputError(f"{src}: {where}: expected a number, got {v!r}")
    try:
        x = float(v)
    except OverflowError:
        raise InputError(f"{src}: {where}: expected a finite number, got an integer too large for a float") from None
    if not math.isfinite(x):
        raise InputError(f"{src}: {where}: expected a finite number, got {v!r}")
    return x


def _range(src: Path, where: str, table: dict) -> tuple:
    """``{ start, stop, step }``: start, start + step, ... up to stop (included when on the grid)."""
    for k in table:
        if k not in ("start", "stop", "step"):
            raise InputError(f"{src}: {where}.{k}: unknown key (expected start, stop, step)")
    for k in ("start", "stop", "step"):
        if k not in table:
            raise InputError(f"{src}: {where}.{k}: missing required key")
    start, stop, step = (_number(src, f"{where}.{k}", table[k]) for k in ("start", "stop", "step"))
    if step <= 0 or stop < start:
        raise InputError(f"{src}: {where}: expected step > 0 and stop >= start, got {start}, {stop}, {step}")
    steps = (stop - start) / step  # inf when the span overflows or the step is tiny
    if not steps < MAX_VARIANTS:
        raise InputError(f"{src}: {where}: more than {MAX_VARIANTS} values (start {start}, stop {stop}, step {step})")
    n = int(math.floor(steps + 1e-9)) + 1
    ints = all(isinstance(table[k], int) for k in ("start", "stop", "step"))
    return tuple(int(start + i * step) if ints else round(start + i * step, 10) for i in range(n))


def _writable(src: Path, where: str, value: object) -> object:
    """An axis value that a variant file can hold (TOML's dates and times are not scenario values)."""
    try:
        tomlfile.value(value)
    except (TypeError, ValueError) as e:
        raise InputError(f"{src}: {where}: not a scenario value: {e}") from None
    return value


def _draw(src: Path, where: str, table: object) -> Draw:
    if not isinstance(table, dict) or len(table) != 1 or next(iter(table)) not in DRAWS:
        raise InputError(f"{src}: {where}: expected one of {{ uniform = [a, b] }}, {{ normal = [mean, sd] }}, "
                         f"{{ choice = [...] }}, got {table!r}")  # fmt: skip
    kind, args = next(iter(table.items()))
    if not isinstance(args, list) or not args:
        raise InputError(f"{src}: {where}.{kind}: expected a non-empty list, got {args!r}")
    if kind == "choice":
        return Draw(kind, tuple(_writable(src, f"{where}.choice[{i}]", x) for i, x in enumerate(args)))
    if len(args) != 2:
        raise InputError(f"{src}: {where}.{kind}: expected two numbers, got {args!r}")
    a, b = (_number(src, f"{where}.{kind}[{i}]", x) for i, x in enumerate(args))
    if kind == "uniform" and b < a:
        raise InputError(f"{src}: {where}.uniform: expected a <= b, got {args!r}")
    if kind == "uniform" and not math.isfinite(b - a):  # numpy draws from a finite width only
        raise InputError(f"{src}: {where}.uniform: the width b - a overflows, got {args!r}")
    if kind == "normal" and b < 0:
        raise InputError(f"{src}: {where}.normal: expected sd >= 0, got {b}")
    return Draw(kind, (a, b))


def load_spec(path: str | Path) -> Spec:
    """Read and check a sweep file; raises :class:`InputError` naming the file and the field."""
    src = Path(path)
    raw = tomlfile.read(src, "sweep file")
    if "network" in raw and "base" not in raw:
        raise InputError(f"{src}: a scenario file (it has a network), not a sweep file: cosim run runs it")
    for k in raw:
        if k not in KEYS:
            raise InputError(f"{src}: {k}: unknown key (expected one of: {', '.join(KEYS)})")
    base = _base(src, raw)
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"{src}: description: expected a string, got {description!r}")
    controllers = _controllers(src, raw)
    grid = _grid(src, raw)
    n, seed, draws = _random(src, raw, grid)
    _check_axes(src, grid, draws, controllers)
    heat = _heatmap(src, raw, [p for p, _ in grid] + [p for p, _ in draws])
    budget = raw.get("time_budget_s")
    if budget is not None and not _number(src, "time_budget_s", budget) > 0:
        raise InputError(f"{src}: time_budget_s: expected a positive number of seconds, got {budget}")
    total = math.prod(len(v) for _, v in grid) * n
    if total > MAX_VARIANTS:
        raise InputError(f"{src}: grid: {total} variants, more than {MAX_VARIANTS}")
    return Spec(
        src, base, description, controllers, grid, n, seed, draws, heat,
        float(budget) if budget is not None else None,
    )  # fmt: skip


SET_PER_VARIANT = ("name", "description")  # what the sweep writes into every variant file itself


def _check_axes(
    src: Path, grid: tuple[tuple[str, tuple], ...], draws: tuple[tuple[str, Draw], ...], controllers: tuple[str, ...]
) -> None:
    """No axis the sweep itself sets in every variant (its name and description; ``controllers`` where the
    sweep file lists them), and no two axes of which one lies inside the other (``ego`` and
    ``ego.speed_mps``: one would replace the other, and runs.csv would show a value the run did not use)."""
    axes = [("grid", p) for p, _ in grid] + [("random", p) for p, _ in draws]
    for section, p in axes:
        if any(_overlap(p, q) for q in SET_PER_VARIANT):
            raise InputError(f"{src}: {section}.{p}: the sweep names and describes each variant itself: not an axis")
        if controllers and _overlap(p, "controllers"):
            raise InputError(
                f"{src}: {section}.{p}: the sweep file's controllers replace it in every variant (drop one of them)"
            )
    for i, (section, p) in enumerate(axes):
        for other_section, q in axes[i + 1 :]:
            if _overlap(p, q):
                raise InputError(f"{src}: {other_section}.{q}: lies in {section}.{p} (or holds it): one axis would "
                                 "replace the other's value")  # fmt: skip


def _base(src: Path, raw: dict) -> Path:
    """``base``: the scenario file, relative to the sweep file, resolved."""
    if not isinstance(raw.get("base"), str):
        raise InputError(f"{src}: base: {'missing required key' if 'base' not in raw else 'expected a file name'}")
    try:
        base = (src.parent / raw["base"]).resolve()
        found = base.is_file()
    except (OSError, ValueError) as e:  # a name too long, a NUL byte
        raise InputError(f"{src}: base: not a usable file name ({e})") from None
    if not found:
        raise InputError(f"{src}: base: no scenario file {raw['base']!r} (looked for {base})")
    return base


def _controllers(src: Path, raw: dict) -> tuple[str, ...]:
    """``controllers``: known controller names; absent: () (the base scenario's controllers)."""
    controllers = raw.get("controllers", [])
    if not isinstance(controllers, list) or not all(isinstance(c, str) for c in controllers):
        raise InputError(f"{src}: controllers: expected a list of controller names, got {controllers!r}")
    for i, c in enumerate(controllers):
        if c not in CONTROLLERS:
            raise InputError(
                f"{src}: controllers[{i}]: unknown controller {c!r}, expected one of {', '.join(CONTROLLERS)}"
            )
    if "controllers" in raw and not controllers:
        raise InputError(f"{src}: controllers: expected at least one of {', '.join(CONTROLLERS)}")
    return tuple(controllers)


def _grid(src: Path, raw: dict) -> tuple[tuple[str, tuple], ...]:
    """``[grid]``: (dotted path, its values) per axis, in the file's order."""
    grid_raw = raw.get("grid", {})
    if not isinstance(grid_raw, dict):
        raise InputError(f"{src}: grid: expected a table of dotted paths")
    grid = []
    for p, v in grid_raw.items():
        where = f"grid.{p}"
        if isinstance(v, dict):
            values = _range(src, where, v)
        elif isinstance(v, list) and v:
            values = tuple(_writable(src, f"{where}[{i}]", x) for i, x in enumerate(v))
        else:
            raise InputError(f"{src}: {where}: expected a non-empty list or {{ start, stop, step }}, got {v!r}")
        grid.append((p, values))
    return tuple(grid)


def _random(src: Path, raw: dict, grid: tuple[tuple[str, tuple], ...]) -> tuple[int, int, tuple[tuple[str, Draw], ...]]:
    """``[random]``: (n, seed, (dotted path, its draw) per axis), none of them an axis of ``grid``;
    absent: one variant, no draws."""
    rnd_raw = raw.get("random", {})
    if not isinstance(rnd_raw, dict):
        raise InputError(f"{src}: random: expected a table")
    if not rnd_raw:
        return 1, 0, ()
    n = rnd_raw.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_VARIANTS:
        raise InputError(f"{src}: random.n: expected a whole number 1..{MAX_VARIANTS}, got {n!r}")
    seed = rnd_raw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise InputError(f"{src}: random.seed: expected a whole number >= 0, got {seed!r}")
    gridded = {p for p, _ in grid}
    draws = []
    for p, v in rnd_raw.items():
        if p in ("n", "seed"):
            continue
        if p in gridded:
            raise InputError(f"{src}: random.{p}: also an axis of [grid]")
        draws.append((p, _draw(src, f"random.{p}", v)))
    return n, seed, tuple(draws)


def _heatmap(src: Path, raw: dict, axes: list[str]) -> tuple[str, str] | None:
    """``heatmap``: two of the sweep's ``axes`` (dotted paths), or None."""
    heat = raw.get("heatmap")
    if heat is None:
        return None
    if not isinstance(heat, list) or len(heat) != 2 or not all(isinstance(h, str) for h in heat):
        raise InputError(f"{src}: heatmap: expected two dotted paths, got {heat!r}")
    for i, h in enumerate(heat):
        if h not in axes:
            raise InputError(f"{src}: heatmap[{i}]: {h!r} is not an axis of [grid] or [random]")
    if heat[0] == heat[1]:
        raise InputError(f"{src}: heatmap[1]: {heat[1]!r} is also heatmap[0] (a heatmap has two axes)")
    return tuple(heat)  # type: ignore[return-value]


# --- variants --------------------------------------------------------------------------------------


def _drawn(d: Draw, rng: np.random.Generator) -> object:
    if d.kind == "uniform":
        return round(float(rng.uniform(*d.args)), RANDOM_DECIMALS)
    if d.kind == "normal":
        return round(float(rng.normal(*d.args)), RANDOM_DECIMALS)
    return d.args[int(rng.integers(len(d.args)))]


def variants(spec: Spec) -> list[Variant]:
    """Every variant of the sweep in its stable order (see the module docstring)."""
    points = list(itertools.product(*(v for _, v in spec.grid)))
    width = max(4, len(str(len(points) * spec.n_random - 1)))
    out = []
    for g, point in enumerate(points):
        for j in range(spec.n_random):
            values = list(zip((p for p, _ in spec.grid), point, strict=True))
            if spec.random:
                rng = np.random.default_rng([spec.seed, g, j])
                values += [(p, _drawn(d, rng)) for p, d in spec.random]
            out.append(Variant(f"v{len(out):0{width}d}", tuple(values), g))
    return out


def default_out(spec_path: Path) -> Path:
    return Path("results") / "sweeps" / spec_path.stem


def plan(
    spec: Spec, out: Path | None, overrides: tuple[Override, ...] = (), progress: bool = False, scenes: bool = False
) -> Plan:
    """The variants' scenario tables, checked by the scenario loader as files in ``out/variants/``
    (``None``: the default output folder of the project the base scenario belongs to, as ``cosim check``
    uses); raises :class:`InputError` naming the sweep file, the variant and the field. ``overrides``
    (``cosim sweep --set``) are set in the base before any variant's values, so every variant file has them.
    ``progress``: a bar on a terminal's stderr once the check takes over a second (about 1.5 ms a variant).
    ``scenes`` (``cosim check``): each variant's scene is built too, so the checks that only a scene makes
    (the scripts' conflict points) fail here rather than in the variant's run (about 0.5 ms a variant)."""
    from tqdm import tqdm

    _check_overrides(spec, overrides)
    base_sc = batch.prepare(spec.base, overrides)  # rebuilds a stale network once, here
    if out is None:
        out = base_sc.network.folder.resolve().parent.parent / default_out(spec.path)
    base_raw = scenario.read_overridden(spec.base, overrides)
    fixed = "".join(f"; --set {p} = {tomlfile.value(x)}" for p, x in overrides)
    base_name = base_sc.name
    folder = out / "variants"
    resolved = folder.resolve()  # once: every variant file lies in it
    networks = base_sc.network.folder.resolve().parent  # the variants' network is the base's, wherever they lie
    pl = Plan(spec, out, variants(spec), {}, {}, {}, base_name, networks=networks)
    with tqdm(total=len(pl.variants), desc=f"checking {spec.path.name}", unit="variant", delay=1.0, leave=False,
              disable=None if progress else True) as bar:  # fmt: skip
        for v in pl.variants:
            raw = copy.deepcopy(base_raw)
            for p, x in v.values:  # one at a time: the error names the axis
                try:
                    set_value(raw, p, x)
                except PathError as e:
                    section = "grid" if any(p == q for q, _ in spec.grid) else "random"
                    raise InputError(f"{spec.path}: {section}.{p}: {e}") from None
            raw["name"] = f"{base_name}.{v.id}"
            if spec.controllers:
                raw["controllers"] = list(spec.controllers)
            values = ", ".join(f"{p} = {tomlfile.value(x)}" for p, x in v.values)
            raw["description"] = (f"sweep variant {v.id}: {values}" if values else f"sweep variant {v.id}") + fixed
            raw = {k: raw[k] for k in ("name", "description", "network") if k in raw} | raw  # the header first
            text = tomlfile.dumps(raw)
            path = resolved / f"{v.id}.toml"
            try:
                sc = scenario.from_raw(tomllib.loads(text), path, networks=networks)
                if scenes:
                    scene.build(sc)
            except InputError as e:
                raise InputError(f"{spec.path}: variant {v.id} ({values}): {str(e).split(': ', 1)[-1]}") from None
            pl.files[v.id] = path
            pl.texts[v.id] = text
            pl.sha[v.id] = hashlib.sha256(text.encode()).hexdigest()[:12]
            pl.controllers[v.id] = sc.controllers
            bar.update()
    return pl


def _overlap(a: str, b: str) -> bool:
    """Whether dotted paths ``a`` and ``b`` name the same value, or one lies inside the other."""
    return a == b or a.startswith(b + ".") or b.startswith(a + ".")


def _check_overrides(spec: Spec, overrides: tuple[Override, ...]) -> None:
    """A ``--set`` path that a sweep axis also sets is bad input: every variant's own value would replace
    it, so the sweep would not run what was asked for."""
    for p, _ in overrides:
        if spec.controllers and _overlap(p, "controllers"):
            raise InputError(
                f"{spec.path}: controllers: the sweep file lists them, so --set {p} would be replaced in every "
                "variant (change the sweep file, or drop the --set)"
            )
        for section, axes in (("grid", spec.grid), ("random", spec.random)):
            hit = next((q for q, _ in axes if _overlap(p, q)), None)
            if hit is not None:
                raise InputError(
                    f"{spec.path}: {section}.{hit}: the sweep varies it, so --set {p} would be replaced in every "
                    "variant (change the sweep file, or drop the --set)"
                )


def write_variants(pl: Plan) -> None:
    """``variants/<id>.toml`` of every variant (unchanged files are not rewritten); no others are left."""
    folder = pl.out / "variants"
    folder.mkdir(parents=True, exist_ok=True)
    for vid, text in pl.texts.items():
        f = pl.files[vid]
        if not f.exists() or f.read_text(encoding="utf-8") != text:
            report.atomic_write(f, lambda tmp, text=text: tmp.write_text(text, encoding="utf-8"))
    keep = {f.name for f in pl.files.values()}
    for f in folder.glob("v*.toml"):  # a variant file of an earlier sweep into the folder; nothing else
        if VARIANT_FILE.fullmatch(f.name) and f.name not in keep:
            f.unlink()


# --- running ---------------------------------------------------------------------------------------


def columns(spec: Spec) -> list[str]:
    """runs.csv: the variant, one column per swept path, the controller, every summary column, the key."""
    summary = [c for c in tables.SUMMARY_COLUMNS if c != "controller"]
    return ["variant", *spec.axes, "controller", *summary, "variant_sha256"]


def cell(value: object) -> object:
    """A swept value as runs.csv holds it: a list or table as its TOML text (one value of a grid axis, as
    a rerun reads it back from the file), anything else as it is."""
    return tomlfile.value(value) if isinstance(value, (list, dict)) else value


def _row(pl: Plan, vid: str, controller: str, summary: dict) -> dict:
    values = {path: cell(v) for path, v in pl.values[vid].items()}
    return {"variant": vid, **values, **summary, "controller": controller, "variant_sha256": pl.sha[vid]}


def previous_rows(pl: Plan) -> dict[tuple[str, str], dict]:
    """The rows of ``runs.csv`` of an earlier sweep into the same folder that still hold: same variant,
    controller and file content, and a final status (not interrupted, timed out or a dead worker)."""
    import pandas as pd

    path = pl.out / "runs.csv"
    if not path.exists():
        return {}
    try:
        old = pd.read_csv(path, keep_default_na=False, na_values=[""], dtype={"variant_sha256": str})
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        return {}
    if not set(columns(pl.spec)) <= set(old.columns):
        return {}
    keep = {}
    for rec in old.to_dict("records"):
        vid, c, sha = str(rec["variant"]), str(rec["controller"]), str(rec["variant_sha256"])
        if pl.sha.get(vid) != sha or c not in pl.controllers.get(vid, ()):
            continue
        if str(rec["status"]).split(":")[0] not in FINAL_STATUSES:  # also a row whose status was edited away
            continue
        if (
            pl.keep_runs
            and not (batch.run_folder(pl.out / "runs", f"{pl.base_name}.{vid}", c) / "summary.csv").exists()
        ):
            continue  # --keep-runs now, lean before: run it again for its folder
        rec.update({path: cell(v) for path, v in pl.values[vid].items()})  # the variant's own, not as read
        keep[(vid, c)] = rec
    return keep


@dataclass
class Result:
    rows: list[dict]  # runs.csv, in variant x controller order
    interrupted: bool
    ran: int  # runs executed now (the others came from an earlier sweep)
    wall_s: float
    workers: int
    start_s: float  # cluster start-up [s]
    run_s: float  # the runs on the cluster, from the first submission to the last row [s]


OWNER_FILE = "sweep.json"  # in a sweep's folder: the sweep file whose folder it is


def check_owner(pl: Plan) -> None:
    """``pl.out`` is this sweep's folder, or a new one: a folder whose :data:`OWNER_FILE` names another
    sweep file is :class:`InputError` (a rerun there would replace that sweep's runs.csv and delete its
    variant files). A folder without it (new, or of an older cosim) is taken as this sweep's."""
    path = pl.out / OWNER_FILE
    if not path.is_file():
        return
    try:
        owner = json.loads(path.read_text(encoding="utf-8"))["spec"]
    except (OSError, ValueError, KeyError, TypeError):
        return  # unreadable: nothing to protect by it
    if owner != str(pl.spec.path.resolve()):
        raise InputError(
            f"{pl.out}: the folder of the sweep {owner} ({OWNER_FILE}); give another --out, or remove "
            f"{path} to make it this sweep's"
        )


def _claim(pl: Plan) -> None:
    """Write :data:`OWNER_FILE`: the folder is ``pl.spec``'s."""
    text = json.dumps({"spec": str(pl.spec.path.resolve())}) + "\n"
    report.atomic_write(pl.out / OWNER_FILE, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def run(pl: Plan, settings: engine.Settings, keep_runs: bool = False) -> Result:
    """Run what is missing of the sweep into ``pl.out``; ``runs.csv`` is kept up to date as runs finish."""
    t0 = time.perf_counter()
    check_owner(pl)
    pl.keep_runs = keep_runs
    done = previous_rows(pl)
    order = [(v.id, c) for v in pl.variants for c in pl.controllers[v.id]]
    todo = [k for k in order if k not in done]
    options = batch.RunOptions(fcd=keep_runs, figures=keep_runs, lean=not keep_runs)
    runs_out = str((pl.out / "runs").resolve())
    networks = str(pl.networks) if pl.networks is not None else None
    tasks = [
        batch.Task(str(pl.files[vid]), f"{pl.base_name}.{vid}", c, runs_out, options, networks=networks)
        for vid, c in todo
    ]
    rows = dict(done)
    last = [0.0]

    def on_row(i: int, summary: dict) -> None:
        vid, c = todo[i]
        rows[(vid, c)] = _row(pl, vid, c, summary)
        if time.monotonic() - last[0] > WRITE_EVERY_S:
            write_runs(pl, [rows[k] for k in order if k in rows])
            last[0] = time.monotonic()

    def before_runs() -> None:  # once the cluster is reached: an unreachable one leaves nothing written
        batch.make_out(pl.out)
        batch.remove_stale_parts(pl.out)
        _claim(pl)
        write_variants(pl)

    outcome = engine.run(tasks, settings, on_row=on_row, desc=pl.spec.path.stem, before_runs=before_runs)
    for i, k in enumerate(todo):
        if k not in rows:
            rows[k] = _row(pl, *k, outcome.rows[i])
    final = [rows[k] for k in order]
    write_runs(pl, final)
    with contextlib.suppress(OSError):  # lean runs leave nothing there
        (pl.out / "runs").rmdir()
    wall_s = time.perf_counter() - t0
    return Result(final, outcome.interrupted, len(todo), wall_s, outcome.workers, outcome.start_s, outcome.run_s)


def write_runs(pl: Plan, rows: list[dict]) -> None:
    import pandas as pd

    df = pd.DataFrame(rows, columns=columns(pl.spec))
    report.write_csv(pl.out / "runs.csv", df, exact=pl.spec.axes)  # a rerun reads the same values back
