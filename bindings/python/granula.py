"""granula -- Python binding (ctypes; no compiled extension).

    import granula
    with granula.Context(threads=2) as ctx:
        ps = granula.Particles(ctx)
        ...

The shared library is found in this order: the GRANULA_LIBRARY environment
variable (a path), the staged build of the source tree this file lives in
(build/stage/lib, made by `make stage`), then ctypes.util.find_library.

Every failing C call raises GranulaError, which carries the status (an int,
e.g. granula.E_INVALID), its symbolic name and the context's message
(granula_ctx_last_error).  Constants are those of granula.h without the
GRANULA_ prefix (granula.P_POSITION, granula.M_TIME, granula.E_NOMEM).

Arrays: with NumPy importable, getters return numpy.ndarray (float64, shape
(n, 3) or (n,)), setters accept anything numpy.asarray takes; the data are
copied (the library copies what it is given and what it gives).  Without
NumPy, getters return lists of floats (or of 3-tuples) and setters accept
sequences.  The raw C functions are available as granula.lib.granula_*.
"""
import ctypes
import ctypes.util
import os

try:
    import numpy as _np
except ImportError:
    _np = None
if os.environ.get("GRANULA_PY_NO_NUMPY"):  # the test runs the list code path this way
    _np = None

# ---- generated: begin (bindings/python/gen_ctypes.py from granula.h; do not edit) ----
# status codes
OK = 0
E_NOMEM = -1
E_INVALID = -2
E_STATE = -3
E_VERSION = -4
E_UNSTABLE = -5
E_FORMAT = -6
E_IO = -7
E_NOTFOUND = -8
E_THREAD = -9
E_CONVERGENCE = -10
E_UNSUPPORTED = -11
STATUS_NAMES = {0: 'GRANULA_OK', -1: 'GRANULA_E_NOMEM', -2: 'GRANULA_E_INVALID', -3: 'GRANULA_E_STATE', -4: 'GRANULA_E_VERSION', -5: 'GRANULA_E_UNSTABLE', -6: 'GRANULA_E_FORMAT', -7: 'GRANULA_E_IO', -8: 'GRANULA_E_NOTFOUND', -9: 'GRANULA_E_THREAD', -10: 'GRANULA_E_CONVERGENCE', -11: 'GRANULA_E_UNSUPPORTED'}
# #define GRANULA_* constants
VERSION_MAJOR = 0
VERSION_MINOR = 1
VERSION_PATCH = 0
VERSION_STRING = '0.1.0'
VERSION_NUMBER = 100
LOG_DEBUG = 0
LOG_INFO = 1
LOG_WARN = 2
LOG_ERROR = 3
LOG_NONE = 4
CONTACT_LINEAR = 1
CONTACT_HERTZ_MINDLIN = 2
MAT_DENSITY = 1
MAT_KN = 2
MAT_KS = 3
MAT_FRICTION = 4
MAT_ROLLING_BETA = 5
MAT_ROLLING_ETA = 6
MAT_DAMPING_NORMAL = 7
MAT_DAMPING_TANGENTIAL = 8
MAT_YOUNG = 9
MAT_POISSON = 10
MAT_CG_FACTOR = 11
P_POSITION = 1
P_VELOCITY = 2
P_OMEGA = 3
P_FORCE = 4
P_TORQUE = 5
P_RADIUS = 6
P_MASS = 7
P_MATERIAL = 8
P_FIXED = 9
P_EXTERNAL_FORCE = 10
P_DRAG_COEFF = 11
P_DRAG_VELOCITY = 12
P_FLUID_FORCE = 13
P_COORDINATION = 14
M_TIME = 1
M_STEP = 2
M_KINETIC_TRANSLATIONAL = 3
M_KINETIC_ROTATIONAL = 4
M_POTENTIAL = 5
M_ELASTIC = 6
M_DISSIPATED = 7
M_MOMENTUM = 8
M_CONTACTS = 9
M_COORDINATION = 10
M_LOST = 11
M_EXTERNAL_WORK = 12
M_REBUILDS = 13
M_TIMING = 14
M_NEIGHBOR_PAIRS = 15
CONTACT_DATA = 12
BC_NOSLIP = 1
BC_SLIP = 2
BC_PERIODIC = 3
BC_VELOCITY = 4
BC_PRESSURE = 5
BC_OUTFLOW = 6
TURB_LAMINAR = 1
TURB_K_EPSILON = 2
G_VELOCITY = 1
G_PRESSURE = 2
G_POROSITY = 3
G_SOURCE = 4
G_EXCHANGE = 5
G_K = 6
G_EPSILON = 7
G_NU_T = 8
GM_TIME = 1
GM_STEP = 2
GM_COURANT = 3
GM_DIVERGENCE = 4
GM_KINETIC_ENERGY = 5
GM_PRESSURE_ITERS = 6
GM_MOMENTUM = 7
GM_MASS = 8
GM_PRESSURE_RESIDUAL = 9
GM_MOMENTUM_ITERS = 10
GP_PISO_CORRECTORS = 1
GP_PRESSURE_RTOL = 2
GP_PRESSURE_MAXITER = 3
GP_MOMENTUM_RTOL = 4
GP_MOMENTUM_MAXITER = 5
GP_COURANT_MAX = 6
GP_CONVECTION = 7
CONV_UPWIND = 1
CONV_VAN_LEER = 2
DRAG_NONE = 1
DRAG_STOKES = 2
DRAG_DIFELICE_THESIS = 3
DRAG_DIFELICE = 4
DRAG_ERGUN_WENYU = 5
CD_BROWN_LAWLER = 1
CD_DALLAVALLE = 2
CD_SCHILLER_NAUMANN = 3
POROSITY_CENTROID = 1
POROSITY_OVERLAP = 2
COUPLE_SEQUENTIAL = 1
COUPLE_CONCURRENT = 2
CDIAG_COURANT = 1
CDIAG_RESPONSE_RATIO = 2
CDIAG_STOKES_RANGE = 3
CDIAG_VOLUME_RATIO = 4
CDIAG_POROSITY_RANGE = 5
CDIAG_SOLID_VOLUME = 6
CDIAG_REYNOLDS_RANGE = 7
CDIAG_EXCHANGES = 8
CDIAG_TIME = 9
CDIAG_MIN_RESPONSE_TIME = 10
CDIAG_TIMING = 11
CDIAG_PENDING_MOMENTUM = 12
PORE_MIN = 0
PORE_MAX = 1
PORE_MEAN = 2
PORE_CELLS = 3
PORE_COUNT = 4
PSD_BY_NUMBER = 1
PSD_BY_MASS = 2
TX_SXX = 0
TX_SYY = 1
TX_SZZ = 2
TX_P = 3
TX_Q = 4
TX_EPS_AXIAL = 5
TX_EPS_VOL = 6
TX_SIN_PHI = 7
TX_POROSITY = 8
TX_VOLUME = 9
TX_LX = 10
TX_LO = 13
TX_HI = 16
TX_STATE = 19
LOAD_FORCE = 0
LOAD_WEIGHT = 1
LOAD_SHARE = 2
LOAD_PARTICLES = 3
LOAD_COUNT = 4
ENERGY_E0 = 0
ENERGY_EP = 1
ENERGY_EK_TRANS = 2
ENERGY_EK_ROT = 3
ENERGY_DISS = 4
ENERGY_COUNT = 5
FLUX_P = 0
FLUX_FX = 1
FLUX_FY = 2
FLUX_FZ = 3
FLUX_MASS = 4
FLUX_COUNT = 5
CHECKPOINT_FORMAT_MAJOR = 1
CHECKPOINT_FORMAT_MINOR = 0
PARTICLE_FIELD_COMPONENTS = {P_POSITION: 3, P_VELOCITY: 3, P_OMEGA: 3, P_FORCE: 3, P_TORQUE: 3, P_RADIUS: 1, P_MASS: 1, P_MATERIAL: 1, P_FIXED: 1, P_EXTERNAL_FORCE: 3, P_DRAG_COEFF: 1, P_DRAG_VELOCITY: 3, P_FLUID_FORCE: 3, P_COORDINATION: 1}
PARTICLE_MEASURE_COMPONENTS = {M_TIME: 1, M_STEP: 1, M_KINETIC_TRANSLATIONAL: 1, M_KINETIC_ROTATIONAL: 1, M_POTENTIAL: 1, M_ELASTIC: 1, M_DISSIPATED: 1, M_MOMENTUM: 3, M_CONTACTS: 1, M_COORDINATION: 1, M_LOST: 1, M_EXTERNAL_WORK: 1, M_REBUILDS: 1, M_TIMING: 3, M_NEIGHBOR_PAIRS: 1}
GRID_FIELD_COMPONENTS = {G_VELOCITY: 3, G_PRESSURE: 1, G_POROSITY: 1, G_SOURCE: 3, G_EXCHANGE: 1, G_K: 1, G_EPSILON: 1, G_NU_T: 1}
GRID_MEASURE_COMPONENTS = {GM_TIME: 1, GM_STEP: 1, GM_COURANT: 1, GM_DIVERGENCE: 1, GM_KINETIC_ENERGY: 1, GM_PRESSURE_ITERS: 1, GM_MOMENTUM: 3, GM_MASS: 1, GM_PRESSURE_RESIDUAL: 1, GM_MOMENTUM_ITERS: 1}
COUPLER_DIAG_COMPONENTS = {CDIAG_COURANT: 1, CDIAG_RESPONSE_RATIO: 1, CDIAG_STOKES_RANGE: 2, CDIAG_VOLUME_RATIO: 1, CDIAG_POROSITY_RANGE: 2, CDIAG_SOLID_VOLUME: 2, CDIAG_REYNOLDS_RANGE: 2, CDIAG_EXCHANGES: 1, CDIAG_TIME: 1, CDIAG_MIN_RESPONSE_TIME: 1, CDIAG_TIMING: 3, CDIAG_PENDING_MOMENTUM: 3}
_PROTOTYPES = {
    'granula_version_number': ('int', ()),
    'granula_version_string': ('s', ()),
    'granula_strerror': ('s', ('int', )),
    'granula_status_name': ('s', ('int', )),
    'granula_ctx_create_': ('int', ('fn', 'vp', 'int', 'hp', )),
    'granula_ctx_destroy': ('int', ('h', )),
    'granula_ctx_set_threads': ('int', ('h', 'int', )),
    'granula_ctx_get_threads': ('int', ('h', 'int*', )),
    'granula_ctx_set_log': ('int', ('h', 'int', 'fn', 'vp', )),
    'granula_ctx_last_error': ('int', ('h', 'buf', 'size', )),
    'granula_ctx_clear_error': ('int', ('h', )),
    'granula_ctx_memory': ('int', ('h', 'int64*', 'int64*', )),
    'granula_particles_create': ('int', ('h', 'hp', )),
    'granula_particles_destroy': ('int', ('h', )),
    'granula_particles_set_timestep': ('int', ('h', 'double', )),
    'granula_particles_set_gravity': ('int', ('h', 'double*', )),
    'granula_particles_set_box': ('int', ('h', 'double*', 'double*', 'int*', )),
    'granula_particles_set_skin': ('int', ('h', 'double', )),
    'granula_particles_set_energy_tracking': ('int', ('h', 'int', )),
    'granula_particles_add_material': ('int', ('h', 'int*', )),
    'granula_particles_set_material': ('int', ('h', 'int', 'int', 'double', )),
    'granula_particles_get_material': ('int', ('h', 'int', 'int', 'double*', )),
    'granula_particles_set_pair': ('int', ('h', 'int', 'int', 'int', 'double', )),
    'granula_particles_set_contact_law': ('int', ('h', 'int', )),
    'granula_particles_add': ('int', ('h', 'size', 'double*', 'double*', 'double*', 'int*', 'int64*', )),
    'granula_particles_remove': ('int', ('h', 'size', 'int64*', )),
    'granula_particles_set_fixed': ('int', ('h', 'size', 'int64*', 'int', )),
    'granula_particles_add_wall': ('int', ('h', 'double*', 'double*', 'int', 'int*', )),
    'granula_particles_wall_set_velocity': ('int', ('h', 'int', 'double*', )),
    'granula_particles_wall_remove': ('int', ('h', 'int', )),
    'granula_particles_wall_force': ('int', ('h', 'int', 'double*', )),
    'granula_particles_step': ('int', ('h', 'int64', )),
    'granula_particles_count': ('int', ('h', 'int64*', )),
    'granula_particles_get': ('int', ('h', 'int', 'int64', 'int64', 'double*', )),
    'granula_particles_set': ('int', ('h', 'int', 'int64', 'int64', 'double*', )),
    'granula_particles_get_ids': ('int', ('h', 'int64', 'int64', 'int64*', )),
    'granula_particles_measure': ('int', ('h', 'int', 'double*', )),
    'granula_particles_get_contacts': ('int', ('h', 'int64', 'int64', 'int64*', 'double*', )),
    'granula_particles_critical_timestep': ('int', ('h', 'double*', )),
    'granula_particles_get_box': ('int', ('h', 'double*', 'double*', 'int*', )),
    'granula_particles_get_timestep': ('int', ('h', 'double*', )),
    'granula_particles_get_gravity': ('int', ('h', 'double*', )),
    'granula_particles_context': ('h', ('h', )),
    'granula_grid_create': ('int', ('h', 'int64*', 'double*', 'double*', 'hp', )),
    'granula_grid_destroy': ('int', ('h', )),
    'granula_grid_set_fluid': ('int', ('h', 'double', 'double', )),
    'granula_grid_set_gravity': ('int', ('h', 'double*', )),
    'granula_grid_set_bc': ('int', ('h', 'int', 'int', 'double*', )),
    'granula_grid_set_turbulence': ('int', ('h', 'int', )),
    'granula_grid_set_timestep': ('int', ('h', 'double', )),
    'granula_grid_set_param': ('int', ('h', 'int', 'double', )),
    'granula_grid_get_param': ('int', ('h', 'int', 'double*', )),
    'granula_grid_step': ('int', ('h', 'int64', )),
    'granula_grid_get': ('int', ('h', 'int', 'double*', )),
    'granula_grid_set': ('int', ('h', 'int', 'double*', )),
    'granula_grid_measure': ('int', ('h', 'int', 'double*', )),
    'granula_grid_get_geometry': ('int', ('h', 'int64*', 'double*', 'double*', 'double*', )),
    'granula_grid_boundary_flux': ('int', ('h', 'int', 'double*', )),
    'granula_grid_get_fluid': ('int', ('h', 'double*', 'double*', )),
    'granula_grid_get_gravity': ('int', ('h', 'double*', )),
    'granula_grid_get_bc': ('int', ('h', 'int', 'int*', 'double*', )),
    'granula_drag_coefficient': ('int', ('h', 'int', 'double', 'double*', )),
    'granula_drag_particle': ('int', ('h', 'int', 'int', 'double', 'double', 'double', 'double', 'double', 'double*', )),
    'granula_coupler_create': ('int', ('h', 'h', 'h', 'hp', )),
    'granula_coupler_destroy': ('int', ('h', )),
    'granula_coupler_set_drag': ('int', ('h', 'int', )),
    'granula_coupler_set_cd': ('int', ('h', 'int', )),
    'granula_coupler_set_porosity': ('int', ('h', 'int', 'double', 'double', )),
    'granula_coupler_set_substeps': ('int', ('h', 'int', )),
    'granula_coupler_set_mode': ('int', ('h', 'int', )),
    'granula_coupler_set_fluid': ('int', ('h', 'double', 'double', )),
    'granula_coupler_set_periodic': ('int', ('h', 'int*', )),
    'granula_coupler_update': ('int', ('h', )),
    'granula_coupler_step': ('int', ('h', 'int64', )),
    'granula_coupler_diagnostics': ('int', ('h', 'int', 'double*', )),
    'granula_excess_pressure_field': ('int', ('h', 'double*', 'double', 'double*', )),
    'granula_measure_excess_pressure': ('int', ('h', 'double*', 'double', 'double*', 'double*', 'double', 'double*', )),
    'granula_psd_create_table': ('int', ('h', 'size', 'double*', 'double*', 'int', 'int64', 'hp', )),
    'granula_psd_create_uniform': ('int', ('h', 'double', 'double', 'int64', 'hp', )),
    'granula_psd_destroy': ('int', ('h', )),
    'granula_psd_seed': ('int', ('h', 'int64', )),
    'granula_psd_sample': ('int', ('h', 'size', 'double*', )),
    'granula_psd_cdf': ('int', ('h', 'double', 'int', 'double*', )),
    'granula_psd_range': ('int', ('h', 'double*', 'double*', )),
    'granula_psd_mean_volume': ('int', ('h', 'double*', )),
    'granula_pack_random': ('int', ('h', 'int64', 'double*', 'double*', 'int*', 'size', 'int', 'double', 'double*', 'double*', 'size*', 'double*', )),
    'granula_scene_add_floor': ('int', ('h', 'h', 'double*', 'double*', 'int*', 'double', 'int', 'int64*', 'int64*', )),
    'granula_scene_deposit': ('int', ('h', 'double', 'double', 'int64', 'double*', 'double*', 'double*', 'int*', )),
    'granula_triaxial_create': ('int', ('h', 'double*', 'double*', 'int', 'double', 'hp', )),
    'granula_triaxial_destroy': ('int', ('h', )),
    'granula_triaxial_set_servo': ('int', ('h', 'double', 'int64', 'double', )),
    'granula_triaxial_compress': ('int', ('h', 'double', 'double', 'double', 'int64', 'int*', )),
    'granula_triaxial_start_shear': ('int', ('h', 'double', 'double', )),
    'granula_triaxial_step': ('int', ('h', 'int64', )),
    'granula_triaxial_state': ('int', ('h', 'double*', )),
    'granula_triaxial_walls': ('int', ('h', 'int*', )),
    'granula_stress_from_contacts': ('int', ('h', 'size', 'double*', 'double*', 'double*', 'double*', )),
    'granula_measure_stress': ('int', ('h', 'double*', 'double*', 'double*', )),
    'granula_principal_values': ('int', ('h', 'double*', 'double*', 'double*', )),
    'granula_porosity_spheres': ('int', ('h', 'size', 'double*', 'double*', 'double*', 'double*', 'double*', 'double*', )),
    'granula_measure_porosity': ('int', ('h', 'double*', 'double*', 'double*', 'double*', )),
    'granula_measure_coordination': ('int', ('h', 'double*', 'double*', 'int', 'double*', 'int64*', )),
    'granula_measure_fluid_load': ('int', ('h', 'double', 'double*', 'double*', 'double*', )),
    'granula_front_position': ('int', ('h', 'size', 'double*', 'double*', 'int', 'double', 'double*', )),
    'granula_measure_front': ('int', ('h', 'int', 'double', 'double*', )),
    'granula_front_origin': ('int', ('h', 'size', 'double*', 'double*', 'double*', 'int', 'double', 'double', 'double', 'double*', 'size*', )),
    'granula_profile_from_contacts': ('int', ('h', 'size', 'int64*', 'double*', 'int', 'int', 'double', 'double', 'size', 'double*', )),
    'granula_measure_profile': ('int', ('h', 'int', 'int', 'double', 'double', 'size', 'double*', )),
    'granula_energies': ('int', ('h', 'size', 'double*', 'double*', 'double*', 'double*', 'double*', 'double*', 'double*', 'double', 'double*', )),
    'granula_measure_energies': ('int', ('h', 'double*', 'double*', 'double', 'double*', )),
    'granula_section_flux': ('int', ('h', 'size', 'double*', 'double*', 'double*', 'double*', 'double*', 'double*', 'int', 'double', 'int', 'double', 'double', 'size', 'double', 'double', 'double', 'double', 'double*', )),
    'granula_section_create': ('int', ('h', 'int', 'double', 'int', 'double', 'double', 'size', 'double', 'double', 'double', 'hp', )),
    'granula_section_destroy': ('int', ('h', )),
    'granula_section_sample': ('int', ('h', 'double*', )),
    'granula_vtk_create': ('int', ('h', 'hp', )),
    'granula_vtk_destroy': ('int', ('h', )),
    'granula_vtk_set_compression': ('int', ('h', 'int', )),
    'granula_vtk_write_particles': ('int', ('h', 'h', 'fn', 'vp', )),
    'granula_vtk_save_particles': ('int', ('h', 'h', 's', )),
    'granula_vtk_write_contacts': ('int', ('h', 'h', 'fn', 'vp', )),
    'granula_vtk_save_contacts': ('int', ('h', 'h', 's', )),
    'granula_vtk_write_grid': ('int', ('h', 'h', 'fn', 'vp', )),
    'granula_vtk_save_grid': ('int', ('h', 'h', 's', )),
    'granula_pvd_create': ('int', ('h', 'hp', )),
    'granula_pvd_destroy': ('int', ('h', )),
    'granula_pvd_add': ('int', ('h', 'double', 's', )),
    'granula_pvd_count': ('int', ('h', 'int64*', )),
    'granula_pvd_write': ('int', ('h', 'fn', 'vp', )),
    'granula_pvd_save': ('int', ('h', 's', )),
    'granula_grid_save': ('int', ('h', 'fn', 'vp', )),
    'granula_grid_load': ('int', ('h', 'fn', 'vp', )),
    'granula_grid_save_file': ('int', ('h', 's', )),
    'granula_grid_load_file': ('int', ('h', 's', )),
    'granula_particles_save': ('int', ('h', 'fn', 'vp', )),
    'granula_particles_load': ('int', ('h', 'fn', 'vp', )),
    'granula_particles_save_file': ('int', ('h', 's', )),
    'granula_particles_load_file': ('int', ('h', 's', )),
    'granula_coupler_save': ('int', ('h', 'fn', 'vp', )),
    'granula_coupler_load': ('int', ('h', 'fn', 'vp', )),
    'granula_coupler_save_file': ('int', ('h', 's', )),
    'granula_coupler_load_file': ('int', ('h', 's', )),
}
# ---- generated: end ----

HAVE_NUMPY = _np is not None


class GranulaError(Exception):
    """A granula call failed: .status (int), .name ('GRANULA_E_...'), .message."""

    def __init__(self, status, message=""):
        self.status = status
        self.name = STATUS_NAMES.get(status, "GRANULA_UNKNOWN")
        self.message = message
        super().__init__("%s: %s" % (self.name, message) if message else self.name)


# ---------------------------------------------------------------- library
def _find_library():
    env = os.environ.get("GRANULA_LIBRARY")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    staged = os.path.join(here, "..", "..", "build", "stage", "lib", "libgranula.so.%d" % VERSION_MAJOR)
    if os.path.exists(staged):
        return os.path.normpath(staged)
    found = ctypes.util.find_library("granula")
    if found:
        return found
    raise ImportError("granula: shared library not found (set GRANULA_LIBRARY, run `make stage`, "
                      "or install libgranula)")


_C = {
    "int": ctypes.c_int, "double": ctypes.c_double, "int64": ctypes.c_int64, "size": ctypes.c_size_t,
    "h": ctypes.c_void_p, "hp": ctypes.POINTER(ctypes.c_void_p), "fn": ctypes.c_void_p,
    "vp": ctypes.c_void_p, "s": ctypes.c_char_p, "buf": ctypes.c_char_p,
    "int*": ctypes.POINTER(ctypes.c_int), "double*": ctypes.POINTER(ctypes.c_double),
    "int64*": ctypes.POINTER(ctypes.c_int64), "size*": ctypes.POINTER(ctypes.c_size_t),
    "void": None,
}


def _load():
    lib = ctypes.CDLL(_find_library())
    for name, (ret, args) in _PROTOTYPES.items():
        f = getattr(lib, name, None)
        if f is None:
            continue  # a newer header than the library: calling it raises AttributeError
        f.restype = _C[ret]
        f.argtypes = [_C[a] for a in args]
    return lib


lib = _load()
LIBRARY_PATH = lib._name

WRITE_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t)
READ_FN = ctypes.CFUNCTYPE(ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t)
LOG_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p)


def version():
    """The linked library's version string."""
    return lib.granula_version_string().decode()


def strerror(status):
    return lib.granula_strerror(status).decode()


def status_name(status):
    return lib.granula_status_name(status).decode()


# ---------------------------------------------------------------- arrays
def _flatten(values):
    for v in values:
        if hasattr(v, "__iter__") and not isinstance(v, (str, bytes)):
            yield from _flatten(v)
        else:
            yield v


def _doubles(values, n_expected=None, what="values"):
    """(buffer to keep alive, double pointer, number of doubles) for values."""
    if _np is not None:
        a = _np.ascontiguousarray(values, dtype=_np.float64).ravel()
        if n_expected is not None and a.size != n_expected:
            raise ValueError("%s: %d numbers given, %d expected" % (what, a.size, n_expected))
        return a, a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), a.size
    flat = [float(x) for x in _flatten(values)]
    if n_expected is not None and len(flat) != n_expected:
        raise ValueError("%s: %d numbers given, %d expected" % (what, len(flat), n_expected))
    buf = (ctypes.c_double * max(len(flat), 1))(*flat)
    return buf, ctypes.cast(buf, ctypes.POINTER(ctypes.c_double)), len(flat)


def _ints(values, ctype):
    vals = [int(v) for v in _flatten(values)]
    buf = (ctype * max(len(vals), 1))(*vals)
    return buf, len(vals)


def _out_doubles(n, ncomp):
    """An output buffer for n items of ncomp doubles and a function giving the result."""
    if _np is not None:
        a = _np.empty((n, ncomp) if ncomp > 1 else (n,), dtype=_np.float64)
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), (lambda: a)
    buf = (ctypes.c_double * max(n * ncomp, 1))()

    def result():
        if ncomp == 1:
            return list(buf[:n])
        return [tuple(buf[i * ncomp:(i + 1) * ncomp]) for i in range(n)]
    return ctypes.cast(buf, ctypes.POINTER(ctypes.c_double)), result


def _out_int64(n, ncomp=1):
    if _np is not None:
        a = _np.empty((n, ncomp) if ncomp > 1 else (n,), dtype=_np.int64)
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), (lambda: a)
    buf = (ctypes.c_int64 * max(n * ncomp, 1))()

    def result():
        if ncomp == 1:
            return list(buf[:n])
        return [tuple(buf[i * ncomp:(i + 1) * ncomp]) for i in range(n)]
    return ctypes.cast(buf, ctypes.POINTER(ctypes.c_int64)), result


def _vec3(v, what):
    if len(v) != 3:
        raise ValueError("%s: 3 numbers expected" % what)
    return (ctypes.c_double * 3)(*[float(x) for x in v])


# ---------------------------------------------------------------- context
class Context:
    """A granula context (allocator, threads, log, last error)."""

    def __init__(self, threads=None):
        p = ctypes.c_void_p()
        st = lib.granula_ctx_create_(None, None, VERSION_NUMBER, ctypes.byref(p))
        if st != OK:
            raise GranulaError(st, "granula_ctx_create failed (library %s, module generated for %s)"
                               % (version(), VERSION_STRING))
        self._h = p.value
        self._log_cb = None
        self._children = []
        if threads is not None:
            self.set_threads(threads)

    def check(self, status):
        """Raise GranulaError with the context's message unless status is OK."""
        if status != OK:
            raise GranulaError(status, self.last_error()[1])
        return status

    def last_error(self):
        """(status, message) of the last failure on this context."""
        buf = ctypes.create_string_buffer(1024)
        st = lib.granula_ctx_last_error(self._h, buf, len(buf))
        return st, buf.value.decode(errors="replace")

    def clear_error(self):
        self.check(lib.granula_ctx_clear_error(self._h))

    def set_threads(self, n):
        self.check(lib.granula_ctx_set_threads(self._h, int(n)))

    @property
    def threads(self):
        n = ctypes.c_int()
        self.check(lib.granula_ctx_get_threads(self._h, ctypes.byref(n)))
        return n.value

    def memory(self):
        """(bytes in use, peak bytes) allocated through this context."""
        a, b = ctypes.c_int64(), ctypes.c_int64()
        self.check(lib.granula_ctx_memory(self._h, ctypes.byref(a), ctypes.byref(b)))
        return a.value, b.value

    def set_log(self, fn, min_level=LOG_INFO):
        """Route messages of level >= min_level to fn(level, message); None disables."""
        if fn is None:
            self._log_cb = None
            self.check(lib.granula_ctx_set_log(self._h, LOG_NONE, None, None))
            return
        cb = LOG_FN(lambda _u, level, msg: fn(level, msg.decode(errors="replace")))
        self.check(lib.granula_ctx_set_log(self._h, int(min_level), ctypes.cast(cb, ctypes.c_void_p), None))
        self._log_cb = cb  # keep the trampoline alive

    def close(self):
        """Destroy the context (and first every handle made through this binding)."""
        if self._h is None:
            return
        for child in reversed(self._children):
            child.close()
        self._children = []
        self.check(lib.granula_ctx_destroy(self._h))
        self._h = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 -- never raise from a finalizer
            pass


class _Handle:
    _destroy = None

    def __init__(self, ctx, create):
        if ctx._h is None:
            raise ValueError("context is closed")
        self.ctx = ctx
        p = ctypes.c_void_p()
        ctx.check(create(ctx._h, ctypes.byref(p)))
        self._h = p.value
        ctx._children.append(self)

    def _check(self, status):
        return self.ctx.check(status)

    def close(self):
        if self._h is not None:
            self._check(type(self)._destroy(self._h))
            self._h = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Sink:
    """A write callback appending to a Python stream (or collecting bytes)."""

    def __init__(self, stream=None):
        self.stream = stream
        self.parts = []
        self.error = None
        self.fn = WRITE_FN(self._write)

    def _write(self, _user, data, n):
        try:
            chunk = ctypes.string_at(data, n)
            if self.stream is None:
                self.parts.append(chunk)
            else:
                self.stream.write(chunk)
            return 0
        except Exception as e:  # noqa: BLE001 -- reported to C as a failed write, re-raised after
            self.error = e
            return 1

    def ptr(self):
        return ctypes.cast(self.fn, ctypes.c_void_p)

    def finish(self, ctx, status):
        if self.error is not None:
            raise self.error
        ctx.check(status)
        return b"".join(self.parts) if self.stream is None else None


# ---------------------------------------------------------------- particles
class Particles(_Handle):
    """The DEM particle system (granula_particles_*)."""

    _destroy = staticmethod(lambda h: lib.granula_particles_destroy(h))

    def __init__(self, ctx):
        super().__init__(ctx, lib.granula_particles_create)

    def set_timestep(self, dt):
        self._check(lib.granula_particles_set_timestep(self._h, float(dt)))

    def set_gravity(self, g):
        self._check(lib.granula_particles_set_gravity(self._h, _vec3(g, "gravity")))

    def set_box(self, lo, hi, periodic=(0, 0, 0)):
        per = (ctypes.c_int * 3)(*[int(bool(p)) for p in periodic])
        self._check(lib.granula_particles_set_box(self._h, _vec3(lo, "lo"), _vec3(hi, "hi"), per))

    def set_contact_law(self, law):
        self._check(lib.granula_particles_set_contact_law(self._h, int(law)))

    def add_material(self, **props):
        """A new material; keyword arguments set properties by key name,
        e.g. add_material(density=2650, kn=1e5, friction=0.5)."""
        m = ctypes.c_int()
        self._check(lib.granula_particles_add_material(self._h, ctypes.byref(m)))
        for key, value in props.items():
            self.set_material(m.value, key, value)
        return m.value

    @staticmethod
    def _key(key):
        if isinstance(key, str):
            return globals()["MAT_" + key.upper()]
        return int(key)

    def set_material(self, mat, key, value):
        self._check(lib.granula_particles_set_material(self._h, int(mat), self._key(key), float(value)))

    def get_material(self, mat, key):
        v = ctypes.c_double()
        self._check(lib.granula_particles_get_material(self._h, int(mat), self._key(key), ctypes.byref(v)))
        return v.value

    def set_pair(self, mat_a, mat_b, key, value):
        self._check(lib.granula_particles_set_pair(self._h, int(mat_a), int(mat_b), self._key(key), float(value)))

    def add(self, pos, radius, mat=0, vel=None):
        """Add particles; pos (n, 3), radius (n,) or a number, mat (n,) or an
        int, vel (n, 3) or None.  Returns the new ids."""
        pbuf, pptr, npos = _doubles(pos, what="pos")
        if npos % 3:
            raise ValueError("pos: %d numbers is not a multiple of 3" % npos)
        n = npos // 3
        if isinstance(radius, (int, float)):
            radius = [radius] * n
        rbuf, rptr, _ = _doubles(radius, n, "radius")
        if isinstance(mat, int):
            mat = [mat] * n
        mbuf, nm = _ints(mat, ctypes.c_int)
        if nm != n:
            raise ValueError("mat: %d values for %d particles" % (nm, n))
        vptr = None
        if vel is not None:
            vbuf, vptr, _ = _doubles(vel, 3 * n, "vel")
        ids_ptr, ids = _out_int64(n)
        self._check(lib.granula_particles_add(self._h, n, pptr, vptr, rptr, mbuf, ids_ptr))
        return ids()

    def remove(self, ids):
        buf, n = _ints(ids, ctypes.c_int64)
        self._check(lib.granula_particles_remove(self._h, n, buf))

    def set_fixed(self, ids, fixed=True):
        buf, n = _ints(ids, ctypes.c_int64)
        self._check(lib.granula_particles_set_fixed(self._h, n, buf, int(bool(fixed))))

    def add_wall(self, point, normal, mat=0):
        w = ctypes.c_int()
        self._check(lib.granula_particles_add_wall(self._h, _vec3(point, "point"), _vec3(normal, "normal"),
                                                   int(mat), ctypes.byref(w)))
        return w.value

    def wall_set_velocity(self, wall, v):
        self._check(lib.granula_particles_wall_set_velocity(self._h, int(wall), _vec3(v, "velocity")))

    def wall_remove(self, wall):
        self._check(lib.granula_particles_wall_remove(self._h, int(wall)))

    def wall_force(self, wall):
        f = (ctypes.c_double * 3)()
        self._check(lib.granula_particles_wall_force(self._h, int(wall), f))
        return tuple(f)

    def step(self, nsteps=1):
        self._check(lib.granula_particles_step(self._h, int(nsteps)))

    def __len__(self):
        n = ctypes.c_int64()
        self._check(lib.granula_particles_count(self._h, ctypes.byref(n)))
        return n.value

    count = property(__len__)

    @staticmethod
    def _field(field):
        if isinstance(field, str):
            field = globals()["P_" + field.upper()]
        return int(field), PARTICLE_FIELD_COMPONENTS.get(int(field), 1)

    def get(self, field, first=0, count=None):
        """A field (GRANULA_P_* value or name like 'velocity') of particles
        first .. first+count-1 in ascending id order."""
        field, ncomp = self._field(field)
        if count is None:
            count = len(self) - first
        ptr, res = _out_doubles(count, ncomp)
        self._check(lib.granula_particles_get(self._h, field, int(first), int(count), ptr))
        return res()

    def set(self, field, values, first=0):
        field, ncomp = self._field(field)
        buf, ptr, total = _doubles(values)
        if total % ncomp:
            raise ValueError("%d numbers is not a multiple of %d" % (total, ncomp))
        self._check(lib.granula_particles_set(self._h, field, int(first), total // ncomp, ptr))

    def ids(self, first=0, count=None):
        if count is None:
            count = len(self) - first
        ptr, res = _out_int64(count)
        self._check(lib.granula_particles_get_ids(self._h, int(first), int(count), ptr))
        return res()

    def measure(self, quantity):
        """A GRANULA_M_* measure (or its name, e.g. 'kinetic_translational');
        a float, or a 3-tuple for the momentum."""
        if isinstance(quantity, str):
            quantity = globals()["M_" + quantity.upper()]
        ncomp = PARTICLE_MEASURE_COMPONENTS.get(int(quantity), 1)
        out = (ctypes.c_double * max(ncomp, 3))()
        self._check(lib.granula_particles_measure(self._h, int(quantity), out))
        return out[0] if ncomp == 1 else tuple(out[:ncomp])

    def contacts(self):
        """(ids (m, 2) int64, data (m, CONTACT_DATA) float64) of the last step."""
        m = int(self.measure(M_CONTACTS))
        iptr, ids = _out_int64(m, 2)
        dptr, data = _out_doubles(m, CONTACT_DATA)
        if m:
            self._check(lib.granula_particles_get_contacts(self._h, 0, m, iptr, dptr))
        return ids(), data()

    def critical_timestep(self):
        dt = ctypes.c_double()
        self._check(lib.granula_particles_critical_timestep(self._h, ctypes.byref(dt)))
        return dt.value


# ---------------------------------------------------------------- grid
class Grid(_Handle):
    """The fluid grid (granula_grid_*): n cells per axis covering [lo, hi]."""

    _destroy = staticmethod(lambda h: lib.granula_grid_destroy(h))

    def __init__(self, ctx, n, lo, hi):
        if ctx._h is None:
            raise ValueError("context is closed")
        self.ctx = ctx
        p = ctypes.c_void_p()
        nn = (ctypes.c_int64 * 3)(*[int(x) for x in n])
        ctx.check(lib.granula_grid_create(ctx._h, nn, _vec3(lo, "lo"), _vec3(hi, "hi"), ctypes.byref(p)))
        self._h = p.value
        ctx._children.append(self)

    def geometry(self):
        """(n, lo, hi, h): cells per axis, box corners, cell sizes."""
        n = (ctypes.c_int64 * 3)()
        lo, hi, h = (ctypes.c_double * 3)(), (ctypes.c_double * 3)(), (ctypes.c_double * 3)()
        self._check(lib.granula_grid_get_geometry(self._h, n, lo, hi, h))
        return tuple(n), tuple(lo), tuple(hi), tuple(h)

    @property
    def ncells(self):
        n = self.geometry()[0]
        return n[0] * n[1] * n[2]

    def set_fluid(self, density, viscosity):
        self._check(lib.granula_grid_set_fluid(self._h, float(density), float(viscosity)))

    def set_gravity(self, g):
        self._check(lib.granula_grid_set_gravity(self._h, _vec3(g, "gravity")))

    def set_bc(self, face, bc_type, value=None):
        self._check(lib.granula_grid_set_bc(self._h, int(face), int(bc_type),
                                            None if value is None else _vec3(value, "value")))

    def set_turbulence(self, model):
        self._check(lib.granula_grid_set_turbulence(self._h, int(model)))

    def set_timestep(self, dt):
        self._check(lib.granula_grid_set_timestep(self._h, float(dt)))

    def step(self, nsteps=1):
        self._check(lib.granula_grid_step(self._h, int(nsteps)))

    @staticmethod
    def _field(field):
        if isinstance(field, str):
            field = globals()["G_" + field.upper()]
        return int(field), GRID_FIELD_COMPONENTS.get(int(field), 1)

    def get(self, field):
        """A whole cell field (x fastest): (ncells, 3) or (ncells,)."""
        field, ncomp = self._field(field)
        ptr, res = _out_doubles(self.ncells, ncomp)
        self._check(lib.granula_grid_get(self._h, field, ptr))
        return res()

    def set(self, field, values):
        field, ncomp = self._field(field)
        buf, ptr, total = _doubles(values, self.ncells * ncomp, "values")
        self._check(lib.granula_grid_set(self._h, field, ptr))

    def measure(self, quantity):
        if isinstance(quantity, str):
            quantity = globals()["GM_" + quantity.upper()]
        ncomp = GRID_MEASURE_COMPONENTS.get(int(quantity), 1)
        out = (ctypes.c_double * max(ncomp, 3))()
        self._check(lib.granula_grid_measure(self._h, int(quantity), out))
        return out[0] if ncomp == 1 else tuple(out[:ncomp])


# ---------------------------------------------------------------- coupler
class _Source:
    """A read callback serving bytes (granula_read_fn)."""

    def __init__(self, data):
        self.data = memoryview(bytes(data))
        self.pos = 0
        self.fn = READ_FN(self._read)

    def _read(self, _user, buf, n):
        m = min(n, len(self.data) - self.pos)
        ctypes.memmove(buf, bytes(self.data[self.pos:self.pos + m]), m)
        self.pos += m
        return m

    def ptr(self):
        return ctypes.cast(self.fn, ctypes.c_void_p)


class Coupler(_Handle):
    """The DEM-CFD coupler (granula_coupler_*) of a particle system and a grid.

    Both are borrowed, not copied: the coupler keeps references to them, and
    the C library refuses to destroy them while it lives (close the coupler
    first; closing the context closes its handles newest first, which does)."""

    _destroy = staticmethod(lambda h: lib.granula_coupler_destroy(h))

    def __init__(self, ctx, particles, grid):
        if ctx._h is None:
            raise ValueError("context is closed")
        self.ctx = ctx
        self.particles, self.grid = particles, grid
        p = ctypes.c_void_p()
        ctx.check(lib.granula_coupler_create(ctx._h, particles._h, grid._h, ctypes.byref(p)))
        self._h = p.value
        ctx._children.append(self)

    def set_drag(self, model):
        """GRANULA_DRAG_* (granula.DRAG_DIFELICE, ...)."""
        self._check(lib.granula_coupler_set_drag(self._h, int(model)))

    def set_cd(self, law):
        """GRANULA_CD_* drag-coefficient law."""
        self._check(lib.granula_coupler_set_cd(self._h, int(law)))

    def set_porosity(self, method=None, smoothing_length=0.0, min_porosity=0.05):
        """Porosity method (default overlap), smoothing length (m), lower clamp."""
        method = POROSITY_OVERLAP if method is None else int(method)
        self._check(lib.granula_coupler_set_porosity(self._h, method, float(smoothing_length), float(min_porosity)))

    def set_substeps(self, k):
        self._check(lib.granula_coupler_set_substeps(self._h, int(k)))

    def set_mode(self, mode):
        """COUPLE_SEQUENTIAL or COUPLE_CONCURRENT."""
        self._check(lib.granula_coupler_set_mode(self._h, int(mode)))

    def set_fluid(self, density, viscosity):
        """Deprecated no-op (the coupler takes the fluid from the grid); arguments checked."""
        self._check(lib.granula_coupler_set_fluid(self._h, float(density), float(viscosity)))

    def set_periodic(self, periodic):
        """Deprecated no-op (the periodic axes are the particle box's and the grid's)."""
        self._check(lib.granula_coupler_set_periodic(self._h, (ctypes.c_int * 3)(*[int(bool(x)) for x in periodic])))

    def update(self):
        self._check(lib.granula_coupler_update(self._h))

    def step(self, nexchanges=1):
        """Advance nexchanges exchanges (substeps DEM steps and one fluid step each)."""
        self._check(lib.granula_coupler_step(self._h, int(nexchanges)))

    def diagnostics(self, quantity):
        """A GRANULA_CDIAG_* diagnostic (constant or lower-case name): a float, or a tuple."""
        if isinstance(quantity, str):
            quantity = globals()["CDIAG_" + quantity.upper()]
        ncomp = COUPLER_DIAG_COMPONENTS.get(int(quantity), 1)
        out = (ctypes.c_double * 3)()
        self._check(lib.granula_coupler_diagnostics(self._h, int(quantity), out))
        return out[0] if ncomp == 1 else tuple(out[:ncomp])

    def save(self, path):
        """Coupled checkpoint (coupler, its particles and its grid) to a file."""
        self._check(lib.granula_coupler_save_file(self._h, os.fsencode(path)))

    def load(self, path):
        """Restart the coupler and both borrowed handles from a file."""
        self._check(lib.granula_coupler_load_file(self._h, os.fsencode(path)))

    def dumps(self):
        """The coupled checkpoint as bytes."""
        sink = _Sink()
        st = lib.granula_coupler_save(self._h, sink.ptr(), None)
        return sink.finish(self.ctx, st)

    def loads(self, data):
        """Restart from a checkpoint held in bytes (as dumps() gives)."""
        src = _Source(data)
        self._check(lib.granula_coupler_load(self._h, src.ptr(), None))


# ---------------------------------------------------------------- output
class VtkWriter(_Handle):
    """VTK XML writer (granula_vtk_*): .vtp particles and contacts, .vti grid."""

    _destroy = staticmethod(lambda h: lib.granula_vtk_destroy(h))

    def __init__(self, ctx, compression=None):
        super().__init__(ctx, lib.granula_vtk_create)
        if compression is not None:
            self.set_compression(compression)

    def set_compression(self, level):
        self._check(lib.granula_vtk_set_compression(self._h, int(level)))

    def save_particles(self, ps, path):
        self._check(lib.granula_vtk_save_particles(self._h, ps._h, os.fsencode(path)))

    def save_contacts(self, ps, path):
        self._check(lib.granula_vtk_save_contacts(self._h, ps._h, os.fsencode(path)))

    def write_particles(self, ps, stream=None):
        """Stream the .vtp to stream.write (or return it as bytes)."""
        s = _Sink(stream)
        return s.finish(self.ctx, lib.granula_vtk_write_particles(self._h, ps._h, s.ptr(), None))

    def write_contacts(self, ps, stream=None):
        s = _Sink(stream)
        return s.finish(self.ctx, lib.granula_vtk_write_contacts(self._h, ps._h, s.ptr(), None))

    def save_grid(self, grid, path):
        self._check(lib.granula_vtk_save_grid(self._h, grid._h, os.fsencode(path)))

    def write_grid(self, grid, stream=None):
        s = _Sink(stream)
        return s.finish(self.ctx, lib.granula_vtk_write_grid(self._h, grid._h, s.ptr(), None))


class Pvd(_Handle):
    """A ParaView .pvd collection: add(time, file) per frame, then save(path)."""

    _destroy = staticmethod(lambda h: lib.granula_pvd_destroy(h))

    def __init__(self, ctx):
        super().__init__(ctx, lib.granula_pvd_create)

    def add(self, time, file):
        self._check(lib.granula_pvd_add(self._h, float(time), os.fsencode(file)))

    def __len__(self):
        n = ctypes.c_int64()
        self._check(lib.granula_pvd_count(self._h, ctypes.byref(n)))
        return n.value

    def save(self, path):
        self._check(lib.granula_pvd_save(self._h, os.fsencode(path)))

    def write(self, stream=None):
        s = _Sink(stream)
        return s.finish(self.ctx, lib.granula_pvd_write(self._h, s.ptr(), None))
