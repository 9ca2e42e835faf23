! Two spheres colliding head-on, computed through the Fortran binding and
! through the C API (collision_c.c, same library): the results must agree
! bit for bit (the binding passes the same doubles; nothing is computed in
! Fortran except the analytic references below).
!
! Scene: glass beads R = 1 mm, rho = 2500 kg/m^3, K_n = 1e4 N/m, gap 10 um,
! closing at 0.2 m/s, dt = t_crit / 100 with t_crit = sqrt(m / K_n).
! Analytic references (linear spring-dashpot, m_eff = m / 2, omega_0 =
! sqrt(K_n / m_eff)): contact duration t_c = pi / (omega_0 sqrt(1 - zeta^2)),
! restitution e = exp(-pi zeta / sqrt(1 - zeta^2)).
program test_collision
  use, intrinsic :: iso_c_binding
  use granula
  implicit none

  interface
    function collision_c(zeta, nsteps, out) bind(C, name="collision_c") result(st)
      import
      real(c_double), value :: zeta
      integer(c_int), value :: nsteps
      real(c_double), intent(out) :: out(16)
      integer(c_int) :: st
    end function collision_c
  end interface

  real(c_double), parameter :: pi = 3.14159265358979323846_c_double
  real(c_double), parameter :: rho = 2500.0_c_double, kn = 1.0e4_c_double, r = 1.0e-3_c_double
  integer, parameter :: nsteps = 800
  real(c_double) :: fres(16), cres(16), zetas(2), m, meff, w0, tc, e, e_ref
  integer :: failures = 0, iz, k

  zetas = [0.0_c_double, 0.2_c_double]
  m = rho * 4.0_c_double / 3.0_c_double * pi * r**3
  meff = m / 2
  w0 = sqrt(kn / meff)
  do iz = 1, 2
    call collision_fortran(zetas(iz), fres)
    if (collision_c(zetas(iz), int(nsteps, c_int), cres) /= GRANULA_OK) then
      write (*, '(a)') "FAIL: the C reference run failed"
      error stop 1
    end if
    ! 1. bit for bit: positions, velocities, time, contact steps, dt, overlap
    do k = 1, 16
      if (transfer(fres(k), 0_c_int64_t) /= transfer(cres(k), 0_c_int64_t)) then  ! same bits
        write (*, '(a, i0, a, f4.2, 2(a, es24.16))') "FAIL: result ", k, " zeta=", zetas(iz), &
          ": Fortran ", fres(k), " C ", cres(k)
        failures = failures + 1
      end if
    end do
    ! 2. the physics, against the analytic solution
    tc = pi / (w0 * sqrt(1 - zetas(iz)**2))
    e = (fres(10) - fres(7)) / 0.2_c_double          ! separation speed / approach speed
    e_ref = exp(-pi * zetas(iz) / sqrt(1 - zetas(iz)**2))
    write (*, '(a, f4.2, 4(a, es12.5), a)') "zeta=", zetas(iz), "  e=", e, " (analytic ", e_ref, &
      ")  t_c=", fres(14) * fres(15), " (analytic ", tc, ")"
    ! contact detected at step ends: the duration is quantised to dt; allow 2 dt
    call expect(abs(fres(14) * fres(15) - tc) <= 2 * fres(15), "contact duration within 2 dt")
    ! undamped: velocity Verlet conserves the energy of a linear spring to
    ! O((omega dt)^2) ~ 2e-4 here; allow 1e-3.  Damped: the dashpot force is
    ! evaluated with the step's velocities and separation is detected at step
    ! ends, both O(omega dt) ~ 1e-2 effects on e; observed 7e-4, allow 3e-3.
    call expect(abs(e - e_ref) <= merge(1.0e-3_c_double, 3.0e-3_c_double, iz == 1), "restitution")
    call expect(transfer(fres(7), 0_c_int64_t) == transfer(-fres(10), 0_c_int64_t), &
      "momentum stays zero (mirror symmetry, bit for bit)")
  end do

  if (failures > 0) then
    write (*, '(a, i0, a)') "test_collision (Fortran): ", failures, " FAILED"
    error stop 1
  end if
  write (*, '(a)') "test_collision (Fortran): Fortran == C bit for bit; analytic e and t_c matched"

contains

  subroutine expect(cond, what)
    logical, intent(in) :: cond
    character(len=*), intent(in) :: what
    if (.not. cond) then
      write (*, '(2a)') "FAIL: ", what
      failures = failures + 1
    end if
  end subroutine expect

  ! The same scene as collision_c, through the object-style wrapper.
  subroutine collision_fortran(zeta, out)
    real(c_double), intent(in) :: zeta
    real(c_double), intent(out) :: out(16)
    type(granula_context) :: ctx
    type(granula_particle_system) :: ps
    integer :: mat, i
    real(c_double) :: pos(3, 2), vel(3, 2), rad(2), dtc, x(3, 2), v(3, 2), t(1), contacts(1)
    real(c_double) :: incontact, maxov, ov
    integer(c_int) :: mats(2)
    pos = reshape([-1.005e-3_c_double, 0.0_c_double, 0.0_c_double, 1.005e-3_c_double, 0.0_c_double, &
                   0.0_c_double], [3, 2])
    vel = reshape([0.1_c_double, 0.0_c_double, 0.0_c_double, -0.1_c_double, 0.0_c_double, 0.0_c_double], [3, 2])
    rad = r
    call ctx%check(ctx%create(), "ctx create")
    call ctx%check(ps%create(ctx), "particles create")
    call ctx%check(ps%add_material(mat), "add_material")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_DENSITY, rho), "density")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_KN, kn), "kn")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_KS, 0.5_c_double * kn), "ks")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_FRICTION, 0.5_c_double), "friction")
    call ctx%check(ps%set_material(mat, GRANULA_MAT_DAMPING_NORMAL, zeta), "damping")
    mats = int(mat, c_int)
    call ctx%check(ps%add(2, pos, rad, mats, vel=vel), "add")
    call ctx%check(ps%critical_timestep(dtc), "critical_timestep")
    call ctx%check(ps%set_timestep(dtc / 100), "set_timestep")
    incontact = 0
    maxov = 0
    do i = 1, nsteps
      call ctx%check(ps%step(1), "step")
      call ctx%check(ps%measure(GRANULA_M_CONTACTS, contacts), "measure")
      call ctx%check(ps%get(GRANULA_P_POSITION, 0, 2, x), "get position")
      if (contacts(1) > 0) incontact = incontact + 1
      ov = 2.0e-3_c_double - (x(1, 2) - x(1, 1))
      if (ov > maxov) maxov = ov
    end do
    call ctx%check(ps%get(GRANULA_P_VELOCITY, 0, 2, v), "get velocity")
    call ctx%check(ps%measure(GRANULA_M_TIME, t), "time")
    out(1:6) = reshape(x, [6])
    out(7:12) = reshape(v, [6])
    out(13) = t(1)
    out(14) = incontact
    out(15) = dtc / 100
    out(16) = maxov
    call ctx%check(ps%destroy(), "particles destroy")
    call ctx%check(ctx%destroy(), "ctx destroy")
  end subroutine collision_fortran

end program test_collision
