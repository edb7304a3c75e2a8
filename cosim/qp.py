"""The QP's layout, in one place: named column and row blocks, and the PIQP workspace of each shape.

PIQP's dense form is ``min 1/2 z'Pz + c'z  s.t.  G z <= h_u``. A :class:`Layout` names the blocks of
``z`` (columns) and of the rows, with offsets derived from the block sizes; nothing else in cosim
knows a row or column index. The controllers' layout (:func:`controller_layout`), in order:

    columns  steer (1) | accel (1 with an acceleration input) | track_slack (1) |
             speed_slack (1 with an acceleration input) | relax (one per relaxed barrier row)
    rows     tracking (1): the HOCLF row, with -1 on track_slack
             steer (2): the steer interval, upper then lower
             friction (2): |v theta'| <= mu g, upper then lower
             accel (2, with an acceleration input): the acceleration interval, upper then lower
             speed_clf (1, with an acceleration input): the speed CLF, with -1 on speed_slack
             barriers (nb): the HOCBF rows (road users, then road edges), -1 on relax where relaxed
             relax_nonneg (one per relaxed row): relax_j >= 0

Limits are rows of ``G`` rather than variable bounds: PIQP is faster here without infinite bounds on
the free slacks (measured: 10.6 us against 15.5 us for a three-row problem).

PIQP ships builds for several instruction sets and ``import piqp`` picks the widest the CPU has
(AVX-512 here). For these tiny dense QPs its plain build is faster (measured on this 2-core machine,
setup + solve: the 3-row box QP 8.0 against 14.4 us, the 4-variable braking QP with 10 rows 14.3 against
17.3 us), so cosim uses it where it is installed (:data:`BUILD`).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from time import perf_counter_ns
from types import ModuleType
from typing import NamedTuple

import cython
import numpy as np
import piqp

from cosim.tuples import new_tuple


def _plain_build() -> ModuleType:
    try:
        return importlib.import_module("piqp.piqp_python")
    except ImportError:  # a PIQP without the plain build: the one ``import piqp`` chose
        return piqp


BUILD = _plain_build()  # the PIQP module whose DenseSolver every QP uses
# PIQP's status codes as ints (a solve's status is read once as its int: a comparison of pybind11 enums
# is a call into the binding, about 230 ns)
SOLVED = BUILD.PIQP_SOLVED.value
STATUS = {
    piqp.PIQP_SOLVED.value: "solved",
    piqp.PIQP_MAX_ITER_REACHED.value: "max_iter",
    piqp.PIQP_PRIMAL_INFEASIBLE.value: "primal_infeasible",
    piqp.PIQP_DUAL_INFEASIBLE.value: "dual_infeasible",
    piqp.PIQP_NUMERICS.value: "numerics",
    piqp.PIQP_UNSOLVED.value: "unsolved",
    piqp.PIQP_INVALID_SETTINGS.value: "invalid_settings",
}
# a bound at or beyond it in magnitude is none to PIQP: it zeroes the row, prints three lines and solves
# without it (measured: h_u = 1e30 dropped, 9.9e29 kept)
PIQP_INFINITY = 1e30
# 1e-6 instead of PIQP's 1e-8 / 1e-9: three fewer microseconds a tick, steer changes < 1e-6 rad
TOLERANCE = 1e-6


def status_name(code: int) -> str:
    return STATUS.get(code, str(code))


class Layout:
    """Named blocks of columns and rows; ``col[name]`` and ``row[name]`` are slices, sizes may be 0."""

    def __init__(self, columns: Sequence[tuple[str, int]], rows: Sequence[tuple[str, int]]):
        self.col = _slices(columns)
        self.row = _slices(rows)
        self.n_cols = sum(n for _, n in columns)
        self.n_rows = sum(n for _, n in rows)
        self.row_names = tuple(name for name, _ in rows)
        # the first index of every block, for entry-by-entry access where a numpy slice costs more
        self.row_index = {name: sl.start for name, sl in self.row.items()}
        self.col_index = {name: sl.start for name, sl in self.col.items()}
        # the indices the controller reads or writes every tick, looked up once
        self.steer_col = self.col_index["steer"]
        self.accel_col = self.col_index.get("accel", -1)
        self.slack_col = self.col_index["track_slack"]
        self.tracking_row = self.row_index["tracking"]
        self.steer_row = self.row_index["steer"]

    def rows(self, block: str) -> int:
        """Number of rows of a row block."""
        return self.row[block].stop - self.row[block].start

    def cols(self, block: str) -> int:
        """Number of columns of a column block."""
        return self.col[block].stop - self.col[block].start


def _slices(blocks: Sequence[tuple[str, int]]) -> dict[str, slice]:
    out, at = {}, 0
    for name, n in blocks:
        out[name] = slice(at, at + n)
        at += n
    return out


def controller_layout(accel_input: bool, n_barriers: int, n_relaxed: int) -> Layout:
    """The layout above for ``n_barriers`` barrier rows, the first ``n_relaxed`` of them relaxed."""
    a = 1 if accel_input else 0
    return Layout(
        columns=[("steer", 1), ("accel", a), ("track_slack", 1), ("speed_slack", a), ("relax", n_relaxed)],
        rows=[
            ("tracking", 1), ("steer", 2), ("friction", 2), ("accel", 2 * a), ("speed_clf", a),
            ("barriers", n_barriers), ("relax_nonneg", n_relaxed),
        ],
    )  # fmt: skip


def box_layout() -> Layout:
    """The steer-only QP over one exact interval: tracking row and the interval, upper then lower."""
    return Layout(columns=[("steer", 1), ("track_slack", 1)], rows=[("tracking", 1), ("steer", 2)])


class Rows(NamedTuple):
    """One row block's changing entries: ``steer_i delta + accel_i a (+ fixed slack terms) <= bound_i``."""

    steer: Sequence[float]
    accel: Sequence[float]  # empty where acceleration is not an input
    bound: Sequence[float]


class Solution(NamedTuple):
    status: int  # PIQP's status code
    x: list[float]  # z, in the layout's column order (``Layout.col_index`` of a block)
    solve_us: float  # setup + solve wall time [us]


@cython.cclass
class Workspace:
    """A PIQP solver and its matrices for one layout; the fixed entries (slack columns, P, c) set once.

    Where compiled (``setup.py``), an extension type whose changing entries (the filled rows of the steer
    and accel columns of ``G``, and ``h_u``) are written through C arrays over the matrices' memory; its
    attributes are read-only there, but ``trace``."""

    layout = cython.declare(object, visibility="readonly")
    P = cython.declare(object, visibility="readonly")
    c = cython.declare(object, visibility="readonly")
    G = cython.declare(object, visibility="readonly")
    h_u = cython.declare(object, visibility="readonly")
    solver = cython.declare(object, visibility="readonly")
    # None, or a list of ticks, each a list of the QPs solved in it (``cosim bench`` solves them again in a
    # tight loop: PIQP's isolated time)
    trace = cython.declare(object, visibility="public")
    # (steer, accel, bound): views of the entries fill() writes (the filled rows of G's steer and accel
    # columns, None without an accel column, and of h_u), for a caller that writes them itself; numpy
    # arrays in plain Python, Cython memoryviews where compiled
    entries = cython.declare(tuple, visibility="readonly")
    _retry_cost = cython.declare(object)
    _filled = cython.declare(object)
    _n = cython.declare(cython.Py_ssize_t)
    _tracking_row = cython.declare(cython.Py_ssize_t)
    _steer_row = cython.declare(cython.Py_ssize_t)
    _has_accel = cython.declare(cython.bint)
    _steer_entries = cython.declare(cython.double[::1])
    _accel_entries = cython.declare(cython.double[::1])
    _bound_entries = cython.declare(cython.double[::1])
    _bounds = cython.declare(cython.double[::1])
    _setup = cython.declare(object)
    _run = cython.declare(object)
    _result = cython.declare(object)

    def __init__(
        self, layout: Layout, weights: dict[str, float | list[float]], linear: dict[str, float] | None = None,
        retry_scale: float | None = None,
    ) -> None:  # fmt: skip
        """``weights``: the diagonal of ``P`` per column block; ``linear``: ``c`` per single column.

        ``retry_scale``: :meth:`solve_retry` solves the QP with ``P`` and ``c`` multiplied by it (the same
        minimiser, another conditioning for PIQP where the weights span many orders of magnitude); None:
        no retry."""
        self.layout = layout
        diag = np.zeros(layout.n_cols)
        for name, w in weights.items():
            diag[layout.col[name]] = w
        c = np.zeros(layout.n_cols)
        for name, value in (linear or {}).items():
            c[layout.col[name]] = value
        self.P = np.asfortranarray(np.diag(diag))
        self.c = c
        self._retry_cost = None
        if retry_scale is not None:
            self._retry_cost = (np.asfortranarray(np.diag(diag * retry_scale)), c * retry_scale)
        self.G = np.zeros((layout.n_rows, layout.n_cols), order="F")
        self.h_u = np.zeros(layout.n_rows)
        self._filled = [name for name in layout.row_names if name != "relax_nonneg" and layout.rows(name)]
        self._n = sum(layout.rows(name) for name in self._filled)
        # views of the entries fill() writes every tick: the filled rows of the steer and accel columns (a
        # column of a Fortran-order matrix is contiguous), and their bounds
        n = self._n
        self._has_accel = "accel" in layout.col and layout.cols("accel") > 0
        self._steer_entries = self.G[:n, layout.col_index["steer"]]
        self._accel_entries = self.G[:n, layout.col_index["accel"]] if self._has_accel else None
        self._bound_entries = self.h_u[:n]
        # compiled, Cython memoryviews of the same memory: a caller's typed view of one needs no new buffer
        self.entries = (self._steer_entries, self._accel_entries, self._bound_entries)
        self._bounds = self.h_u
        self._tracking_row, self._steer_row = layout.tracking_row, layout.steer_row
        self.trace = None
        self.solver = BUILD.DenseSolver()
        self.solver.settings.verbose = False
        self.solver.settings.eps_abs = TOLERANCE
        self.solver.settings.eps_rel = TOLERANCE
        # its methods and its result looked up once: each lookup on a pybind11 object is 0.1-0.3 us (the
        # result is the same object after every setup)
        self._setup, self._run, self._result = self.solver.setup, self.solver.solve, self.solver.result

    def set_slack(self, row_block: str, col_block: str) -> None:
        """``-1`` on the diagonal of (row block, column block): the slack enters ``row - slack <= bound``."""
        rows, cols = self.layout.row[row_block], self.layout.col[col_block]
        for r, c in zip(range(rows.start, rows.stop), range(cols.start, cols.stop), strict=False):
            self.G[r, c] = -1.0

    def set_fixed(self, row_block: str, col_block: str, values: Sequence[float]) -> None:
        """Entries of one column of a row block that never change (set once, not every tick)."""
        rows, col = self.layout.row[row_block], self.layout.col[col_block].start
        self.G[rows, col] = values

    def fill(self, blocks: dict[str, Rows]) -> None:
        """The entries that change every tick, in the layout's row order.

        ``blocks`` holds every non-empty row block of the layout but ``relax_nonneg`` (which is fixed).
        Compiled, entry by entry into the matrices' memory; plain Python, a column at a time (one numpy
        call each, not one per entry). The same doubles either way."""
        if not cython.compiled:
            self._fill_columns(blocks)
            return
        rows = [blocks[name] for name in self._filled]  # the layout's row order
        _write_column(self._steer_entries, rows, _STEER, self._n)
        if self._has_accel:
            _write_column(self._accel_entries, rows, _ACCEL, self._n)
        _write_column(self._bound_entries, rows, _BOUND, self._n)

    def _fill_columns(self, blocks: dict[str, Rows]) -> None:
        """:meth:`fill` a column at a time (plain Python: one numpy call a column)."""
        steer: list[float] = []
        accel: list[float] = []
        bound: list[float] = []
        for name in self._filled:  # the layout's row order
            r = blocks[name]
            steer += r.steer
            accel += r.accel
            bound += r.bound
        self.G[: self._n, self.layout.col_index["steer"]] = steer
        if self._has_accel:
            self.G[: self._n, self.layout.col_index["accel"]] = accel
        self.h_u[: self._n] = bound

    @cython.locals(tracking_steer=cython.double, tracking_bound=cython.double, lo=cython.double, hi=cython.double)
    def fill_box(self, tracking_steer: float, tracking_bound: float, lo: float, hi: float) -> None:
        """The entries of :func:`box_layout`'s QP that change every tick: the HOCLF row's steer entry and
        bound, and the interval ``lo <= delta <= hi`` (its steer entries, 1 and -1, are fixed)."""
        self._steer_entries[self._tracking_row] = tracking_steer
        self._bounds[self._tracking_row] = tracking_bound
        self._bounds[self._steer_row] = hi  # delta <= hi
        self._bounds[self._steer_row + 1] = -lo  # -delta <= -lo

    def solve(self) -> Solution:
        """PIQP's setup and solve of the QP as filled."""
        return self._solve(self.P, self.c, False)

    @property
    def has_retry(self) -> bool:
        """Whether the workspace was built with a ``retry_scale``."""
        return self._retry_cost is not None

    def solve_retry(self) -> Solution:
        """The same QP with the cost at ``retry_scale`` (the same minimiser, another conditioning)."""
        assert self._retry_cost is not None, "a workspace without retry_scale has no retry"
        P, c = self._retry_cost
        return self._solve(P, c, True)

    @cython.cfunc
    @cython.locals(retry=cython.bint)
    def _solve(self, P: np.ndarray, c: np.ndarray, retry: bool) -> Solution:
        t0 = perf_counter_ns()
        # positional (P, c, A, b, G, h_l, h_u): pybind11's keyword matching costs 0.7 us a call
        self._setup(P, c, None, None, self.G, None, self.h_u)
        status = self._run().value
        sol = new_tuple(Solution, (status, self._result.x.tolist(), (perf_counter_ns() - t0) * 1e-3))
        if self.trace is not None:  # after the timed part; PIQP reads G and h_u, it does not change them
            self.trace[-1].append(TracedQP(self, self.G.copy(order="F"), self.h_u.copy(), retry, status))
        return sol


_STEER, _ACCEL, _BOUND = (Rows._fields.index(f) for f in ("steer", "accel", "bound"))  # Rows' fields by position


@cython.cfunc
@cython.locals(column=cython.double[::1], field=cython.Py_ssize_t, n=cython.Py_ssize_t, i=cython.Py_ssize_t,
               value=cython.double)  # fmt: skip
def _write_column(column, blocks: list[Rows], field: int, n: int) -> None:
    """One column of :meth:`Workspace.fill` (compiled): field ``field`` of each block in ``blocks``, entry by
    entry into ``column``; the blocks must give ``n`` entries (the slice assignment of plain Python refuses
    a short or long list the same way)."""
    i = 0
    for block in blocks:
        for value in cython.cast(tuple, block)[field]:  # tuple's own indexing (see controller.finite_data)
            column[i] = value  # an entry too many is an IndexError
            i += 1
    if i != n:
        raise ValueError(f"the blocks give {i} {Rows._fields[field]} entries for {n} filled rows")


class TracedQP(NamedTuple):
    """A copy of one QP a workspace solved (:attr:`Workspace.trace`)."""

    workspace: Workspace
    G: np.ndarray
    h_u: np.ndarray
    retry: bool  # solved with the retry's cost (:meth:`Workspace.solve_retry`)
    status: int  # PIQP's status code of that solve

    def solve_again(self) -> Solution:
        """The same QP in the same workspace (its matrices overwritten with the copies)."""
        ws = self.workspace
        ws.G[...] = self.G
        ws.h_u[...] = self.h_u
        return ws.solve_retry() if self.retry else ws.solve()
