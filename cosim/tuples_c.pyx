# cython: language_level=3
""":func:`cosim.tuples.new_tuple` in C (``setup.py`` compiles it; optional: without it, ``tuple.__new__``)."""

from cpython.object cimport PyObject, PyTypeObject
from cpython.type cimport PyType_IsSubtype

cdef PyTypeObject* _TUPLE = <PyTypeObject*>tuple


def new_tuple(type cls, tuple fields):
    """The tuple subclass ``cls`` (a NamedTuple) holding ``fields``, all its fields in order: tuple's own
    constructor called with the subclass, as ``tuple.__new__(cls, fields)`` calls it, without the
    argument handling of a call through the method (about 650 of its 1,000 instructions)."""
    if not PyType_IsSubtype(cls, tuple):  # tuple.__new__'s own check: tuple's constructor only asserts it
        raise TypeError(f"new_tuple({cls.__name__}): {cls.__name__} is not a subtype of tuple")
    args = (fields,)
    return _TUPLE.tp_new(cls, <PyObject*>args, NULL)
