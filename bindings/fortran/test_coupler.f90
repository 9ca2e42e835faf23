! A sphere settling in water through the coupler, driven from Fortran and
! from C (coupler_c.c, same library), sequential and concurrent: the
! Fortran run of N exchanges, and a Fortran restart (N/2 exchanges, coupled
! checkpoint to a file, load into a fresh coupler on a fresh particle system
! and a fresh grid, N/2 exchanges), must both equal the C result bit for
! bit (the binding passes the same doubles; the checkpoint restores the
! exact state).
!
! Scene (Zhao thesis Ch. 6.2.1, as test_coupler.c): D = 2 mm, rho_s = 2650
! kg/m^3, water, 15 mm cells (3 x 3 x 16), open top, 10 DEM steps of 1e-5 s
! per exchange; N = 200 exchanges (0.02 s).
program test_coupler
  use, intrinsic :: iso_c_binding
  use granula
  implicit none

  interface
    function coupler_c(mode, nexchanges, out) bind(C, name="coupler_c") result(st)
      import
      integer(c_int), value :: mode, nexchanges
      real(c_double), intent(out) :: out(16)
      integer(c_int) :: st
    end function coupler_c
  end interface

  integer, parameter :: nexch = 200
  type(granula_context) :: ctx
  real(c_double) :: cres(16), full(16), restarted(16)
  integer :: failures = 0, mode, k
  character(len=10) :: mname

  call ctx%check(ctx%create(), "context")
  do mode = GRANULA_COUPLE_SEQUENTIAL, GRANULA_COUPLE_CONCURRENT
    mname = merge("sequential", "concurrent", mode == GRANULA_COUPLE_SEQUENTIAL)
    if (coupler_c(int(mode, c_int), int(nexch, c_int), cres) /= GRANULA_OK) then
      write (*, '(a)') "FAIL: the C reference run failed"
      error stop 1
    end if
    call run(mode, .false., full)
    call run(mode, .true., restarted)
    do k = 1, 16
      if (transfer(full(k), 0_c_int64_t) /= transfer(cres(k), 0_c_int64_t)) then
        write (*, '(3a, i0, 2(a, es24.16))') "FAIL: ", trim(mname), " uninterrupted, result ", k, &
          ": Fortran ", full(k), " C ", cres(k)
        failures = failures + 1
      end if
      if (transfer(restarted(k), 0_c_int64_t) /= transfer(cres(k), 0_c_int64_t)) then
        write (*, '(3a, i0, 2(a, es24.16))') "FAIL: ", trim(mname), " restarted, result ", k, &
          ": Fortran ", restarted(k), " C ", cres(k)
        failures = failures + 1
      end if
    end do
    ! not a trivial run: the sphere fell and the fluid around it moved
    call expect(cres(3) < 0.2_c_double - 1e-3_c_double, "the sphere settled")
    call expect(abs(cres(16)) > 0, "the fluid moved")
    call expect(nint(cres(14)) == nexch, "exchange count")
    write (*, '(2a, es12.5, a, es12.5, a)') trim(mname), ": sphere velocity ", cres(6), &
      " m/s, fluid ", cres(16), " m/s; Fortran and restarted Fortran equal C bit for bit"
  end do
  call ctx%check(ctx%destroy(), "destroy context")
  if (failures > 0) then
    write (*, '(a, i0, a)') "test_coupler (Fortran): ", failures, " FAILED"
    error stop 1
  end if
  write (*, '(a)') "test_coupler (Fortran): all passed"

contains

  subroutine scene(ps, g, c, mode)
    type(granula_particle_system), intent(inout) :: ps
    type(granula_fluid_grid), intent(inout) :: g
    type(granula_fluid_coupler), intent(inout) :: c
    integer, intent(in) :: mode
    integer :: mat
    real(c_double), parameter :: grav(3) = [0d0, 0d0, -9.81d0], lo(3) = 0d0, hi(3) = [0.045d0, 0.045d0, 0.24d0]
    call ctx%check(ps%create(ctx), "particles")
    call ctx%check(ps%add_material(mat), "material")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_DENSITY, 2650d0), "density")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_KN, 10d0), "kn")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_KS, 9d0), "ks")
    call ctx%check(ps%set_timestep(1d-5), "dt")
    call ctx%check(ps%set_gravity(grav), "gravity")
    call ctx%check(ps%set_box(lo, hi, [0, 0, 0]), "box")
    call ctx%check(ps%add(1, [0.0225d0, 0.0225d0, 0.2d0], [1d-3], [mat]), "sphere")
    call ctx%check(g%create(ctx, [3, 3, 16], lo, hi), "grid")
    call ctx%check(g%set_fluid(1000d0, 1d-3), "fluid")
    call ctx%check(g%set_gravity(grav), "grid gravity")
    call ctx%check(g%set_bc(5, GRANULA_BC_PRESSURE, [0d0, 0d0, 0d0]), "open top")
    call ctx%check(c%create(ctx, ps, g), "coupler")
    call ctx%check(c%set_fluid(1000d0, 1d-3), "coupler fluid")
    call ctx%check(c%set_substeps(10), "substeps")
    call ctx%check(c%set_mode(mode), "mode")
  end subroutine scene

  subroutine run(mode, restart, out)
    integer, intent(in) :: mode
    logical, intent(in) :: restart
    real(c_double), intent(out) :: out(16)
    type(granula_particle_system) :: ps, ps2
    type(granula_fluid_grid) :: g, g2
    type(granula_fluid_coupler) :: c, c2
    call scene(ps, g, c, mode)
    if (.not. restart) then
      call ctx%check(c%step(nexch), "step")
      call results(ps, g, c, out)
    else
      call ctx%check(c%step(nexch / 2), "first half")
      call ctx%check(c%save("test_coupler.ckpt"), "coupled checkpoint")
      call ctx%check(c%destroy(), "destroy coupler")
      call ctx%check(g%destroy(), "destroy grid")
      call ctx%check(ps%destroy(), "destroy particles")
      ! fresh handles: an empty particle system, a grid of the same cells and box
      call ctx%check(ps2%create(ctx), "fresh particles")
      call ctx%check(g2%create(ctx, [3, 3, 16], [0d0, 0d0, 0d0], [0.045d0, 0.045d0, 0.24d0]), "fresh grid")
      call ctx%check(c2%create(ctx, ps2, g2), "fresh coupler")
      call expect(c2%load("no_such_file.ckpt") == GRANULA_E_IO, "a missing checkpoint gives E_IO")
      call ctx%check(c2%load("test_coupler.ckpt"), "restart")
      call ctx%check(c2%step(nexch - nexch / 2), "second half")
      call results(ps2, g2, c2, out)
      ps = ps2
      g = g2
      c = c2
    end if
    call ctx%check(c%destroy(), "destroy coupler")
    call ctx%check(g%destroy(), "destroy grid")
    call ctx%check(ps%destroy(), "destroy particles")
  end subroutine run

  subroutine results(pps, gg, cc, out)
    type(granula_particle_system), intent(in) :: pps
    type(granula_fluid_grid), intent(in) :: gg
    type(granula_fluid_coupler), intent(in) :: cc
    real(c_double), intent(out) :: out(16)
    real(c_double) :: p(3 * 3 * 16), u(3, 3 * 3 * 16)
      call ctx%check(pps%get(GRANULA_P_POSITION, 0, 1, out(1:3)), "position")
      call ctx%check(pps%get(GRANULA_P_VELOCITY, 0, 1, out(4:6)), "velocity")
      call ctx%check(pps%get(GRANULA_P_DRAG_VELOCITY, 0, 1, out(7:9)), "drag velocity")
      call ctx%check(pps%get(GRANULA_P_FLUID_FORCE, 0, 1, out(10:12)), "fluid force")
      call ctx%check(cc%diagnostics(GRANULA_CDIAG_TIME, out(13:13)), "time")
      call ctx%check(cc%diagnostics(GRANULA_CDIAG_EXCHANGES, out(14:14)), "exchanges")
      call ctx%check(gg%get(GRANULA_G_PRESSURE, p), "pressure")
      call ctx%check(gg%get(GRANULA_G_VELOCITY, u), "fluid velocity")
      out(15) = p(1)
      out(16) = u(3, 1 + (1 + 3 * 1 + 9 * 13))
  end subroutine results

  subroutine expect(cond, what)
    logical, intent(in) :: cond
    character(len=*), intent(in) :: what
    if (.not. cond) then
      write (*, '(2a)') "FAIL: ", what
      failures = failures + 1
    end if
  end subroutine expect

end program test_coupler
