# distutils: language = c++
# cython: language_level=3
"""The calls a tick makes into SUMO, made to libsumo's C++ functions directly (``setup.py`` compiles this).

libsumo's Python module (``libsumo._libsumo``, SWIG) wraps SUMO's C++ API, which runs in this process.
Each call through it converts its arguments and result and looks up a Python wrapper: about 0.7 us for a
road user's position, angle and speed, against 0.1 us from C++ (measured on this project's machine). This
module takes the addresses of the same C++ functions from the ``_libsumo`` library that ``import libsumo``
loaded (``dlopen`` without loading it again, then ``dlsym``), so it calls into the simulation that module
started: the same functions, the same results. The argument and result types come from SUMO's own headers
(the eclipse-sumo package's ``sumo/include``).

Only :class:`cosim.sumo_bridge.SumoBridge` uses it, and only where it imported: without this module
compiled, or with a libsumo whose library lacks one of the functions (``ImportError`` at import), the
bridge calls libsumo's Python module as before (so also without ``cosim.tuples_c``, whose allocation
it builds its road users with). A C++ exception (SUMO refusing a call) comes out as
``RuntimeError``; the bridge then makes the same call through the Python module, which raises SUMO's own
exception type (none of these calls changes the simulation before it fails). SUMO's step stays with the
Python module: a step that fails may have changed the simulation, and the module's call costs little
against the step itself.
"""

from cpython.pycapsule cimport PyCapsule_GetPointer
from cpython.ref cimport Py_INCREF
from cpython.tuple cimport PyTuple_SET_ITEM
from cpython.type cimport PyType_IsSubtype
from libc.math cimport cos, sin, sqrt
from libcpp cimport bool as cbool
from libcpp.string cimport string
from libcpp.vector cimport vector

import libsumo

from cosim import tuples_c
from cosim.frames import RAD_PER_DEG

ctypedef object (*AllocFn)(type cls, Py_ssize_t n)  # tuples_c._alloc: a tuple subclass's instance to fill
cdef AllocFn _alloc_tuple = <AllocFn>PyCapsule_GetPointer(tuples_c.ALLOC, b"cosim.tuples_c.alloc")

cdef extern from "<dlfcn.h>" nogil:
    void* dlopen(const char* filename, int flags)
    void* dlsym(void* handle, const char* symbol)
    int RTLD_NOW
    int RTLD_NOLOAD

cdef extern from "<algorithm>" namespace "std" nogil:
    void sort[I](I first, I last)

cdef extern from "libsumo/TraCIDefs.h" namespace "libsumo" nogil:
    cdef cppclass TraCIPosition:
        double x
        double y

# the signatures of libsumo::Vehicle's static functions (sumo/include/libsumo/Vehicle.h); any C++ exception
# comes out as RuntimeError (SUMO's own derive from std::runtime_error; the bridge's fallback catches that)
ctypedef TraCIPosition (*PositionFn)(const string& veh_id, const cbool include_z) except +RuntimeError
ctypedef double (*DoubleFn)(const string& veh_id) except +RuntimeError
ctypedef vector[string] (*IdListFn)() except +RuntimeError
ctypedef void (*MoveToXYFn)(const string& veh_id, const string& edge_id, const int lane_index, const double x,
                            const double y, double angle, const int keep_route,
                            double match_threshold) except +RuntimeError
ctypedef void (*SetDoubleFn)(const string& veh_id, double value) except +RuntimeError

# their mangled names (the Itanium C++ ABI of g++'s std::string, as the wheel's library exports them)
_STRING = b"RKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEE"
SYMBOLS = {
    "getPosition": b"_ZN7libsumo7Vehicle11getPositionE" + _STRING + b"b",
    "getAngle": b"_ZN7libsumo7Vehicle8getAngleE" + _STRING,
    "getSpeed": b"_ZN7libsumo7Vehicle8getSpeedE" + _STRING,
    "getAcceleration": b"_ZN7libsumo7Vehicle15getAccelerationE" + _STRING,
    "getIDList": b"_ZN7libsumo7Vehicle9getIDListB5cxx11Ev",
    "moveToXY": b"_ZN7libsumo7Vehicle8moveToXYE" + _STRING + b"S8_idddid",
    "setSpeed": b"_ZN7libsumo7Vehicle8setSpeedE" + _STRING + b"d",
}

MATCH_THRESHOLD_M = 100.0  # moveToXY's default, as the Python module passes it
KEEP_ROUTE = 3  # moveToXY: any lane, the route kept where it can be (sumo_bridge's choice)

cdef PositionFn _position
cdef DoubleFn _angle, _speed, _acceleration
cdef IdListFn _id_list
cdef MoveToXYFn _move_to_xy
cdef SetDoubleFn _set_speed


cdef void* _address(void* library, str name) except NULL:
    cdef void* fn = dlsym(library, SYMBOLS[name])
    if fn == NULL:
        raise ImportError(f"libsumo's library has no {name} of this signature: cosim calls it through Python")
    return fn


def _resolve(str library_path):
    """Take the functions' addresses from the ``_libsumo`` library already loaded from ``library_path``."""
    global _position, _angle, _speed, _acceleration, _id_list, _move_to_xy, _set_speed
    cdef void* library = dlopen(library_path.encode(), RTLD_NOW | RTLD_NOLOAD)
    if library == NULL:
        raise ImportError(f"{library_path} is not loaded")
    _position = <PositionFn>_address(library, "getPosition")
    _angle = <DoubleFn>_address(library, "getAngle")
    _speed = <DoubleFn>_address(library, "getSpeed")
    _acceleration = <DoubleFn>_address(library, "getAcceleration")
    _id_list = <IdListFn>_address(library, "getIDList")
    _move_to_xy = <MoveToXYFn>_address(library, "moveToXY")
    _set_speed = <SetDoubleFn>_address(library, "setSpeed")


_resolve(libsumo._libsumo.__file__)


cdef double _RAD_PER_DEG = RAD_PER_DEG  # math.radians' factor (cosim.frames)
cdef enum:
    ACTOR_FIELDS = 13  # cosim.sumo_bridge.Actor's, in its order (tests/test_libsumo_cpp.py compares the two ways)


def road_users(str ego_id, double reach_m, type actor, dict dims, read_dims):
    """Every vehicle but ``ego_id`` whose front bumper is within ``reach_m`` [m] of the ego's, in id order,
    each an ``actor`` (:class:`cosim.sumo_bridge.Actor`): what ``SumoBridge._actor`` makes of its front
    bumper, SUMO angle, speed and acceleration, in the same double operations in the same order.

    ``dims``: id -> (length [m], width [m], vClass, circumradius [m]); ``read_dims(id)`` gives (and keeps)
    those of an id not in it. The same as sorting ``vehicle.getIDList()`` and calling the four getters
    through the Python module: byte order of UTF-8 ids is code-point order, and ``sqrt(dx*dx + dy*dy) >
    reach`` is the same double arithmetic (``setup.py``: no FMA). Built here, a road user costs no
    intermediate tuple and no Python call: each is allocated by ``tuples_c``'s allocation (as tuple's
    constructor allocates a subclass's, :func:`cosim.tuples.new_tuple`), then its fields are set."""
    if not PyType_IsSubtype(actor, tuple) or len(actor._fields) != ACTOR_FIELDS:
        raise TypeError(f"road_users: {actor.__name__} is not a NamedTuple of {ACTOR_FIELDS} fields")
    cdef string ego = ego_id.encode()
    cdef vector[string] ids = _id_list()
    sort(ids.begin(), ids.end())
    cdef TraCIPosition p = _position(ego, False)
    cdef double ex = p.x, ey = p.y, dx, dy, angle, speed, accel, length, yaw, c, s, back
    out = []
    for vid in ids:
        if vid == ego:
            continue
        p = _position(vid, False)
        dx = p.x - ex
        dy = p.y - ey
        if sqrt(dx * dx + dy * dy) > reach_m:
            continue
        angle, speed, accel = _angle(vid), _speed(vid), _acceleration(vid)
        key = vid.decode()
        d = dims.get(key)
        if d is None:
            d = read_dims(key)
        length = d[0]
        yaw = (90.0 - angle) * _RAD_PER_DEG
        c, s = cos(yaw), sin(yaw)
        back = -0.5 * length  # front bumper to footprint centre, along the heading [m]
        a = _alloc_tuple(actor, ACTOR_FIELDS)
        # Actor's fields in order; d is dims': (length, width, vClass, circumradius)
        _put(a, 0, key)  # id
        _put(a, 1, d[2])  # kind (vClass)
        _put(a, 2, p.x + back * c)  # x: footprint centre
        _put(a, 3, p.y + back * s)  # y
        _put(a, 4, yaw)  # heading
        _put(a, 5, d[0])  # length
        _put(a, 6, d[1])  # width
        _put(a, 7, speed)  # speed
        _put(a, 8, speed * c)  # vx
        _put(a, 9, speed * s)  # vy
        _put(a, 10, accel * c)  # ax
        _put(a, 11, accel * s)  # ay
        _put(a, 12, d[3])  # radius
        out.append(a)
    return out


cdef inline void _put(object a, Py_ssize_t i, object value):
    """Field ``i`` of the tuple ``a`` being made (PyTuple_SET_ITEM takes a reference)."""
    Py_INCREF(value)
    PyTuple_SET_ITEM(a, i, value)


def speed(str veh_id):
    """``vehicle.getSpeed`` [m/s]."""
    return _speed(veh_id.encode())


def place(str veh_id, double x_front_m, double y_front_m, double sumo_angle_deg, double speed_mps):
    """``vehicle.moveToXY(veh_id, "", 0, x, y, angle, 3)`` then ``vehicle.setSpeed(veh_id, speed)``."""
    cdef string vid = veh_id.encode()
    _move_to_xy(vid, b"", 0, x_front_m, y_front_m, sumo_angle_deg, KEEP_ROUTE, MATCH_THRESHOLD_M)
    _set_speed(vid, speed_mps)
