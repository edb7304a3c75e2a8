"""Road users that appear already inside their barrier: the ticks before their barrier can hold.

A HOCBF keeps ``h >= 0`` only from a start where ``h >= 0``. A road user first sensed with ``h < 0``
(a car overtaking from beyond the sensing range that is already beside the ego, a bicyclist emerging
from behind a hedge inside the margin) starts outside the safe set: its row then asks ``h`` to climb back
at the class-K rate, and where no input can do that the tick runs the relaxed QP. Its ``h < 0`` there is
no failure of the barrier, and counting it as one would make ``min_h_solved`` say nothing.

A *sighting* of a road user is a run of consecutive ticks at which it is sensed (in ``actors.csv``); a
sighting that starts with ``h < 0`` is *entered unsafe* until the first of its ticks with ``h >= 0``.
``entered_unsafe_ticks`` counts the ticks at which any road user is in that phase; ``min_h_solved``
leaves those rows out (every other row of a solved tick still counts).
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def entered_unsafe(actors: pd.DataFrame, dt_s: float) -> np.ndarray:
    """For every row of ``actors`` (columns ``t_s`` [s], ``actor``, ``h`` [m^2]), whether its road user is
    in a sighting that began inside the barrier and has not yet reached ``h >= 0``; (len(actors),) bool."""
    if not len(actors):
        return np.zeros(0, dtype=bool)
    k = np.rint(actors["t_s"].to_numpy() / dt_s).astype(np.int64)
    frame = pd.DataFrame({"actor": actors["actor"].to_numpy(), "k": k, "safe": actors["h"].to_numpy() >= 0.0})
    frame = frame.sort_values(["actor", "k"], kind="stable")
    same = frame["actor"].eq(frame["actor"].shift())
    new = ~same | frame["k"].diff().ne(1)  # first tick of a sighting
    sighting = new.cumsum()
    reached = frame.groupby(sighting)["safe"].cummax()  # h >= 0 at this tick or earlier in the sighting
    began_unsafe = (~frame["safe"]).groupby(sighting).transform("first")  # its first tick had h < 0
    flag = np.zeros(len(frame), dtype=bool)
    flag[frame.index.to_numpy()] = (began_unsafe & ~reached).to_numpy(dtype=bool)  # back to row order
    return flag
