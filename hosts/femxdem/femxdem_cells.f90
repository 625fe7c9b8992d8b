! femxdem_cells.f90: the shearcell RVEs of the Fortran femxdem driver (no MPI), as
! rve_cells.c: one handle per Gauss point, its converged state kept as snapshot bytes,
! trials from it, and the cell files (the same format, so the C and Fortran drivers share
! preparation caches and checkpoints: rve_cells.h). Also the text formats both drivers
! print: C's %.17g (g17) and %016llx (hex16).
module femxdem_cells
  use, intrinsic :: iso_c_binding
  use shearcell
  implicit none
  private

  !> A failure: the shearcell status (-1 for the driver's own errors) and a message.
  type, public :: fx_error
    integer :: status = 0
    character(len=2048) :: text = ''
  end type fx_error

  !> How a Gauss point's sample is prepared (as c_examples/rve.c does).
  type, public :: fx_prep
    integer(c_int32_t) :: scenario = SHEARCELL_SCENARIO_SPHERES_DENSE
    integer(c_size_t) :: particles = 300
    real(c_double) :: prep_time = 0.3_c_double     ! s
    real(c_double) :: approach_velocity = -1.0_c_double ! m/s; < 0: the protocol's
    logical :: has_seed = .false.
    integer(c_int64_t) :: seed = 0                 ! element e uses seed + e
    logical :: homogeneous = .false.
    character(len=:), allocatable :: prep_dir      ! cache directory ('' : none)
  end type fx_prep

  !> One RVE: its handle, capacity and converged state.
  type, public :: fx_rve
    integer :: element = -1
    type(c_ptr) :: cell = c_null_ptr
    type(ShearcellCapacity) :: capacity
    integer(c_int8_t), allocatable :: kept(:)
    integer(c_size_t) :: kept_length = 0
    integer(c_int64_t) :: trials = 0, dem_steps = 0
  end type fx_rve

  character(len=8), parameter :: CELL_MAGIC = 'FXDMCELL'
  integer(c_int64_t), parameter :: CELL_VERSION = 1

  interface
    function c_rename(old, new) bind(c, name="rename") result(status)
      import :: c_char, c_int
      character(kind=c_char), intent(in) :: old(*), new(*)
      integer(c_int) :: status
    end function c_rename
    function c_getpid() bind(c, name="getpid") result(pid)
      import :: c_int
      integer(c_int) :: pid
    end function c_getpid
  end interface

  public :: fx_fail, fx_host_fail, fx_prep_seed, fx_rve_keep, fx_rve_from_bytes, fx_rve_prepare, &
            fx_rve_rollback, fx_rve_trial, fx_rve_measure, fx_rve_time_step, &
            fx_rve_set_time_step, fx_rve_hash, fx_rve_destroy, fx_cell_file_write, &
            fx_cell_file_read, fx_rve_write_file, fx_rve_read_file, g17, hex16, itoa, &
            fx_rename

contains

  !> C's printf("%.17g", x) for a finite x.
  function g17(x) result(s)
    real(c_double), intent(in) :: x
    character(len=:), allocatable :: s
    character(len=40) :: buf
    character(len=17) :: d
    character(len=:), allocatable :: frac, sign
    integer :: ex, last
    if (x == 0.0_c_double) then
      s = '0'
      if (sign_bit_set(x)) s = '-0'
      return
    end if
    write (buf, '(ES25.16E4)') x
    buf = adjustl(buf)
    sign = ''
    if (buf(1:1) == '-') then
      sign = '-'
      buf = buf(2:)
    end if
    d = buf(1:1)//buf(3:18)
    read (buf(20:24), '(I5)') ex
    if (ex < -4 .or. ex >= 17) then
      frac = strip(d(2:17))
      s = sign//d(1:1)
      if (len(frac) > 0) s = s//'.'//frac
      if (ex < 0) then
        s = s//'e-'
      else
        s = s//'e+'
      end if
      if (abs(ex) < 10) s = s//'0'
      s = s//itoa(int(abs(ex), c_int64_t))
    else if (ex >= 0) then
      frac = strip(d(ex + 2:17))
      s = sign//d(1:ex + 1)
      if (len(frac) > 0) s = s//'.'//frac
    else
      last = len_trim(strip(d))
      s = sign//'0.'//repeat('0', -ex - 1)//d(1:last)
    end if
  contains
    function strip(t) result(r)
      character(len=*), intent(in) :: t
      character(len=:), allocatable :: r
      integer :: n
      n = len(t)
      do while (n > 0)
        if (t(n:n) /= '0') exit
        n = n - 1
      end do
      r = t(1:n)
    end function strip
    logical function sign_bit_set(v)
      real(c_double), intent(in) :: v
      sign_bit_set = transfer(v, 0_c_int64_t) < 0
    end function sign_bit_set
  end function g17

  !> C's printf("%016llx", h) of the bits of h.
  function hex16(h) result(s)
    integer(c_int64_t), intent(in) :: h
    character(len=16) :: s
    character(len=16), parameter :: DIGITS = '0123456789abcdef'
    integer :: k, nibble
    do k = 0, 15
      nibble = int(ibits(h, 4 * (15 - k), 4))
      s(k + 1:k + 1) = DIGITS(nibble + 1:nibble + 1)
    end do
  end function hex16

  !> An integer as text (I0).
  function itoa(i) result(s)
    integer(c_int64_t), intent(in) :: i
    character(len=:), allocatable :: s
    character(len=24) :: buf
    write (buf, '(I0)') i
    s = trim(buf)
  end function itoa

  !> Record a failed shearcell call: "<what>: <status>: <the handle's last error>".
  integer function fx_fail(error, status, cell, what) result(out)
    type(fx_error), intent(inout) :: error
    integer(c_int32_t), intent(in) :: status
    type(c_ptr), intent(in) :: cell
    character(len=*), intent(in) :: what
    character(len=:), allocatable :: last
    last = ''
    if (c_associated(cell)) last = shearcell_last_error_text(cell)
    error%status = int(status)
    if (len(last) > 0) then
      error%text = what//': '//shearcell_status_text(status)//': '//last
    else
      error%text = what//': '//shearcell_status_text(status)
    end if
    out = error%status
  end function fx_fail

  !> Record a failure of the driver itself (status -1): "<path>: <what>".
  integer function fx_host_fail(error, what, path) result(out)
    type(fx_error), intent(inout) :: error
    character(len=*), intent(in) :: what, path
    error%status = -1
    error%text = path//': '//what
    out = -1
  end function fx_host_fail

  !> The seed of element `element`'s sample.
  integer(c_int64_t) function fx_prep_seed(prep, element) result(seed)
    type(fx_prep), intent(in) :: prep
    integer, intent(in) :: element
    type(ShearcellSampleDef) :: sample
    integer(c_int32_t) :: s
    seed = prep%seed
    if (.not. prep%has_seed) then
      s = shearcell_sample_scaled(prep%scenario, prep%particles, sample)
      seed = sample%seed
    end if
    if (.not. prep%homogeneous) seed = seed + int(element, c_int64_t)
  end function fx_prep_seed

  !> Keep the current state as the converged one (a snapshot into `kept`).
  integer function fx_rve_keep(rve, error) result(out)
    type(fx_rve), intent(inout) :: rve
    type(fx_error), intent(inout) :: error
    integer(c_size_t) :: size, written
    integer(c_int32_t) :: s
    out = 0
    s = shearcell_cell_snapshot_size(rve%cell, size)
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, rve%cell, 'snapshot size')
      return
    end if
    if (.not. allocated(rve%kept)) then
      allocate (rve%kept(size))
    else if (int(size, c_size_t) > size_of(rve%kept)) then
      deallocate (rve%kept)
      allocate (rve%kept(size))
    end if
    s = shearcell_cell_write_snapshot(rve%cell, rve%kept, size_of(rve%kept), written)
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, rve%cell, 'write snapshot')
      return
    end if
    rve%kept_length = written
  end function fx_rve_keep

  integer(c_size_t) function size_of(bytes)
    integer(c_int8_t), intent(in) :: bytes(:)
    size_of = int(size(bytes), c_size_t)
  end function size_of

  !> A fresh handle of `capacity` restored from snapshot bytes; the state is kept. On a
  !> failure (a refused snapshot: BAD_SNAPSHOT, CAPACITY_EXCEEDED) `rve` holds no handle.
  integer function fx_rve_from_bytes(rve, element, capacity, bytes, length, error) result(out)
    type(fx_rve), intent(inout) :: rve
    integer, intent(in) :: element
    type(ShearcellCapacity), intent(in) :: capacity
    integer(c_int8_t), intent(in) :: bytes(:)
    integer(c_size_t), intent(in) :: length
    type(fx_error), intent(inout) :: error
    type(ShearcellCellDef) :: def
    type(ShearcellMessage) :: message
    integer(c_int32_t) :: s
    call fx_rve_destroy(rve)
    rve%element = element
    rve%capacity = capacity
    rve%trials = 0
    rve%dem_steps = 0
    def = shearcell_cell_def_default()
    s = shearcell_cell_create(def, capacity, rve%cell, message)
    if (s /= SHEARCELL_STATUS_OK) then
      rve%cell = c_null_ptr
      error%status = int(s)
      error%text = 'create a fresh cell: '//shearcell_status_text(s)//': '// &
                   shearcell_message_text(message)
      out = error%status
      return
    end if
    s = shearcell_cell_restore_snapshot(rve%cell, bytes, length)
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, rve%cell, 'restore the snapshot')
      call fx_rve_destroy(rve)
      return
    end if
    out = fx_rve_keep(rve, error)
    if (out /= 0) call fx_rve_destroy(rve)
  end function fx_rve_from_bytes

  ! The cache file of a prepared sample (rve_cells.c's name, so both drivers share it).
  function prep_path(prep, element) result(path)
    type(fx_prep), intent(in) :: prep
    integer, intent(in) :: element
    character(len=:), allocatable :: path
    path = prep%prep_dir//'/prep_s'//itoa(int(prep%scenario, c_int64_t))//'_n'// &
           itoa(int(prep%particles, c_int64_t))//'_seed'//itoa(fx_prep_seed(prep, element))// &
           '_t'//g17(prep%prep_time)//'_v'//g17(prep%approach_velocity)//'.cell'
  end function prep_path

  !> Prepare element `element`'s sample (or load it from the cache) and keep its state.
  integer function fx_rve_prepare(rve, prep, element, error) result(out)
    type(fx_rve), intent(inout) :: rve
    type(fx_prep), intent(in) :: prep
    integer, intent(in) :: element
    type(fx_error), intent(inout) :: error
    type(ShearcellSampleDef) :: sample
    type(ShearcellProtocol) :: protocol
    type(ShearcellMessage) :: message
    type(ShearcellCellInfo) :: info
    character(len=:), allocatable :: path
    integer(c_int32_t) :: s
    real(c_double) :: dt
    logical :: cached
    out = 0
    path = ''
    if (len(prep%prep_dir) > 0) then
      path = prep_path(prep, element)
      inquire (file=path, exist=cached)
      if (cached) then
        out = fx_rve_read_file(rve, element, path, error)
        return
      end if
    end if
    call fx_rve_destroy(rve)
    rve%element = element
    ! The paper's sample at this count, compressed under its protocol without shear.
    s = shearcell_sample_scaled(prep%scenario, prep%particles, sample)
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, c_null_ptr, 'sample')
      return
    end if
    sample%seed = fx_prep_seed(prep, element)
    s = shearcell_protocol_default(sample, protocol)
    protocol%load_change_time = 0.5_c_double * prep%prep_time
    protocol%friction_start_time = 0.5_c_double * prep%prep_time
    protocol%shear_start_time = 1.0e9_c_double ! never: compression only
    if (prep%approach_velocity >= 0.0_c_double) protocol%approach_velocity = prep%approach_velocity
    s = shearcell_cell_create_scenario(sample, protocol, rve%cell, message)
    if (s /= SHEARCELL_STATUS_OK) then
      rve%cell = c_null_ptr
      error%status = int(s)
      error%text = 'create the sample: '//shearcell_status_text(s)//': '// &
                   shearcell_message_text(message)
      out = error%status
      return
    end if
    s = shearcell_cell_time_step(rve%cell, dt)
    if (s == SHEARCELL_STATUS_OK) then
      s = shearcell_cell_protocol_step(rve%cell, int(ceiling(prep%prep_time / dt), c_size_t))
    end if
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, rve%cell, 'preparation')
      return
    end if
    s = shearcell_cell_info(rve%cell, info)
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, rve%cell, 'info')
      return
    end if
    rve%capacity = info%capacity
    out = fx_rve_keep(rve, error)
    if (out == 0 .and. len(path) > 0) out = fx_rve_write_file(rve, path, error)
  end function fx_rve_prepare

  !> Return to the kept state.
  integer function fx_rve_rollback(rve, error) result(out)
    type(fx_rve), intent(inout) :: rve
    type(fx_error), intent(inout) :: error
    integer(c_int32_t) :: s
    out = 0
    s = shearcell_cell_restore_snapshot(rve%cell, rve%kept, rve%kept_length)
    if (s /= SHEARCELL_STATUS_OK) out = fx_fail(error, s, rve%cell, 'rollback')
  end function fx_rve_rollback

  !> A trial from the kept state: restore it, then apply `dh` (row-major, tension positive)
  !> over `steps` DEM steps; `m` receives the whole-cell measurement.
  integer function fx_rve_trial(rve, dh, steps, m, error) result(out)
    type(fx_rve), intent(inout) :: rve
    real(c_double), intent(in) :: dh(9)
    integer(c_size_t), intent(in) :: steps
    type(ShearcellMeasurement), intent(out) :: m
    type(fx_error), intent(inout) :: error
    integer(c_int32_t) :: s
    out = fx_rve_rollback(rve, error)
    if (out /= 0) return
    rve%trials = rve%trials + 1
    rve%dem_steps = rve%dem_steps + int(steps, c_int64_t)
    s = shearcell_cell_apply_strain_increment(rve%cell, dh, steps, 0_c_int32_t, m)
    if (s /= SHEARCELL_STATUS_OK) out = fx_fail(error, s, rve%cell, 'strain increment')
  end function fx_rve_trial

  !> Measure the whole cell now (Pa, compression positive).
  integer function fx_rve_measure(rve, m, error) result(out)
    type(fx_rve), intent(in) :: rve
    type(ShearcellMeasurement), intent(out) :: m
    type(fx_error), intent(inout) :: error
    integer(c_int32_t) :: s
    out = 0
    s = shearcell_cell_measure_cell(rve%cell, m)
    if (s /= SHEARCELL_STATUS_OK) out = fx_fail(error, s, rve%cell, 'measure')
  end function fx_rve_measure

  !> The cell's time step, s.
  integer function fx_rve_time_step(rve, dt, error) result(out)
    type(fx_rve), intent(in) :: rve
    real(c_double), intent(out) :: dt
    type(fx_error), intent(inout) :: error
    integer(c_int32_t) :: s
    out = 0
    s = shearcell_cell_time_step(rve%cell, dt)
    if (s /= SHEARCELL_STATUS_OK) out = fx_fail(error, s, rve%cell, 'time step')
  end function fx_rve_time_step

  !> Set the time step (left alone when it already is `dt`) and keep the state.
  integer function fx_rve_set_time_step(rve, dt, error) result(out)
    type(fx_rve), intent(inout) :: rve
    real(c_double), intent(in) :: dt
    type(fx_error), intent(inout) :: error
    real(c_double) :: current
    integer(c_int32_t) :: s
    out = fx_rve_time_step(rve, current, error)
    if (out /= 0 .or. current == dt) return
    s = shearcell_cell_set_time_step(rve%cell, dt)
    if (s /= SHEARCELL_STATUS_OK) then
      out = fx_fail(error, s, rve%cell, 'set time step')
      return
    end if
    out = fx_rve_keep(rve, error)
  end function fx_rve_set_time_step

  !> The state hash of the cell now.
  integer function fx_rve_hash(rve, hash, error) result(out)
    type(fx_rve), intent(in) :: rve
    integer(c_int64_t), intent(out) :: hash
    type(fx_error), intent(inout) :: error
    integer(c_int32_t) :: s
    out = 0
    s = shearcell_cell_state_hash(rve%cell, hash)
    if (s /= SHEARCELL_STATUS_OK) out = fx_fail(error, s, rve%cell, 'state hash')
  end function fx_rve_hash

  !> Destroy the handle and free the kept bytes.
  subroutine fx_rve_destroy(rve)
    type(fx_rve), intent(inout) :: rve
    integer(c_int32_t) :: s
    if (c_associated(rve%cell)) s = shearcell_cell_destroy(rve%cell)
    rve%cell = c_null_ptr
    if (allocated(rve%kept)) deallocate (rve%kept)
    rve%kept_length = 0
  end subroutine fx_rve_destroy

  !> rename(2) of `old` to `new`; .true. on success.
  logical function fx_rename(old, new)
    character(len=*), intent(in) :: old, new
    fx_rename = c_rename(old//c_null_char, new//c_null_char) == 0
  end function fx_rename

  !> Write a cell file (rve_cells.h) of `capacity` and snapshot bytes, through a
  !> temporary file of this process and a rename.
  integer function fx_cell_file_write(path, capacity, bytes, length, error) result(out)
    character(len=*), intent(in) :: path
    type(ShearcellCapacity), intent(in) :: capacity
    integer(c_int8_t), intent(in) :: bytes(:)
    integer(c_size_t), intent(in) :: length
    type(fx_error), intent(inout) :: error
    character(len=:), allocatable :: tmp
    integer :: u, ios
    out = 0
    tmp = path//'.'//itoa(int(c_getpid(), c_int64_t))//'.tmp'
    open (newunit=u, file=tmp, access='stream', form='unformatted', status='replace', &
          action='write', iostat=ios)
    if (ios /= 0) then
      out = fx_host_fail(error, 'cannot create the file', tmp)
      return
    end if
    write (u, iostat=ios) CELL_MAGIC, CELL_VERSION, int(capacity%particles, c_int64_t), &
      int(capacity%sphere_pairs, c_int64_t), int(capacity%shape_pairs, c_int64_t), &
      int(capacity%wall_contacts, c_int64_t), int(capacity%bins, c_int64_t), &
      int(capacity%shapes, c_int64_t), int(length, c_int64_t), bytes(1:length)
    close (u)
    if (ios /= 0 .or. .not. fx_rename(tmp, path)) then
      out = fx_host_fail(error, 'cannot write the file', path)
    end if
  end function fx_cell_file_write

  !> Read a cell file into `capacity` and `bytes` (allocated here).
  integer function fx_cell_file_read(path, capacity, bytes, length, error) result(out)
    character(len=*), intent(in) :: path
    type(ShearcellCapacity), intent(out) :: capacity
    integer(c_int8_t), allocatable, intent(out) :: bytes(:)
    integer(c_size_t), intent(out) :: length
    type(fx_error), intent(inout) :: error
    character(len=8) :: magic
    integer(c_int64_t) :: header(8), file_size
    integer :: u, ios
    out = 0
    length = 0
    open (newunit=u, file=path, access='stream', form='unformatted', status='old', &
          action='read', iostat=ios)
    if (ios /= 0) then
      out = fx_host_fail(error, 'cannot open the cell file', path)
      return
    end if
    inquire (unit=u, size=file_size)
    read (u, iostat=ios) magic, header
    if (ios /= 0) then
      close (u)
      out = fx_host_fail(error, 'not a femxdem cell file (shorter than its header)', path)
      return
    end if
    if (magic /= CELL_MAGIC .or. header(1) /= CELL_VERSION) then
      close (u)
      out = fx_host_fail(error, 'not a femxdem cell file (magic or version)', path)
      return
    end if
    if (file_size - 72 /= header(8) .or. header(8) < 0) then
      close (u)
      out = fx_host_fail(error, 'truncated cell file (the snapshot length disagrees)', path)
      return
    end if
    capacity%particles = int(header(2), c_size_t)
    capacity%sphere_pairs = int(header(3), c_size_t)
    capacity%shape_pairs = int(header(4), c_size_t)
    capacity%wall_contacts = int(header(5), c_size_t)
    capacity%bins = int(header(6), c_size_t)
    capacity%shapes = int(header(7), c_size_t)
    length = int(header(8), c_size_t)
    allocate (bytes(max(length, 1_c_size_t)))
    read (u, iostat=ios) bytes(1:length)
    close (u)
    if (ios /= 0) out = fx_host_fail(error, 'cannot read the snapshot', path)
  end function fx_cell_file_read

  !> Write the kept state to `path` as a cell file.
  integer function fx_rve_write_file(rve, path, error) result(out)
    type(fx_rve), intent(in) :: rve
    character(len=*), intent(in) :: path
    type(fx_error), intent(inout) :: error
    out = fx_cell_file_write(path, rve%capacity, rve%kept, rve%kept_length, error)
  end function fx_rve_write_file

  !> Load a cell file into a fresh handle (fx_rve_from_bytes).
  integer function fx_rve_read_file(rve, element, path, error) result(out)
    type(fx_rve), intent(inout) :: rve
    integer, intent(in) :: element
    character(len=*), intent(in) :: path
    type(fx_error), intent(inout) :: error
    type(ShearcellCapacity) :: capacity
    integer(c_int8_t), allocatable :: bytes(:)
    integer(c_size_t) :: length
    out = fx_cell_file_read(path, capacity, bytes, length, error)
    if (out /= 0) return
    out = fx_rve_from_bytes(rve, element, capacity, bytes, length, error)
    if (out /= 0) error%text = path//': '//trim(error%text)
  end function fx_rve_read_file

end module femxdem_cells
