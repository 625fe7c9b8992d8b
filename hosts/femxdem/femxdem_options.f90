! femxdem_options.f90: the command line of the Fortran femxdem driver: femxdem_options.c's
! options and defaults, as module variables.
module femxdem_options
  use, intrinsic :: iso_c_binding
  use femxdem_column, only: FX_TOP_Z_LOAD, FX_TOP_Z_STRAIN
  use femxdem_cells, only: fx_prep, itoa
  implicit none
  public

  !> Most --migrate moves of one run.
  integer, parameter :: MAX_MIGRATIONS = 16
  !> What --wire-fault does to the snapshot bytes of a migration (a test of the receiver).
  integer, parameter :: WIRE_NONE = 0, WIRE_TRUNCATE = 1, WIRE_FLIP = 2

  ! ----- the options, with femxdem_options.c's defaults -------------------------------------
  integer :: n = 4, max_iterations = 10, max_cuts = 3, top_z = FX_TOP_Z_LOAD
  real(c_double) :: height = 1.0_c_double, shear = 1e-4_c_double, normal_stress = 5000.0_c_double
  real(c_double) :: vertical_strain = 0.0_c_double, tolerance = 5.0_c_double
  real(c_double) :: probe_shear = 2.5e-5_c_double, probe_normal = 2e-6_c_double
  integer(c_int64_t) :: increments = 5, steps = 200, checkpoint_after = 0, stop_after = 0
  type(fx_prep) :: prep
  integer :: migrations = 0, wire_fault = WIRE_NONE
  integer(c_int64_t) :: mig_after(MAX_MIGRATIONS)
  integer :: mig_element(MAX_MIGRATIONS), mig_to(MAX_MIGRATIONS)
  character(len=:), allocatable :: checkpoint_dir, restart_dir, init_cell

  private :: parse_migrations, bad_option, arg

contains

  ! ----- parsing --------------------------------------------------------------------------

  !> Parse the command line: status 0 ok, 1 --help, -1 a bad option (said on stderr by
  !> the root rank).
  subroutine parse_options(root, status)
    logical, intent(in) :: root
    integer, intent(out) :: status
    integer :: i, argc, ios, p
    character(len=:), allocatable :: name, v
    status = 0
    argc = command_argument_count()
    i = 1
    do while (i <= argc)
      name = arg(i)
      if (name == '--help' .or. name == '-h') then
        if (root) write (*, '(a)') 'usage: mpirun -np K femxdem_f [options]: '// &
          'the options of femxdem --help'
        status = 1
        return
      end if
      if (name == '--homogeneous') then
        prep%homogeneous = .true.
        i = i + 1
        cycle
      end if
      if (i + 1 > argc) then
        call bad_option(root, 'missing value or unknown option', name, status)
        return
      end if
      v = arg(i + 1)
      i = i + 2
      ios = 0
      select case (name)
      case ('--elements')
        read (v, *, iostat=ios) n
        if (ios /= 0 .or. n < 1 .or. n > 1000000) ios = 1
      case ('--height')
        read (v, *, iostat=ios) height
        if (ios == 0 .and. height <= 0) ios = 1
      case ('--increments')
        read (v, *, iostat=ios) increments
        if (ios == 0 .and. increments < 0) ios = 1
      case ('--shear')
        read (v, *, iostat=ios) shear
      case ('--steps')
        read (v, *, iostat=ios) steps
        if (ios == 0 .and. (steps < 1 .or. steps > 2147483647_c_int64_t)) ios = 1
      case ('--top-z')
        if (v == 'load') then
          top_z = FX_TOP_Z_LOAD
        else if (v == 'strain') then
          top_z = FX_TOP_Z_STRAIN
        else
          ios = 1
        end if
      case ('--normal-stress')
        read (v, *, iostat=ios) normal_stress
      case ('--vertical-strain')
        read (v, *, iostat=ios) vertical_strain
      case ('--tol')
        read (v, *, iostat=ios) tolerance
        if (ios == 0 .and. tolerance <= 0) ios = 1
      case ('--max-iter')
        read (v, *, iostat=ios) max_iterations
        if (ios == 0 .and. (max_iterations < 1 .or. max_iterations > 1000)) ios = 1
      case ('--max-cuts')
        read (v, *, iostat=ios) max_cuts
        if (ios == 0 .and. (max_cuts < 0 .or. max_cuts > 20)) ios = 1
      case ('--probe-shear')
        read (v, *, iostat=ios) probe_shear
        if (ios == 0 .and. probe_shear == 0) ios = 1
      case ('--probe-normal')
        read (v, *, iostat=ios) probe_normal
        if (ios == 0 .and. probe_normal == 0) ios = 1
      case ('--particles')
        read (v, *, iostat=ios) prep%particles
        if (ios == 0 .and. prep%particles < 1) ios = 1
      case ('--scenario')
        read (v, *, iostat=ios) prep%scenario
        if (ios == 0 .and. (prep%scenario < 0 .or. prep%scenario > 3)) ios = 1
      case ('--prep-time')
        read (v, *, iostat=ios) prep%prep_time
        if (ios == 0 .and. prep%prep_time <= 0) ios = 1
      case ('--seed')
        read (v, *, iostat=ios) prep%seed
        if (ios == 0 .and. prep%seed < 0) ios = 1
        prep%has_seed = .true.
      case ('--prep-dir')
        prep%prep_dir = v
      case ('--approach')
        read (v, *, iostat=ios) prep%approach_velocity
        if (ios == 0 .and. prep%approach_velocity < 0) ios = 1
      case ('--init-cell')
        init_cell = v
      case ('--migrate')
        call parse_migrations(v, ios)
      case ('--wire-fault')
        if (v == 'none') then
          wire_fault = WIRE_NONE
        else if (v == 'truncate') then
          wire_fault = WIRE_TRUNCATE
        else if (v == 'flip') then
          wire_fault = WIRE_FLIP
        else
          ios = 1
        end if
      case ('--checkpoint')
        p = index(v, ':')
        if (p < 2 .or. p == len(v)) then
          ios = 1
        else
          read (v(1:p - 1), *, iostat=ios) checkpoint_after
          if (ios == 0 .and. checkpoint_after < 1) ios = 1
          checkpoint_dir = v(p + 1:)
        end if
      case ('--stop-after')
        read (v, *, iostat=ios) stop_after
        if (ios == 0 .and. stop_after < 1) ios = 1
      case ('--restart')
        restart_dir = v
      case default
        call bad_option(root, 'unknown option', name, status)
        return
      end select
      if (ios /= 0) then
        call bad_option(root, 'bad value of '//name, v, status)
        return
      end if
    end do
    if (len(init_cell) > 0 .and. n /= 1) then
      call bad_option(root, '--init-cell needs --elements 1', init_cell, status)
      return
    end if
    if (len(init_cell) > 0 .and. len(restart_dir) > 0) then
      call bad_option(root, '--init-cell and --restart exclude each other', init_cell, status)
      return
    end if
    do i = 1, migrations
      if (mig_element(i) >= n) then
        call bad_option(root, '--migrate: no such element', &
                        itoa(int(mig_element(i), c_int64_t)), status)
        return
      end if
    end do
  end subroutine parse_options

  ! A bad option: say so (rank 0) and set `status` to -1.
  subroutine bad_option(root, text, value, status)
    logical, intent(in) :: root
    character(len=*), intent(in) :: text, value
    integer, intent(out) :: status
    if (root) write (0, '(a)') "femxdem: "//text//": '"//value//"' (--help lists the options)"
    status = -1
  end subroutine bad_option

  function arg(i) result(text)
    integer, intent(in) :: i
    character(len=:), allocatable :: text
    integer :: length
    call get_command_argument(i, length=length)
    allocate (character(len=length) :: text)
    call get_command_argument(i, text)
  end function arg

  ! K:E:R[,K:E:R...]: after increment K move element E to rank R.
  subroutine parse_migrations(v, ios)
    character(len=*), intent(in) :: v
    integer, intent(out) :: ios
    character(len=len(v)) :: t
    integer :: i, count, values(3 * MAX_MIGRATIONS)
    t = v
    count = 1
    do i = 1, len(t)
      if (t(i:i) == ':' .or. t(i:i) == ',') then
        t(i:i) = ' '
        count = count + 1
      end if
    end do
    ios = 0
    if (mod(count, 3) /= 0 .or. count > 3 * MAX_MIGRATIONS) then
      ios = 1
      return
    end if
    read (t, *, iostat=ios) values(1:count)
    if (ios /= 0) return
    do i = 1, count / 3
      migrations = migrations + 1
      if (migrations > MAX_MIGRATIONS .or. values(3 * i - 2) < 1 .or. values(3 * i - 1) < 0 &
          .or. values(3 * i) < 0) then
        ios = 1
        return
      end if
      mig_after(migrations) = values(3 * i - 2)
      mig_element(migrations) = values(3 * i - 1)
      mig_to(migrations) = values(3 * i)
    end do
  end subroutine parse_migrations

end module femxdem_options
