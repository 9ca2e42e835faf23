! Test of the Fortran binding (run by make check): the generated constants
! agree with the library, strings cross the interface null-terminated, errors
! come back as statuses with the library's message.
program test_granula
  use, intrinsic :: iso_c_binding
  use granula
  implicit none
  type(granula_context) :: ctx
  integer(c_int) :: st, nthreads
  integer :: failures = 0

  ! compile-time constants generated from granula.h == the linked library
  call expect(granula_version_number() == GRANULA_HEADER_VERSION_NUMBER, "version number")
  call expect(granula_version() == GRANULA_HEADER_VERSION_STRING, "version string")
  call expect(granula_status(GRANULA_OK) == "GRANULA_OK", "GRANULA_OK name")
  call expect(granula_status(GRANULA_E_NOMEM) == "GRANULA_E_NOMEM", "E_NOMEM name")
  call expect(granula_status(GRANULA_E_INVALID) == "GRANULA_E_INVALID", "E_INVALID name")
  call expect(granula_status(GRANULA_E_FORMAT) == "GRANULA_E_FORMAT", "E_FORMAT name")
  call expect(granula_status(GRANULA_E_UNSUPPORTED) == "GRANULA_E_UNSUPPORTED", "E_UNSUPPORTED name")
  call expect(granula_f_string(granula_strerror(GRANULA_E_NOMEM)) == "out of memory", "strerror")

  call ctx%check(ctx%create(), "create")
  call expect(c_associated(ctx%ptr), "context handle")
  call expect(ctx%last_error() == "", "no error yet")

  ! an invalid argument: status and message (which names the function)
  st = ctx%set_threads(-3)
  call expect(st == GRANULA_E_INVALID, "set_threads(-3) is E_INVALID")
  call expect(index(ctx%last_error(), "granula_ctx_set_threads") > 0, "message names the function")
  call ctx%check(granula_ctx_clear_error(ctx%ptr), "clear_error")
  call expect(ctx%last_error() == "", "cleared")

  ! a scalar output argument
  call ctx%check(ctx%set_threads(2), "set_threads(2)")
  call ctx%check(granula_ctx_get_threads(ctx%ptr, nthreads), "get_threads")
  call expect(nthreads == 2, "get_threads gives 2")
  ! an absent optional argument passes NULL, which the C side refuses
  call expect(granula_ctx_get_threads(ctx%ptr) == GRANULA_E_INVALID, "NULL output refused")

  ! the grid and its VTK output through the wrapper (values are compared in
  ! the C suite io and with VTK's reader in test_vtk.py; here: the calls work)
  block
    type(granula_fluid_grid) :: grid
    type(granula_vtk_writer) :: vtk
    real(c_double) :: por(4 * 3 * 2), back(4 * 3 * 2)
    logical :: there
    integer :: i
    call ctx%check(grid%create(ctx, [4, 3, 2], [0d0, 0d0, 0d0], [1d0, 0.75d0, 0.5d0]), "grid create")
    por = [(0.4d0 + 0.01d0 * i, i = 1, size(por))]
    call ctx%check(grid%set(GRANULA_G_POROSITY, por), "grid set")
    call ctx%check(grid%get(GRANULA_G_POROSITY, back), "grid get")
    call expect(all(transfer(back, 0_c_int64_t, size(back)) == transfer(por, 0_c_int64_t, size(por))), &
                "porosity round trip through the binding")
    call ctx%check(vtk%create(ctx), "vtk create")
    call ctx%check(vtk%save_grid(grid, "test_granula_grid.vti"), "save_grid")
    inquire (file="test_granula_grid.vti", exist=there)
    call expect(there, "the .vti file was written")
    call expect(vtk%save_grid(grid, "no/such/dir/x.vti") == GRANULA_E_IO, "a bad path gives E_IO")
    call expect(index(ctx%last_error(), "no/such/dir") > 0, "the message names the path")
    call ctx%check(vtk%destroy(), "vtk destroy")
    call ctx%check(grid%destroy(), "grid destroy")
  end block

  call ctx%check(ctx%destroy(), "destroy")
  call expect(.not. c_associated(ctx%ptr), "destroyed")

  if (failures > 0) then
    write (*, '(a, i0, a)') "test_granula (Fortran): ", failures, " FAILED"
    error stop 1
  end if
  write (*, '(a)') "test_granula (Fortran): all passed"

contains

  subroutine expect(cond, what)
    logical, intent(in) :: cond
    character(len=*), intent(in) :: what
    if (.not. cond) then
      write (*, '(2a)') "FAIL: ", what
      failures = failures + 1
    end if
  end subroutine expect

end program test_granula
