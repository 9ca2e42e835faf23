! granula -- a thin object-style Fortran wrapper over the generated bind(C)
! module granula_c (bindings/fortran/gen_f03.py).  `use granula` gives both:
! every constant and raw interface of granula_c, plus
!
!   type(granula_context)          ctx%create(), ctx%destroy(), ctx%set_threads(n),
!                                  ctx%last_error(), ctx%check(status, what)
!   type(granula_particle_system)  ps%create(ctx), ps%destroy(), ps%set_timestep(dt), ...
!   type(granula_fluid_grid)       g%create(ctx, n, lo, hi), g%get(field, out), ...
!   type(granula_fluid_coupler)    c%create(ctx, ps, g), c%step(n), c%diagnostics(q, out),
!                                  c%save(path), c%load(path) (coupled checkpoint), ...
!   type(granula_vtk_writer)       w%create(ctx), w%save_particles(ps, path), ...
!   type(granula_collection)       pvd%create(ctx), pvd%add(time, file), pvd%save(path)
!
! Every wrapper is a function returning the C status (GRANULA_OK = 0), so the
! caller decides what a failure means; ctx%check stops the program with the
! library's message.  Handles are plain type(c_ptr) inside; the wrapper owns
! nothing else and has no finalizer: destroy handles before their context,
! as in C.  Strings are passed to C null-terminated (never hidden-length).
module granula
  use, intrinsic :: iso_c_binding
  use granula_c
  implicit none
  private :: c_strlen

  type, public :: granula_context
    type(c_ptr) :: ptr = c_null_ptr
  contains
    procedure :: create => ctx_create
    procedure :: destroy => ctx_destroy
    procedure :: set_threads => ctx_set_threads
    procedure :: last_error => ctx_last_error
    procedure :: check => ctx_check
  end type granula_context

  type, public :: granula_particle_system
    type(c_ptr) :: ptr = c_null_ptr
  contains
    procedure :: create => ps_create
    procedure :: destroy => ps_destroy
    procedure :: set_timestep => ps_set_timestep
    procedure :: set_gravity => ps_set_gravity
    procedure :: set_box => ps_set_box
    procedure :: set_contact_law => ps_set_contact_law
    procedure :: add_material => ps_add_material
    procedure :: set_material => ps_set_material
    procedure :: add => ps_add
    procedure :: set_fixed => ps_set_fixed
    procedure :: add_wall => ps_add_wall
    procedure :: step => ps_step
    procedure :: count => ps_count
    procedure :: get => ps_get
    procedure :: set => ps_set
    procedure :: get_ids => ps_get_ids
    procedure :: measure => ps_measure
    procedure :: critical_timestep => ps_critical_timestep
    procedure :: save => ps_save
    procedure :: load => ps_load
  end type granula_particle_system

  type, public :: granula_fluid_grid
    type(c_ptr) :: ptr = c_null_ptr
  contains
    procedure :: create => grid_create
    procedure :: destroy => grid_destroy
    procedure :: set_fluid => grid_set_fluid
    procedure :: set_gravity => grid_set_gravity
    procedure :: set_bc => grid_set_bc
    procedure :: set_timestep => grid_set_timestep
    procedure :: step => grid_step
    procedure :: get => grid_get
    procedure :: set => grid_set
    procedure :: measure => grid_measure
    procedure :: save => grid_save
    procedure :: load => grid_load
  end type granula_fluid_grid

  ! The DEM-CFD coupler (granula_coupler_*): borrows a particle system and a
  ! grid, which must outlive it (destroy the coupler first).
  type, public :: granula_fluid_coupler
    type(c_ptr) :: ptr = c_null_ptr
  contains
    procedure :: create => cpl_create
    procedure :: destroy => cpl_destroy
    procedure :: set_drag => cpl_set_drag
    procedure :: set_cd => cpl_set_cd
    procedure :: set_porosity => cpl_set_porosity
    procedure :: set_substeps => cpl_set_substeps
    procedure :: set_mode => cpl_set_mode
    procedure :: set_fluid => cpl_set_fluid
    procedure :: set_periodic => cpl_set_periodic
    procedure :: update => cpl_update
    procedure :: step => cpl_step
    procedure :: diagnostics => cpl_diagnostics
    procedure :: save => cpl_save
    procedure :: load => cpl_load
  end type granula_fluid_coupler

  ! VTK XML writer (granula_vtk_*) and .pvd collection (granula_pvd_*)
  type, public :: granula_vtk_writer
    type(c_ptr) :: ptr = c_null_ptr
  contains
    procedure :: create => vtk_create
    procedure :: destroy => vtk_destroy
    procedure :: set_compression => vtk_set_compression
    procedure :: save_particles => vtk_save_particles
    procedure :: save_contacts => vtk_save_contacts
    procedure :: save_grid => vtk_save_grid
  end type granula_vtk_writer

  type, public :: granula_collection
    type(c_ptr) :: ptr = c_null_ptr
  contains
    procedure :: create => pvd_create
    procedure :: destroy => pvd_destroy
    procedure :: add => pvd_add
    procedure :: save => pvd_save
  end type granula_collection

  interface
    function c_strlen(s) bind(C, name="strlen") result(n)
      import
      type(c_ptr), value :: s
      integer(c_size_t) :: n
    end function c_strlen
  end interface

contains

  ! ---------------------------------------------------------------- strings
  ! A Fortran copy of a null-terminated C string (static or owned by C).
  function granula_f_string(p) result(s)
    type(c_ptr), intent(in) :: p
    character(len=:), allocatable :: s
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    if (.not. c_associated(p)) then
      s = ""
      return
    end if
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate (character(len=n) :: s)
    do i = 1, n
      s(i:i) = chars(i)
    end do
  end function granula_f_string

  ! A null-terminated copy of a Fortran string (trailing blanks removed).
  function granula_c_string(s) result(c)
    character(len=*), intent(in) :: s
    character(kind=c_char, len=:), allocatable :: c
    c = trim(s)//c_null_char
  end function granula_c_string

  ! The library's version string, e.g. "0.1.0".
  function granula_version() result(s)
    character(len=:), allocatable :: s
    s = granula_f_string(granula_version_string())
  end function granula_version

  ! The symbolic name of a status, e.g. "GRANULA_E_INVALID".
  function granula_status(status) result(s)
    integer(c_int), intent(in) :: status
    character(len=:), allocatable :: s
    s = granula_f_string(granula_status_name(status))
  end function granula_status

  ! ---------------------------------------------------------------- context
  ! Create a context with the default allocator (checks the header version).
  function ctx_create(self) result(st)
    class(granula_context), intent(inout) :: self
    integer(c_int) :: st
    st = granula_ctx_create(c_null_funptr, c_null_ptr, self%ptr)
  end function ctx_create

  function ctx_destroy(self) result(st)
    class(granula_context), intent(inout) :: self
    integer(c_int) :: st
    st = granula_ctx_destroy(self%ptr)
    if (st == GRANULA_OK) self%ptr = c_null_ptr
  end function ctx_destroy

  function ctx_set_threads(self, n) result(st)
    class(granula_context), intent(inout) :: self
    integer, intent(in) :: n
    integer(c_int) :: st
    st = granula_ctx_set_threads(self%ptr, int(n, c_int))
  end function ctx_set_threads

  ! The message of the last failure on this context ("" if none).
  function ctx_last_error(self) result(msg)
    class(granula_context), intent(in) :: self
    character(len=:), allocatable :: msg
    character(kind=c_char) :: buf(1024)
    integer(c_int) :: st
    integer :: i, n
    st = granula_ctx_last_error(self%ptr, buf, int(size(buf), c_size_t))
    n = 0
    do i = 1, size(buf)
      if (buf(i) == c_null_char) exit
      n = i
    end do
    allocate (character(len=n) :: msg)
    do i = 1, n
      msg(i:i) = buf(i)
    end do
    if (st == GRANULA_OK) msg = ""
  end function ctx_last_error

  ! Stop the program with the library's message if status is not GRANULA_OK.
  subroutine ctx_check(self, status, what)
    class(granula_context), intent(in) :: self
    integer(c_int), intent(in) :: status
    character(len=*), intent(in) :: what
    if (status /= GRANULA_OK) then
      write (*, '(5a)') what, ": ", granula_status(status), ": ", self%last_error()
      error stop 1
    end if
  end subroutine ctx_check

  ! ---------------------------------------------------------------- particles
  function ps_create(self, ctx) result(st)
    class(granula_particle_system), intent(inout) :: self
    type(granula_context), intent(in) :: ctx
    integer(c_int) :: st
    st = granula_particles_create(ctx%ptr, self%ptr)
  end function ps_create

  function ps_destroy(self) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer(c_int) :: st
    st = granula_particles_destroy(self%ptr)
    if (st == GRANULA_OK) self%ptr = c_null_ptr
  end function ps_destroy

  function ps_set_timestep(self, dt) result(st)
    class(granula_particle_system), intent(inout) :: self
    real(c_double), intent(in) :: dt
    integer(c_int) :: st
    st = granula_particles_set_timestep(self%ptr, dt)
  end function ps_set_timestep

  function ps_set_gravity(self, g) result(st)
    class(granula_particle_system), intent(inout) :: self
    real(c_double), intent(in) :: g(3)
    integer(c_int) :: st
    st = granula_particles_set_gravity(self%ptr, g)
  end function ps_set_gravity

  ! The box [lo, hi] with periodic(d) /= 0 for a periodic axis.
  function ps_set_box(self, lo, hi, periodic) result(st)
    class(granula_particle_system), intent(inout) :: self
    real(c_double), intent(in) :: lo(3), hi(3)
    integer, intent(in) :: periodic(3)
    integer(c_int) :: st
    st = granula_particles_set_box(self%ptr, lo, hi, int(periodic, c_int))
  end function ps_set_box

  function ps_set_contact_law(self, law) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(in) :: law
    integer(c_int) :: st
    st = granula_particles_set_contact_law(self%ptr, int(law, c_int))
  end function ps_set_contact_law

  ! A new material with default values; its index is returned in mat.
  function ps_add_material(self, mat) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(out) :: mat
    integer(c_int) :: st, m
    st = granula_particles_add_material(self%ptr, m)
    mat = int(m)
  end function ps_add_material

  function ps_set_material(self, mat, key, value) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(in) :: mat, key
    real(c_double), intent(in) :: value
    integer(c_int) :: st
    st = granula_particles_set_material(self%ptr, int(mat, c_int), int(key, c_int), value)
  end function ps_set_material

  ! Add n particles: pos(3, n), radius(n), mat(n); vel(3, n) and ids(n) optional.
  function ps_add(self, n, pos, radius, mat, vel, ids) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(in) :: n
    real(c_double), intent(in) :: pos(*), radius(*)
    integer(c_int), intent(in) :: mat(*)
    real(c_double), intent(in), optional :: vel(*)
    integer(c_int64_t), intent(out), optional :: ids(*)
    integer(c_int) :: st
    st = granula_particles_add(self%ptr, int(n, c_size_t), pos, vel, radius, mat, ids)
  end function ps_add

  function ps_set_fixed(self, n, ids, fixed) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(in) :: n
    integer(c_int64_t), intent(in) :: ids(*)
    logical, intent(in) :: fixed
    integer(c_int) :: st
    st = granula_particles_set_fixed(self%ptr, int(n, c_size_t), ids, merge(1_c_int, 0_c_int, fixed))
  end function ps_set_fixed

  function ps_add_wall(self, point, normal, mat, wall) result(st)
    class(granula_particle_system), intent(inout) :: self
    real(c_double), intent(in) :: point(3), normal(3)
    integer, intent(in) :: mat
    integer, intent(out) :: wall
    integer(c_int) :: st, w
    st = granula_particles_add_wall(self%ptr, point, normal, int(mat, c_int), w)
    wall = int(w)
  end function ps_add_wall

  function ps_step(self, nsteps) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(in) :: nsteps
    integer(c_int) :: st
    st = granula_particles_step(self%ptr, int(nsteps, c_int64_t))
  end function ps_step

  function ps_count(self, n) result(st)
    class(granula_particle_system), intent(in) :: self
    integer, intent(out) :: n
    integer(c_int) :: st
    integer(c_int64_t) :: n64
    st = granula_particles_count(self%ptr, n64)
    n = int(n64)
  end function ps_count

  ! Copy field (GRANULA_P_*) of particles first .. first+count-1 (0-based
  ! ranks in ascending id order) into out, e.g. out(3, count).
  function ps_get(self, field, first, count, out) result(st)
    class(granula_particle_system), intent(in) :: self
    integer, intent(in) :: field, first, count
    real(c_double), intent(out) :: out(*)
    integer(c_int) :: st
    st = granula_particles_get(self%ptr, int(field, c_int), int(first, c_int64_t), int(count, c_int64_t), out)
  end function ps_get

  function ps_set(self, field, first, count, in) result(st)
    class(granula_particle_system), intent(inout) :: self
    integer, intent(in) :: field, first, count
    real(c_double), intent(in) :: in(*)
    integer(c_int) :: st
    st = granula_particles_set(self%ptr, int(field, c_int), int(first, c_int64_t), int(count, c_int64_t), in)
  end function ps_set

  function ps_get_ids(self, first, count, ids) result(st)
    class(granula_particle_system), intent(in) :: self
    integer, intent(in) :: first, count
    integer(c_int64_t), intent(out) :: ids(*)
    integer(c_int) :: st
    st = granula_particles_get_ids(self%ptr, int(first, c_int64_t), int(count, c_int64_t), ids)
  end function ps_get_ids

  ! A measure GRANULA_M_*; out(1), or out(3) for the momentum.
  function ps_measure(self, quantity, out) result(st)
    class(granula_particle_system), intent(in) :: self
    integer, intent(in) :: quantity
    real(c_double), intent(out) :: out(*)
    integer(c_int) :: st
    st = granula_particles_measure(self%ptr, int(quantity, c_int), out)
  end function ps_measure

  function ps_critical_timestep(self, dt) result(st)
    class(granula_particle_system), intent(in) :: self
    real(c_double), intent(out) :: dt
    integer(c_int) :: st
    st = granula_particles_critical_timestep(self%ptr, dt)
  end function ps_critical_timestep

  ! Checkpoint to / restart from a file (granula_particles_save_file / _load_file).
  function ps_save(self, path) result(st)
    class(granula_particle_system), intent(in) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_particles_save_file(self%ptr, granula_c_string(path))
  end function ps_save

  function ps_load(self, path) result(st)
    class(granula_particle_system), intent(inout) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_particles_load_file(self%ptr, granula_c_string(path))
  end function ps_load

  ! ---------------------------------------------------------------- grid
  ! A grid of n(1) x n(2) x n(3) cells covering the box [lo, hi].
  function grid_create(self, ctx, n, lo, hi) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    type(granula_context), intent(in) :: ctx
    integer, intent(in) :: n(3)
    real(c_double), intent(in) :: lo(3), hi(3)
    integer(c_int) :: st
    st = granula_grid_create(ctx%ptr, int(n, c_int64_t), lo, hi, self%ptr)
  end function grid_create

  function grid_destroy(self) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    integer(c_int) :: st
    st = granula_grid_destroy(self%ptr)
    if (st == GRANULA_OK) self%ptr = c_null_ptr
  end function grid_destroy

  function grid_set_fluid(self, density, viscosity) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    real(c_double), intent(in) :: density, viscosity
    integer(c_int) :: st
    st = granula_grid_set_fluid(self%ptr, density, viscosity)
  end function grid_set_fluid

  function grid_set_gravity(self, g) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    real(c_double), intent(in) :: g(3)
    integer(c_int) :: st
    st = granula_grid_set_gravity(self%ptr, g)
  end function grid_set_gravity

  ! face 0..5 = x-, x+, y-, y+, z-, z+; value(3) optional.
  function grid_set_bc(self, face, bc_type, value) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    integer, intent(in) :: face, bc_type
    real(c_double), intent(in), optional :: value(3)
    integer(c_int) :: st
    st = granula_grid_set_bc(self%ptr, int(face, c_int), int(bc_type, c_int), value)
  end function grid_set_bc

  function grid_set_timestep(self, dt) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    real(c_double), intent(in) :: dt
    integer(c_int) :: st
    st = granula_grid_set_timestep(self%ptr, dt)
  end function grid_set_timestep

  function grid_step(self, nsteps) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    integer, intent(in) :: nsteps
    integer(c_int) :: st
    st = granula_grid_step(self%ptr, int(nsteps, c_int64_t))
  end function grid_step

  ! A whole cell field GRANULA_G_* (x fastest), e.g. out(3, ncells).
  function grid_get(self, field, out) result(st)
    class(granula_fluid_grid), intent(in) :: self
    integer, intent(in) :: field
    real(c_double), intent(out) :: out(*)
    integer(c_int) :: st
    st = granula_grid_get(self%ptr, int(field, c_int), out)
  end function grid_get

  function grid_set(self, field, in) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    integer, intent(in) :: field
    real(c_double), intent(in) :: in(*)
    integer(c_int) :: st
    st = granula_grid_set(self%ptr, int(field, c_int), in)
  end function grid_set

  function grid_measure(self, quantity, out) result(st)
    class(granula_fluid_grid), intent(in) :: self
    integer, intent(in) :: quantity
    real(c_double), intent(out) :: out(*)
    integer(c_int) :: st
    st = granula_grid_measure(self%ptr, int(quantity, c_int), out)
  end function grid_measure

  function grid_save(self, path) result(st)
    class(granula_fluid_grid), intent(in) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_grid_save_file(self%ptr, granula_c_string(path))
  end function grid_save

  function grid_load(self, path) result(st)
    class(granula_fluid_grid), intent(inout) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_grid_load_file(self%ptr, granula_c_string(path))
  end function grid_load

  ! ---------------------------------------------------------------- coupler
  function cpl_create(self, ctx, ps, grid) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    type(granula_context), intent(in) :: ctx
    type(granula_particle_system), intent(in) :: ps
    type(granula_fluid_grid), intent(in) :: grid
    integer(c_int) :: st
    st = granula_coupler_create(ctx%ptr, ps%ptr, grid%ptr, self%ptr)
  end function cpl_create

  function cpl_destroy(self) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer(c_int) :: st
    st = granula_coupler_destroy(self%ptr)
    if (st == GRANULA_OK) self%ptr = c_null_ptr
  end function cpl_destroy

  ! GRANULA_DRAG_*
  function cpl_set_drag(self, model) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: model
    integer(c_int) :: st
    st = granula_coupler_set_drag(self%ptr, int(model, c_int))
  end function cpl_set_drag

  ! GRANULA_CD_*
  function cpl_set_cd(self, law) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: law
    integer(c_int) :: st
    st = granula_coupler_set_cd(self%ptr, int(law, c_int))
  end function cpl_set_cd

  ! GRANULA_POROSITY_*, smoothing length (m), lower porosity clamp
  function cpl_set_porosity(self, method, smoothing_length, min_porosity) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: method
    real(c_double), intent(in) :: smoothing_length, min_porosity
    integer(c_int) :: st
    st = granula_coupler_set_porosity(self%ptr, int(method, c_int), smoothing_length, min_porosity)
  end function cpl_set_porosity

  function cpl_set_substeps(self, k) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: k
    integer(c_int) :: st
    st = granula_coupler_set_substeps(self%ptr, int(k, c_int))
  end function cpl_set_substeps

  ! GRANULA_COUPLE_SEQUENTIAL or GRANULA_COUPLE_CONCURRENT
  function cpl_set_mode(self, mode) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: mode
    integer(c_int) :: st
    st = granula_coupler_set_mode(self%ptr, int(mode, c_int))
  end function cpl_set_mode

  ! Deprecated no-op in C (the coupler takes the fluid from the grid); kept for old callers
  function cpl_set_fluid(self, density, viscosity) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    real(c_double), intent(in) :: density, viscosity
    integer(c_int) :: st
    st = granula_coupler_set_fluid(self%ptr, density, viscosity)
  end function cpl_set_fluid

  ! Deprecated no-op in C (the periodic axes are the particle box's and the grid's)
  function cpl_set_periodic(self, periodic) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: periodic(3)
    integer(c_int) :: st
    st = granula_coupler_set_periodic(self%ptr, int(periodic, c_int))
  end function cpl_set_periodic

  function cpl_update(self) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer(c_int) :: st
    st = granula_coupler_update(self%ptr)
  end function cpl_update

  ! n exchanges: each `substeps` DEM steps and one fluid step
  function cpl_step(self, n) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    integer, intent(in) :: n
    integer(c_int) :: st
    st = granula_coupler_step(self%ptr, int(n, c_int64_t))
  end function cpl_step

  ! A diagnostic GRANULA_CDIAG_* into out (1 to 3 values)
  function cpl_diagnostics(self, quantity, out) result(st)
    class(granula_fluid_coupler), intent(in) :: self
    integer, intent(in) :: quantity
    real(c_double), intent(out) :: out(*)
    integer(c_int) :: st
    st = granula_coupler_diagnostics(self%ptr, int(quantity, c_int), out)
  end function cpl_diagnostics

  ! The coupled checkpoint (coupler + its particles + its grid) to a file
  function cpl_save(self, path) result(st)
    class(granula_fluid_coupler), intent(in) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_coupler_save_file(self%ptr, granula_c_string(path))
  end function cpl_save

  ! Restart the coupler and both handles it borrows from a file
  function cpl_load(self, path) result(st)
    class(granula_fluid_coupler), intent(inout) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_coupler_load_file(self%ptr, granula_c_string(path))
  end function cpl_load

  ! ---------------------------------------------------------------- output
  function vtk_create(self, ctx) result(st)
    class(granula_vtk_writer), intent(inout) :: self
    type(granula_context), intent(in) :: ctx
    integer(c_int) :: st
    st = granula_vtk_create(ctx%ptr, self%ptr)
  end function vtk_create

  function vtk_destroy(self) result(st)
    class(granula_vtk_writer), intent(inout) :: self
    integer(c_int) :: st
    st = granula_vtk_destroy(self%ptr)
    if (st == GRANULA_OK) self%ptr = c_null_ptr
  end function vtk_destroy

  function vtk_set_compression(self, level) result(st)
    class(granula_vtk_writer), intent(inout) :: self
    integer, intent(in) :: level
    integer(c_int) :: st
    st = granula_vtk_set_compression(self%ptr, int(level, c_int))
  end function vtk_set_compression

  function vtk_save_particles(self, ps, path) result(st)
    class(granula_vtk_writer), intent(inout) :: self
    type(granula_particle_system), intent(in) :: ps
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_vtk_save_particles(self%ptr, ps%ptr, granula_c_string(path))
  end function vtk_save_particles

  function vtk_save_contacts(self, ps, path) result(st)
    class(granula_vtk_writer), intent(inout) :: self
    type(granula_particle_system), intent(in) :: ps
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_vtk_save_contacts(self%ptr, ps%ptr, granula_c_string(path))
  end function vtk_save_contacts

  function vtk_save_grid(self, grid, path) result(st)
    class(granula_vtk_writer), intent(inout) :: self
    type(granula_fluid_grid), intent(in) :: grid
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_vtk_save_grid(self%ptr, grid%ptr, granula_c_string(path))
  end function vtk_save_grid

  function pvd_create(self, ctx) result(st)
    class(granula_collection), intent(inout) :: self
    type(granula_context), intent(in) :: ctx
    integer(c_int) :: st
    st = granula_pvd_create(ctx%ptr, self%ptr)
  end function pvd_create

  function pvd_destroy(self) result(st)
    class(granula_collection), intent(inout) :: self
    integer(c_int) :: st
    st = granula_pvd_destroy(self%ptr)
    if (st == GRANULA_OK) self%ptr = c_null_ptr
  end function pvd_destroy

  function pvd_add(self, time, file) result(st)
    class(granula_collection), intent(inout) :: self
    real(c_double), intent(in) :: time
    character(len=*), intent(in) :: file
    integer(c_int) :: st
    st = granula_pvd_add(self%ptr, time, granula_c_string(file))
  end function pvd_add

  function pvd_save(self, path) result(st)
    class(granula_collection), intent(in) :: self
    character(len=*), intent(in) :: path
    integer(c_int) :: st
    st = granula_pvd_save(self%ptr, granula_c_string(path))
  end function pvd_save

end module granula
