! granula -- a thin object-style Fortran wrapper over the generated bind(C)
! module granula_c (bindings/fortran/gen_f03.py).  `use granula` gives both:
! every constant and raw interface of granula_c, plus
!
!   type(granula_context)          ctx%create(), ctx%destroy(), ctx%set_threads(n),
!                                  ctx%last_error(), ctx%check(status, what)
!   type(granula_particle_system)  ps%create(ctx), ps%destroy(), ps%set_timestep(dt), ...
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

end module granula
