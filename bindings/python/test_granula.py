#!/usr/bin/env python3
"""Test of the ctypes binding (run by make check, with and without NumPy).

    /usr/bin/python3 bindings/python/test_granula.py [granula.h]

Checks the generated constants against the linked library, errors as
exceptions with the library's message, the log callback, and the particle
and output wrappers (values compared bit for bit with the C getters: the
binding copies, it computes nothing).
"""
import contextlib
import io
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import granula  # noqa: E402

failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def raises(status, fn, *args, **kw):
    try:
        fn(*args, **kw)
    except granula.GranulaError as e:
        return e.status == status and e.message != "" or (e.status == status)
    return False


np = None
if granula.HAVE_NUMPY:
    import numpy as np


def as_list(a):
    return a.tolist() if hasattr(a, "tolist") else [list(x) if isinstance(x, tuple) else x for x in a]


def core():
    expect(granula.version() == granula.VERSION_STRING, "version string matches the module's header")
    expect(granula.lib.granula_version_number() == granula.VERSION_NUMBER, "version number")
    for code, name in granula.STATUS_NAMES.items():
        expect(granula.status_name(code) == name, "status name of %d" % code)
    expect(granula.strerror(granula.E_NOMEM) == "out of memory", "strerror")
    with granula.Context() as ctx:
        expect(ctx.last_error() == (granula.OK, ""), "no error at start")
        try:
            ctx.set_threads(-5)
            expect(False, "set_threads(-5) raises")
        except granula.GranulaError as e:
            expect(e.status == granula.E_INVALID, "E_INVALID status")
            expect(e.name == "GRANULA_E_INVALID", "status name on the exception")
            expect("granula_ctx_set_threads" in e.message and "-5" in e.message, "message from the library: " + e.message)
        ctx.clear_error()
        ctx.set_threads(2)
        expect(ctx.threads == 2, "threads")
        logged = []
        ctx.set_log(lambda level, msg: logged.append((level, msg)), granula.LOG_DEBUG)
        try:
            ctx.set_threads(4096)
        except granula.GranulaError:
            pass
        expect(any(lvl == granula.LOG_ERROR and "4096" in m for lvl, m in logged), "log callback got the error")
        ctx.set_log(None)
        inuse, peak = ctx.memory()
        expect(peak >= inuse >= 0, "memory accounting")


def particles():
    with granula.Context() as ctx:
        ps = granula.Particles(ctx)
        mat = ps.add_material(density=2650.0, kn=1.0e5, ks=0.5e5, friction=0.5)
        expect(ps.get_material(mat, "density") == 2650.0, "material property round trip")
        ps.set_timestep(1e-6)
        ps.set_gravity((0.0, 0.0, -9.81))
        pos = [[0.002 * (i % 8), 0.002 * ((i // 8) % 8), 0.002 * (i // 64) + 1e-6 * i] for i in range(200)]
        vel = [[0.01 * ((i * 7) % 5 - 2), 0.0, 0.003 * (i % 3)] for i in range(200)]
        if np is not None:
            pos, vel = np.array(pos), np.array(vel)
        ids = ps.add(pos, 0.00101, mat, vel=vel)
        expect(as_list(ids) == list(range(200)), "ids 0..199")
        expect(len(ps) == 200, "count")
        expect(as_list(ps.get("position")) == as_list(pos), "positions copied exactly")
        expect(as_list(ps.get(granula.P_VELOCITY)) == as_list(vel), "velocities copied exactly")
        if np is not None:
            expect(ps.get("position").shape == (200, 3) and ps.get("radius").shape == (200,), "numpy shapes")
        ps.step(5)
        expect(abs(ps.measure("time") - 5e-6) < 1e-18, "time after 5 steps")
        mom = ps.measure(granula.M_MOMENTUM)
        expect(isinstance(mom, tuple) and len(mom) == 3, "momentum is a 3-tuple")
        # set/get round trip on a slice
        newv = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
        ps.set("velocity", newv, first=10)
        expect(as_list(ps.get("velocity", 10, 2)) == newv, "set/get slice")
        cids, cdata = ps.contacts()
        expect(len(cids) == int(ps.measure("contacts")), "contact list length")
        expect(raises(granula.E_INVALID, ps.set_timestep, -1.0), "negative dt raises E_INVALID")
        expect(raises(granula.E_INVALID, ps.get, "position", 190, 20), "out-of-range get raises")
        expect(ps.critical_timestep() > 0, "critical timestep")

        # output through the binding: callback bytes == saved file
        vtk = granula.VtkWriter(ctx, compression=1)
        data = vtk.write_particles(ps)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "p.vtp")
            vtk.save_particles(ps, path)
            with open(path, "rb") as f:
                expect(f.read() == data, "save_particles == write_particles")
            pvd = granula.Pvd(ctx)
            pvd.add(ps.measure("time"), "p.vtp")
            pvd.save(os.path.join(d, "p.pvd"))
            expect(len(pvd) == 1, "pvd entries")
            expect(raises(granula.E_IO, vtk.save_particles, ps, os.path.join(d, "missing", "x.vtp")),
                   "save into a missing directory raises E_IO")

        class Broken:
            def write(self, b):
                raise OSError("disk full")
        try:
            vtk.write_particles(ps, Broken())
            expect(False, "a failing stream raises")
        except OSError as e:
            expect("disk full" in str(e), "the stream's own exception is re-raised")
        # closing the context closes its handles
    expect(ps._h is None and vtk._h is None, "context close destroyed the handles")


def settling_scene(ctx, mode):
    """A sphere (D = 2 mm, 2650 kg/m^3) settling in water in a 3 x 3 x 16 column
    with an open top (Zhao thesis Ch. 6.2.1, as in test_coupler.c)."""
    ps = granula.Particles(ctx)
    mat = ps.add_material(density=2650.0, kn=10.0, ks=9.0)
    ps.set_timestep(1e-5)
    ps.set_gravity((0.0, 0.0, -9.81))
    ps.set_box((0.0, 0.0, 0.0), (0.045, 0.045, 0.24))
    ps.add([[0.0225, 0.0225, 0.2]], 1e-3, mat)
    g = granula.Grid(ctx, (3, 3, 16), (0.0, 0.0, 0.0), (0.045, 0.045, 0.24))
    g.set_fluid(1000.0, 1e-3)
    g.set_gravity((0.0, 0.0, -9.81))
    g.set_bc(5, granula.BC_PRESSURE, (0.0, 0.0, 0.0))
    c = granula.Coupler(ctx, ps, g)
    c.set_fluid(1000.0, 1e-3)
    c.set_substeps(10)
    c.set_mode(mode)
    return ps, g, c


def bits(*arrays):
    """Every double as its exact hex form (distinguishes -0.0, compares NaNs)."""
    out = []
    for a in arrays:
        if isinstance(a, float):
            out.append(a.hex())
            continue
        for x in as_list(a):
            out.extend(float(y).hex() for y in (x if isinstance(x, (list, tuple)) else [x]))
    return out


def coupled_state(ps, g, c):
    return bits(ps.get("position"), ps.get("velocity"), ps.get("drag_velocity"), ps.get("fluid_force"),
                g.get("velocity"), g.get("pressure"), g.get("porosity"), c.diagnostics("time"),
                c.diagnostics("exchanges"), list(c.diagnostics("pending_momentum")), list(c.diagnostics("reynolds_range")))


def coupler():
    """Coupler wrapper: N exchanges == N/2, dumps(), loads() into fresh handles,
    N/2 (bit for bit, both modes); a file round trip; a bad stream raises
    E_FORMAT and leaves the target as it was."""
    n = 60
    for mode in (granula.COUPLE_SEQUENTIAL, granula.COUPLE_CONCURRENT):
        with granula.Context() as ctx:
            ps, g, c = settling_scene(ctx, mode)
            c.step(n)
            ref = coupled_state(ps, g, c)
            v = ps.get("velocity")
            expect(as_list(v)[0][2] < -0.01, "the sphere settles (v_z %r)" % (as_list(v)[0][2],))
            ps2, g2, c2 = settling_scene(ctx, mode)
            c2.step(n // 2)
            blob = c2.dumps()
            expect(blob[:8] == b"GRNLCKPT" and blob[12] == 3, "a kind-3 checkpoint")
            ps3 = granula.Particles(ctx)
            g3 = granula.Grid(ctx, (3, 3, 16), (0.0, 0.0, 0.0), (0.045, 0.045, 0.24))
            c3 = granula.Coupler(ctx, ps3, g3)
            expect(raises(granula.E_FORMAT, c3.loads, blob[:len(blob) // 2]), "a truncated stream raises E_FORMAT")
            expect(len(ps3) == 0, "a refused load leaves the particles untouched")
            expect(raises(granula.E_STATE, lib_load_particles, ps3), "a borrowed particle system refuses its own load")
            c3.loads(blob)
            c3.step(n - n // 2)
            expect(coupled_state(ps3, g3, c3) == ref, "mode %d: restart through bytes is bitwise" % mode)
            with tempfile.TemporaryDirectory() as d:
                path = os.path.join(d, "run.ckpt")
                c.save(path)
                ps4 = granula.Particles(ctx)
                g4 = granula.Grid(ctx, (3, 3, 16), (0.0, 0.0, 0.0), (0.045, 0.045, 0.24))
                c4 = granula.Coupler(ctx, ps4, g4)
                c4.load(path)
                expect(coupled_state(ps4, g4, c4) == ref, "mode %d: file round trip is bitwise" % mode)
                expect(raises(granula.E_IO, c4.load, os.path.join(d, "missing.ckpt")), "a missing file raises E_IO")
    # the context closed the couplers before their particles and grids


def lib_load_particles(ps):
    """granula_particles_load on a handle (a coupler borrows it: refused)."""
    src = granula._Source(b"")
    ps._check(granula.lib.granula_particles_load(ps._h, src.ptr(), None))


def library_lookup():
    env = dict(os.environ, GRANULA_LIBRARY="/nonexistent/libgranula.so")
    r = subprocess.run([sys.executable, "-c", "import granula"], cwd=HERE, env=env, capture_output=True, text=True)
    expect(r.returncode != 0 and "nonexistent" in r.stderr, "GRANULA_LIBRARY is honoured")


def docs_examples():
    """Run the ```python blocks of docs/python.md, in order, in one namespace."""
    doc = os.path.join(HERE, "..", "..", "docs", "python.md")
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    expect(len(blocks) >= 2, "docs/python.md has examples")
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as d:
        os.chdir(d)
        try:
            ns = {}
            for k, b in enumerate(blocks):
                try:
                    with contextlib.redirect_stdout(io.StringIO()):
                        exec(compile(b, "docs/python.md block %d" % (k + 1), "exec"), ns)
                except Exception as e:  # noqa: BLE001 -- reported as a failure
                    expect(False, "docs/python.md block %d raised %r" % (k + 1, e))
            expect(os.path.exists("frame_0001.vtp"), "the docs example wrote its frame")
        finally:
            os.chdir(cwd)


core()
particles()
coupler()
docs_examples()
if not os.environ.get("GRANULA_PY_NO_NUMPY"):
    library_lookup()
mode = "NumPy %s" % np.__version__ if np is not None else "no NumPy"
if failures:
    print("test_granula.py (%s): %d FAILED" % (mode, len(failures)))
    sys.exit(1)
print("test_granula.py (%s, %s): all passed" % (mode, granula.LIBRARY_PATH))
