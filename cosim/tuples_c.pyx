# cython: language_level=3
""":func:`cosim.tuples.new_tuple` in C (``setup.py`` compiles it; optional: without it, ``tuple.__new__``).

:data:`ALLOC` hands its allocation to other compiled modules (``cosim/libsumo_cpp.pyx`` builds its road users
with it): a capsule of :func:`_alloc`, an ``object (*)(type, Py_ssize_t)``."""

from cpython.object cimport PyTypeObject
from cpython.pycapsule cimport PyCapsule_New
from cpython.ref cimport Py_INCREF
from cpython.tuple cimport PyTuple_GET_ITEM, PyTuple_GET_SIZE, PyTuple_SET_ITEM
from cpython.type cimport PyType_IsSubtype

cdef extern from "Python.h":
    ctypedef struct _Allocating "PyTypeObject":  # a type's allocator, which cpython.object leaves out
        object (*tp_alloc)(PyTypeObject*, Py_ssize_t)  # a new reference, or NULL with the error set

cdef extern from *:
    """
    /* A tuple made by its type's allocator, as tuple's constructor makes one: from Python 3.14 on, a tuple
       caches its hash in ob_hash, which the constructor sets to -1 (not computed) and the allocator leaves 0. */
    static inline void cosim_tuple_unhashed(PyObject *t) {
    #if PY_VERSION_HEX >= 0x030E0000
        ((PyTupleObject *)t)->ob_hash = -1;
    #else
        (void)t;
    #endif
    }
    """
    void cosim_tuple_unhashed(object t)


cdef object _alloc(type cls, Py_ssize_t n):
    """An instance of the tuple subclass ``cls`` with ``n`` fields still to be set (each with
    ``PyTuple_SET_ITEM``), made as tuple's constructor makes one: the subclass's allocator (which tracks it
    for the cyclic collector), its hash marked as not computed. ``cls`` must be a subtype of tuple."""
    out = (<_Allocating*>cls).tp_alloc(<PyTypeObject*>cls, n)
    cosim_tuple_unhashed(out)
    return out


ALLOC = PyCapsule_New(<void*>_alloc, b"cosim.tuples_c.alloc", NULL)


def new_tuple(type cls, tuple fields):
    """The tuple subclass ``cls`` (a NamedTuple) holding ``fields``, all its fields in order: what
    ``tuple.__new__(cls, fields)`` makes, the way tuple's constructor makes it for a subclass (the
    subclass's allocator, which tracks it for the cyclic collector, then each field), without the
    method call's argument handling (about 850 of its 1,000 instructions)."""
    if not PyType_IsSubtype(cls, tuple):  # tuple.__new__'s own check
        raise TypeError(f"new_tuple({cls.__name__}): {cls.__name__} is not a subtype of tuple")
    cdef Py_ssize_t i, n = PyTuple_GET_SIZE(fields)
    out = _alloc(cls, n)
    for i in range(n):
        item = <object>PyTuple_GET_ITEM(fields, i)
        Py_INCREF(item)  # the reference PyTuple_SET_ITEM takes
        PyTuple_SET_ITEM(out, i, item)
    return out
