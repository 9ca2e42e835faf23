#!/usr/bin/env python3
"""Read granula's VTK XML output back with VTK's own readers and compare.

    /usr/bin/python3 bindings/python/test_vtk.py      (Debian's python3-vtk9)

Particles (.vtp), contacts (.vtp lines), the fluid grid (.vti, when the
library has it) and the .pvd collection are written through the ctypes
binding, read with vtkXMLPolyDataReader / vtkXMLImageDataReader, and every
array is compared with the library's getters exactly (tolerance 0: the
writer copies doubles; |F_n| is recomputed with the same expression), for
zlib compression (levels 1 and 9) and for uncompressed binary.
"""
import os
import sys
import tempfile
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import granula  # noqa: E402
import numpy as np  # noqa: E402
from vtkmodules.vtkCommonCore import vtkVersion  # noqa: E402
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPolyDataReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    ok = a.shape == b.shape and a.dtype.kind == b.dtype.kind and np.array_equal(a, b)
    expect(ok, "%s: VTK read %s %s, library has %s %s" % (what, a.dtype, a.shape, b.dtype, b.shape))
    return ok


def read(cls, path):
    r = cls()
    r.SetFileName(path)
    r.Update()
    expect(r.GetErrorCode() == 0, "%s: reader error %d" % (path, r.GetErrorCode()))
    return r.GetOutput()


def arr(data, name):
    a = data.GetArray(name)
    expect(a is not None, "array %s present" % name)
    return vtk_to_numpy(a) if a is not None else None


def scene(ctx, n=2500):
    ps = granula.Particles(ctx)
    mat = ps.add_material(density=2650.0, kn=1.0e5, ks=0.5e5, friction=0.5)
    mat2 = ps.add_material(density=1000.0, kn=1.0e5, ks=0.5e5, friction=0.3)
    ps.set_timestep(1e-6)
    ps.set_gravity((0.0, 0.0, -9.81))
    rng = np.random.default_rng(7)
    i = np.arange(n)
    pos = np.stack([0.002 * (i % 16), 0.002 * ((i // 16) % 16), 0.002 * (i // 256)], axis=1)
    pos += 1e-5 * rng.random((n, 3))
    vel = 0.1 * (rng.random((n, 3)) - 0.5)
    radius = 0.00101 + 2e-6 * (i % 7)
    mats = np.where(i % 3 == 0, mat2, mat)
    ps.add(pos, radius, mats.tolist(), vel=vel)
    ps.add_wall((0.0, 0.0, -0.0008), (0.0, 0.0, 1.0), mat)  # the bottom layer touches it: wall contacts
    ps.set_fixed([0, 5, 17])
    ps.step(3)
    return ps


def check_particles(ps, path):
    out = read(vtkXMLPolyDataReader, path)
    n = len(ps)
    expect(out.GetNumberOfPoints() == n and out.GetNumberOfVerts() == n, "%s: %d points and vertices" % (path, n))
    same(vtk_to_numpy(out.GetPoints().GetData()), ps.get("position"), "Points")
    pd = out.GetPointData()
    same(arr(pd, "id"), ps.ids(), "id")
    for name in ("radius", "velocity", "omega", "force", "fluid_force"):
        same(arr(pd, name), ps.get(name), name)
    same(arr(pd, "material"), ps.get("material").astype(np.int32), "material")
    same(arr(pd, "coordination"), ps.get("coordination").astype(np.int32), "coordination")
    same(arr(pd, "fixed"), ps.get("fixed").astype(np.uint8), "fixed")
    same(arr(out.GetFieldData(), "TimeValue"), [ps.measure("time")], "TimeValue")
    expect(int(arr(pd, "fixed").sum()) == 3, "three fixed particles")


def check_contacts(ps, path, min_contacts=100):
    out = read(vtkXMLPolyDataReader, path)
    ids, data = ps.contacts()
    m = len(ids)
    expect(m >= min_contacts, "the scene has contacts (%d)" % m)
    expect(out.GetNumberOfLines() == m and out.GetNumberOfPoints() == 2 * m, "%s: %d lines" % (path, m))
    cd = out.GetCellData()
    same(arr(cd, "ids"), ids, "contact ids")
    if min_contacts > 1:
        expect((ids[:, 1] < 0).any(), "wall contacts present (id_j = -1 - wall)")
    same(arr(cd, "normal_force"), data[:, 6:9], "normal_force")
    same(arr(cd, "tangential_force"), data[:, 9:12], "tangential_force")
    same(arr(cd, "contact_point"), data[:, 0:3], "contact_point")
    fn = data[:, 6:9]
    same(arr(cd, "normal_force_magnitude"), np.sqrt(fn[:, 0] * fn[:, 0] + fn[:, 1] * fn[:, 1] + fn[:, 2] * fn[:, 2]),
         "normal_force_magnitude")
    # line c joins the centre of i to the centre of i plus the branch vector
    pos, pid = ps.get("position"), ps.ids()
    rank = np.searchsorted(pid, ids[:, 0])
    pts = vtk_to_numpy(out.GetPoints().GetData())
    same(pts[0::2], pos[rank], "line start = centre of i")
    same(pts[1::2], pos[rank] + data[:, 3:6], "line end = centre of i + branch")
    lines = vtk_to_numpy(out.GetLines().GetConnectivityArray())
    same(lines, np.arange(2 * m, dtype=lines.dtype), "line connectivity")


def check_grid(ctx, vtk, d):
    if not hasattr(granula, "Grid") or not hasattr(granula.lib, "granula_vtk_write_grid"):
        print("grid: not in this library, skipped")
        return False
    g = granula.Grid(ctx, (5, 4, 3), (0.0, -1.0, 0.5), (1.0, 1.0, 2.0))
    ncell = 5 * 4 * 3
    rng = np.random.default_rng(3)
    g.set("porosity", 0.4 + 0.5 * rng.random(ncell))
    g.set("velocity", rng.random((ncell, 3)) - 0.5)
    g.set_gravity((0.0, 0.0, -9.81))
    g.set_timestep(1e-3)
    g.step(2)  # a projected velocity and a hydrostatic-plus-dynamic pressure
    for turbulent in (False, True):
        if turbulent:
            try:
                g.set_turbulence(granula.TURB_K_EPSILON)
            except granula.GranulaError as e:
                if e.status != granula.E_UNSUPPORTED:
                    raise
                print("grid: k-epsilon not in this library, turbulent fields skipped")
                break
        path = os.path.join(d, "g%d.vti" % turbulent)
        vtk.save_grid(g, path)
        out = read(vtkXMLImageDataReader, path)
        n, lo, hi, h = g.geometry()
        expect(list(out.GetDimensions()) == [6, 5, 4], "grid: point dimensions")
        same(np.array(out.GetOrigin()), np.array(lo), "grid origin")
        same(np.array(out.GetSpacing()), np.array(h), "grid spacing")
        cd = out.GetCellData()
        for name in ("velocity", "pressure", "porosity"):
            same(arr(cd, name), g.get(name), "grid " + name)
        expect(np.ptp(arr(cd, "pressure")) > 0, "grid: the pressure field is not trivial")
        if turbulent:
            for name, f in (("k", "k"), ("epsilon", "epsilon"), ("nu_t", "nu_t")):
                same(arr(cd, name), g.get(f), "grid " + name)
        else:
            expect(cd.GetArray("k") is None, "laminar grid has no k array")
        same(arr(out.GetFieldData(), "TimeValue"), [g.measure("time")], "grid TimeValue")
    g.close()
    check_excess(ctx, vtk, d)
    return True


def excess_read_back(g, vtk, path):
    """Write g, read the .vti back with VTK; the excess pore pressure array, and
    the cell centres' z."""
    vtk.save_grid(g, path)
    out = read(vtkXMLImageDataReader, path)
    cd = out.GetCellData()
    same(arr(cd, "pressure"), g.get("pressure"), "grid pressure next to the excess")
    n, lo, hi, h = g.geometry()
    k = np.arange(n[0] * n[1] * n[2]) // (n[0] * n[1])
    return arr(cd, "excess_pore_pressure"), lo[2] + (k + 0.5) * h[2]


def check_excess(ctx, vtk, d):
    """excess_pore_pressure = p - p_ref - rho g.(x - x_ref) (docs/paraview.md):
    ~0 in a column at rest (hydrostatic, open top at p0 = 250 Pa, porosity
    0.35-1); in steady Darcy seepage through a permeameter (pressure inlet on
    top at p0, outflow at the bottom at p0 + rho g H + dP) the flow is uniform,
    so p is linear between the two face values and the excess is exactly
    dP (z_top - z) / H."""
    rho, grav, H, p0 = 1000.0, 9.81, 0.4, 250.0
    rng = np.random.default_rng(7)
    # (1) hydrostatic column, open top
    g = granula.Grid(ctx, (3, 2, 8), (0.0, 0.0, 0.0), (0.3, 0.2, H))
    g.set_fluid(rho, 1e-3)
    g.set_gravity((0.0, 0.0, -grav))
    g.set_bc(5, granula.BC_PRESSURE, (p0, 0.0, 0.0))
    g.set("porosity", 0.35 + 0.65 * rng.random(g.ncells))
    g.set_timestep(1e-3)
    g.step(3)
    pe, z = excess_read_back(g, vtk, os.path.join(d, "hydrostatic.vti"))
    scale = rho * grav * H
    # the solver keeps this column hydrostatic to ~1e-10 rho g H (docs/theory-fluid.md): 1e-8 leaves room
    expect(pe is not None and np.max(np.abs(pe)) < 1e-8 * scale,
           "hydrostatic column: max |excess| %.3g Pa (rho g H = %.4g Pa)" % (np.max(np.abs(pe)), scale))
    hydro = np.max(np.abs(pe))
    p = g.get("pressure")
    expect(np.max(np.abs(p - p0 - rho * grav * (H - z))) < 1e-8 * scale, "hydrostatic column: p = p0 + rho g (H - z)")
    g.close()
    # (1b) closed box, tilted gravity: no fixed-pressure face, so the reference
    # is the box centre and the mean pressure; at rest the excess is ~0
    g = granula.Grid(ctx, (4, 3, 5), (0.0, -0.1, 0.0), (0.4, 0.2, 0.5))
    g.set_gravity((2.0, -1.0, -9.0))
    g.set("porosity", 0.4 + 0.6 * rng.random(g.ncells))
    g.set_timestep(1e-3)
    g.step(3)
    pe, _ = excess_read_back(g, vtk, os.path.join(d, "closed.vti"))
    closed = np.max(np.abs(pe))
    expect(closed < 1e-8 * rho * 9.3 * 0.5, "closed box at rest: max |excess| %.3g Pa" % closed)
    expect(np.ptp(g.get("pressure")) > 1000, "closed box: the hydrostatic pressure itself is not trivial")
    g.close()
    # (2) permeameter: an excess that grows linearly with depth
    dP = 2000.0
    g = granula.Grid(ctx, (2, 2, 10), (0.0, 0.0, 0.0), (0.2, 0.2, H))
    g.set_fluid(rho, 1e-3)
    g.set_gravity((0.0, 0.0, -grav))
    for f in range(4):
        g.set_bc(f, granula.BC_SLIP)
    g.set_bc(5, granula.BC_PRESSURE, (p0, 0.0, 0.0))
    g.set_bc(4, granula.BC_OUTFLOW, (p0 + rho * grav * H + dP, 0.0, 0.0))
    g.set("porosity", np.full(g.ncells, 0.45))
    g.set("exchange", np.full(g.ncells, 2.0e6))  # a bed of permeability n^2 / beta
    g.set_timestep(1e-3)
    g.step(20)
    pe, z = excess_read_back(g, vtk, os.path.join(d, "permeameter.vti"))
    ref = dP * (H - z) / H
    err = np.max(np.abs(pe - ref)) if pe is not None else np.inf
    # p is linear to the pressure solver's tolerance (rtol 1e-9 of the flux sizes): 1e-6 dP is generous
    expect(err < 1e-6 * dP, "permeameter: excess off dP (z_top - z) / H by %.3g Pa" % err)
    expect(np.max(pe) > 0.9 * dP, "permeameter: the excess near the bottom is ~dP")
    print("excess pore pressure read back: hydrostatic max |p_e| %.2g Pa of rho g H %.4g Pa (closed box %.2g Pa); "
          "permeameter error %.2g Pa of dP %g Pa" % (hydro, scale, closed, err, dP))
    g.close()


def main():
    with granula.Context(threads=2) as ctx, tempfile.TemporaryDirectory() as d:
        ps = scene(ctx)
        vtk = granula.VtkWriter(ctx)
        pvd = granula.Pvd(ctx)
        for level in (1, 9, 0):
            vtk.set_compression(level)
            p = os.path.join(d, "p_%d.vtp" % level)
            c = os.path.join(d, "c_%d.vtp" % level)
            vtk.save_particles(ps, p)
            vtk.save_contacts(ps, c)
            check_particles(ps, p)
            check_contacts(ps, c)
            pvd.add(ps.measure("time"), os.path.basename(p))
            ps.step(2)
        # a contact across a periodic face: the line joins the nearest images
        per = granula.Particles(ctx)
        m = per.add_material(density=2650.0, kn=1.0e5, ks=0.5e5)
        per.set_box((0.0, 0.0, 0.0), (0.01, 0.01, 0.01), (1, 0, 0))
        per.set_timestep(1e-6)
        per.add([[0.0004, 0.005, 0.005], [0.0095, 0.005, 0.005]], 0.0005, m)
        per.step(1)
        vtk.save_contacts(per, os.path.join(d, "periodic.vtp"))
        check_contacts(per, os.path.join(d, "periodic.vtp"), min_contacts=1)
        pts = vtk_to_numpy(read(vtkXMLPolyDataReader, os.path.join(d, "periodic.vtp")).GetPoints().GetData())
        length = np.linalg.norm(pts[1] - pts[0])
        expect(abs(length - 0.0009) < 1e-5, "periodic contact line is short (%.6g m), not across the box" % length)
        empty = granula.Particles(ctx)
        vtk.save_particles(empty, os.path.join(d, "empty.vtp"))
        out = read(vtkXMLPolyDataReader, os.path.join(d, "empty.vtp"))
        expect(out.GetNumberOfPoints() == 0, "empty system: no points")
        grid = check_grid(ctx, vtk, d)
        # the collection: every entry names a readable file whose TimeValue is its timestep
        pvd_path = os.path.join(d, "series.pvd")
        pvd.save(pvd_path)
        root = ET.parse(pvd_path).getroot()
        expect(root.get("type") == "Collection", "pvd type")
        sets = root.find("Collection").findall("DataSet")
        expect(len(sets) == 3, "pvd has 3 entries")
        for s in sets:
            out = read(vtkXMLPolyDataReader, os.path.join(d, s.get("file")))
            t = vtk_to_numpy(out.GetFieldData().GetArray("TimeValue"))[0]
            expect(float(s.get("timestep")) == t, "pvd timestep %s == TimeValue %r" % (s.get("timestep"), t))
        sizes = {lv: os.path.getsize(os.path.join(d, "p_%d.vtp" % lv)) for lv in (0, 1, 9)}
    if failures:
        print("test_vtk.py: %d FAILED" % len(failures))
        sys.exit(1)
    print("test_vtk.py (VTK %s): particles, contacts, %spvd read back exactly; "
          ".vtp of 2500 particles: %d B raw, %d B zlib-1, %d B zlib-9"
          % (vtkVersion.GetVTKVersion(), "grid, " if grid else "", sizes[0], sizes[1], sizes[9]))


main()
