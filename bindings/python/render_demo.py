#!/usr/bin/env python3
"""Render the picture of docs/paraview.md from a real granula run.

    xvfb-run -a /usr/bin/python3 bindings/python/render_demo.py OUTDIR [PNG]

(make docs-screenshot).  A polydisperse packing (1500 spheres, R = 0.8 to
1.2 mm) settles under gravity between two side walls in a slab periodic in
y; the particles and the contact network are written with granula's VTK
writers (OUTDIR/pile.vtp, OUTDIR/pile_contacts.vtp, OUTDIR/pile.pvd), read
back with VTK's XML reader, and rendered with VTK the way the ParaView
recipe of docs/paraview.md shows them: spheres scaled by "radius", force
chains as tubes whose radius and colour follow "normal_force_magnitude".
Needs python3-vtk9 and an X server (Xvfb for headless machines).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import granula  # noqa: E402
import numpy as np  # noqa: E402


def simulate(outdir):
    with granula.Context(threads=0) as ctx:
        ps = granula.Particles(ctx)
        mat = ps.add_material(density=2650.0, kn=1.0e5, ks=0.5e5, friction=0.5, damping_normal=0.4,
                              damping_tangential=0.2)
        lx, ly = 0.06, 0.006
        ps.set_box((0.0, 0.0, -0.01), (lx, ly, 0.2), (0, 1, 0))
        ps.set_gravity((0.0, 0.0, -9.81))
        ps.add_wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), mat)
        ps.add_wall((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), mat)
        ps.add_wall((lx, 0.0, 0.0), (-1.0, 0.0, 0.0), mat)
        rng = np.random.default_rng(2024)
        nx, ny, nz = 25, 3, 20
        i = np.arange(nx * ny * nz)
        pos = np.stack([(i % nx + 0.5) * lx / nx, ((i // nx) % ny + 0.5) * ly / ny,
                        0.0015 + 0.0026 * (i // (nx * ny))], axis=1)
        pos[:, :2] += 1e-4 * (rng.random((len(i), 2)) - 0.5)
        radius = 0.0008 + 0.0004 * rng.random(len(i))
        ps.add(pos, radius, mat)
        ps.set_timestep(0.2 * ps.critical_timestep())
        t_end = 0.25
        nsteps = int(t_end / (0.2 * ps.critical_timestep()))
        ps.step(nsteps)
        vtk = granula.VtkWriter(ctx)
        vtk.save_particles(ps, os.path.join(outdir, "pile.vtp"))
        vtk.save_contacts(ps, os.path.join(outdir, "pile_contacts.vtp"))
        pvd = granula.Pvd(ctx)
        pvd.add(ps.measure("time"), "pile.vtp")
        pvd.save(os.path.join(outdir, "pile.pvd"))
        print("render_demo: %d particles, %d contacts after %.3f s (%d steps), KE %.3e J"
              % (len(ps), ps.measure("contacts"), ps.measure("time"), nsteps, ps.measure("kinetic_translational")))


def render(outdir, png):
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    from vtkmodules.vtkFiltersSources import vtkSphereSource
    from vtkmodules.vtkFiltersCore import vtkGlyph3D, vtkTubeFilter, vtkThreshold
    from vtkmodules.vtkFiltersGeometry import vtkGeometryFilter
    from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderer, vtkRenderWindow,
                                             vtkWindowToImageFilter)
    from vtkmodules.vtkIOImage import vtkPNGWriter
    from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
    import vtkmodules.vtkRenderingFreeType  # noqa: F401

    rp = vtkXMLPolyDataReader()
    rp.SetFileName(os.path.join(outdir, "pile.vtp"))
    rp.Update()
    rc = vtkXMLPolyDataReader()
    rc.SetFileName(os.path.join(outdir, "pile_contacts.vtp"))
    rc.Update()

    # spheres of the true radius (the sphere source has radius 0.5 -> scale 2 r)
    sph = vtkSphereSource()
    sph.SetThetaResolution(16)
    sph.SetPhiResolution(12)
    sph.SetRadius(1.0)
    pd = rp.GetOutput()
    pd.GetPointData().SetActiveScalars("radius")
    gl = vtkGlyph3D()
    gl.SetInputData(pd)
    gl.SetSourceConnection(sph.GetOutputPort())
    gl.SetScaleModeToScaleByScalar()
    gl.SetScaleFactor(1.0)
    gl.OrientOff()
    gl.SetColorModeToColorByScale()
    pm = vtkPolyDataMapper()
    pm.SetInputConnection(gl.GetOutputPort())
    pm.ScalarVisibilityOff()
    pa = vtkActor()
    pa.SetMapper(pm)
    pa.GetProperty().SetColor(0.82, 0.80, 0.76)
    pa.GetProperty().SetOpacity(0.25)

    # force chains: tubes on contacts above the mean normal force
    cd = rc.GetOutput()
    fn = cd.GetCellData().GetArray("normal_force_magnitude")
    lo, hi = fn.GetRange()
    mean = sum(fn.GetValue(k) for k in range(fn.GetNumberOfTuples())) / max(fn.GetNumberOfTuples(), 1)
    cd.GetCellData().SetActiveScalars("normal_force_magnitude")
    th = vtkThreshold()
    th.SetInputData(cd)
    th.SetInputArrayToProcess(0, 0, 0, 1, "normal_force_magnitude")  # 1 = cell data
    th.SetLowerThreshold(mean)
    th.SetUpperThreshold(hi)
    th.SetThresholdFunction(vtkThreshold.THRESHOLD_BETWEEN)
    geo = vtkGeometryFilter()
    geo.SetInputConnection(th.GetOutputPort())
    tube = vtkTubeFilter()
    tube.SetInputConnection(geo.GetOutputPort())
    tube.SetRadius(0.00012)
    tube.SetNumberOfSides(10)
    cm = vtkPolyDataMapper()
    cm.SetInputConnection(tube.GetOutputPort())
    cm.SetScalarModeToUseCellData()
    cm.SelectColorArray("normal_force_magnitude")
    cm.SetScalarRange(mean, hi)
    lut = cm.GetLookupTable()
    lut.SetHueRange(0.62, 0.0)
    lut.Build()
    ca = vtkActor()
    ca.SetMapper(cm)

    bar = vtkScalarBarActor()
    bar.SetLookupTable(cm.GetLookupTable())
    bar.SetTitle("|F_n| (N)")
    bar.SetNumberOfLabels(4)
    bar.SetWidth(0.07)
    bar.SetPosition(0.91, 0.2)
    bar.SetHeight(0.5)

    ren = vtkRenderer()
    ren.SetBackground(1.0, 1.0, 1.0)
    ren.AddActor(pa)
    ren.AddActor(ca)
    ren.AddActor2D(bar)
    bar.GetTitleTextProperty().SetColor(0, 0, 0)
    bar.GetLabelTextProperty().SetColor(0, 0, 0)
    cam = ren.GetActiveCamera()
    b = pd.GetBounds()
    cx, cz = 0.5 * (b[0] + b[1]), 0.5 * (b[4] + b[5])
    cam.SetFocalPoint(cx, 0.003, cz)
    cam.SetPosition(cx, -0.12, cz)
    cam.SetViewUp(0, 0, 1)
    ren.ResetCamera()
    cam.Zoom(1.6)
    # leave the right margin to the colour bar
    fp, po = cam.GetFocalPoint(), cam.GetPosition()
    dx = 0.05 * (b[1] - b[0])
    cam.SetFocalPoint(fp[0] + dx, fp[1], fp[2])
    cam.SetPosition(po[0] + dx, po[1], po[2])
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(1000, 470)
    win.Render()
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.Update()
    wr = vtkPNGWriter()
    wr.SetFileName(png)
    wr.SetInputConnection(w2i.GetOutputPort())
    wr.Write()
    print("render_demo: wrote %s (force range %.3g .. %.3g N, chains above the mean %.3g N)" % (png, lo, hi, mean))


if __name__ == "__main__":
    outdir = sys.argv[1] if len(sys.argv) > 1 else "."
    png = sys.argv[2] if len(sys.argv) > 2 else os.path.join(outdir, "pile.png")
    os.makedirs(outdir, exist_ok=True)
    simulate(outdir)
    render(outdir, png)
