! Example: a sphere dropped on a floor settles; frames for ParaView.
!
! Uses the object-style wrapper (module granula): a context, a particle
! system with a plane wall, a VTK writer and a .pvd collection.  Writes
! settle_0000.vtp ... and settle.pvd into the current directory; open
! settle.pvd in ParaView.  At rest the sphere sinks into the floor by the
! static overlap m g / K_n (linear spring), which the example checks.
!
! Build (against an installed granula; the module files come from
! `make fortran-module` in build/bindings/fortran):
!   gfortran -I$MODDIR example_settle.f90 $MODDIR/granula_c.o $MODDIR/granula.o \
!            $(pkg-config --libs granula)
program example_settle
  use, intrinsic :: iso_c_binding
  use granula
  implicit none
  type(granula_context) :: ctx
  type(granula_particle_system) :: ps
  type(granula_vtk_writer) :: vtk
  type(granula_collection) :: pvd
  real(c_double), parameter :: r = 2.0e-3_c_double, rho = 2650.0_c_double, kn = 1.0e5_c_double, g = 9.81_c_double
  real(c_double) :: pos(3), rad(1), dtc, x(3), t(1), m, overlap
  integer(c_int) :: mats(1)
  integer :: mat, wall, frame
  character(len=32) :: name

  call ctx%check(ctx%create(), "context")
  call ctx%check(ps%create(ctx), "particles")
  call ctx%check(ps%add_material(mat), "material")
  call ctx%check(ps%set_material(mat, GRANULA_MAT_DENSITY, rho), "density")
  call ctx%check(ps%set_material(mat, GRANULA_MAT_KN, kn), "kn")
  call ctx%check(ps%set_material(mat, GRANULA_MAT_KS, kn / 2), "ks")
  call ctx%check(ps%set_material(mat, GRANULA_MAT_DAMPING_NORMAL, 0.5_c_double), "damping")
  call ctx%check(ps%set_gravity([0.0_c_double, 0.0_c_double, -g]), "gravity")
  call ctx%check(ps%add_wall([0.0_c_double, 0.0_c_double, 0.0_c_double], [0.0_c_double, 0.0_c_double, 1.0_c_double], &
                             mat, wall), "floor")
  pos = [0.0_c_double, 0.0_c_double, 3 * r]
  rad = r
  mats = int(mat, c_int)
  call ctx%check(ps%add(1, pos, rad, mats), "add")
  call ctx%check(ps%critical_timestep(dtc), "critical timestep")
  call ctx%check(ps%set_timestep(dtc / 20), "timestep")

  call ctx%check(vtk%create(ctx), "vtk writer")
  call ctx%check(pvd%create(ctx), "collection")
  do frame = 0, 20
    write (name, '(a, i4.4, a)') "settle_", frame, ".vtp"
    call ctx%check(vtk%save_particles(ps, trim(name)), "save frame")
    call ctx%check(ps%measure(GRANULA_M_TIME, t), "time")
    call ctx%check(pvd%add(t(1), trim(name)), "add frame")
    call ctx%check(ps%step(2000), "step")
  end do
  call ctx%check(pvd%save("settle.pvd"), "save collection")

  call ctx%check(ps%get(GRANULA_P_POSITION, 0, 1, x), "position")
  m = rho * 4.0_c_double / 3.0_c_double * acos(-1.0_c_double) * r**3
  overlap = r - x(3)
  write (*, '(a, es12.5, a, es12.5, a)') "example_settle: overlap at rest ", overlap, " m (m g / K_n = ", &
    m * g / kn, " m)"
  write (*, '(a, f8.5, a)') "example_settle: wrote 21 frames and settle.pvd (t = ", t(1), " s)"

  call ctx%check(pvd%destroy(), "destroy collection")
  call ctx%check(vtk%destroy(), "destroy writer")
  call ctx%check(ps%destroy(), "destroy particles")
  call ctx%check(ctx%destroy(), "destroy context")
  ! static equilibrium of a linear spring; 1 % covers the residual bounce
  if (abs(overlap - m * g / kn) > 0.01_c_double * m * g / kn) error stop 1
end program example_settle
