"""A NamedTuple from the tuple of all its fields in order, for the tick's records of every tick.

``new_tuple(cls, fields)`` is ``tuple.__new__(cls, fields)``: the same object as ``cls(*fields)``, at half
the cost of the generated constructor (no Python frame, no keyword handling). Where ``setup.py`` built
``cosim/tuples_c.pyx``, it is that module's C version, which makes the object as tuple's constructor makes
a subclass's (its allocator, then each field) without the method call's argument handling; else
``tuple.__new__`` itself.
"""

from __future__ import annotations

try:
    from cosim.tuples_c import new_tuple
except ImportError:  # not compiled: the method itself
    new_tuple = tuple.__new__

__all__ = ["new_tuple"]
