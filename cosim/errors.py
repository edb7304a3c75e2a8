"""The project's error for a user's mistake: printed as one line by the CLI, exit status 2."""

from __future__ import annotations


class InputError(Exception):
    """Bad user input: the message names the file and the field, what was got and what was expected."""


class RunTimeout(Exception):
    """A run past its wall-time budget (``cosim.engine``): its summary row says ``timeout``."""


class PlantDiverged(ValueError):
    """The ego's state is no longer a finite number (the vehicle model diverged): the run fails, its
    summary row says why (``error: ...``), rather than hand SUMO a NaN position."""
