! drive_cell.f90: drive the paper's spheres-loose shear cell from Fortran through the
! shearcell module (include/shearcell.f90) and print the whole-sample stress.
!
! usage: drive_cell [particles [t_end [rows [time_scale]]]]   (default 5000 6.0 60 1.0)
!   time_scale multiplies the protocol's shear start time (3.0 s); tests use a small value.
!
! Each output row: time (s), stage, then the 9 stress components (Pa, compression positive,
! row-major: sxx sxy sxz syx syy syz szx szy szz), printed with 17 significant digits.
program drive_cell
  use, intrinsic :: iso_c_binding
  use, intrinsic :: ieee_arithmetic, only: ieee_value, ieee_quiet_nan
  use shearcell
  implicit none

  type(ShearcellVersion) :: version
  type(ShearcellCellDef) :: def
  type(ShearcellSampleDef) :: sample
  type(ShearcellProtocol) :: protocol
  type(ShearcellMessage) :: message
  type(ShearcellMeasurement) :: m
  type(ShearcellProtocolState) :: state
  type(c_ptr) :: cell
  integer(c_int32_t) :: status
  integer(c_size_t) :: particles, total_steps, per_row, done, n, taken
  real(c_double) :: t_end, time_scale, dt
  integer :: rows, i
  character(len=64) :: arg

  particles = 5000_c_size_t
  t_end = 6.0_c_double
  rows = 60
  time_scale = 1.0_c_double
  if (command_argument_count() >= 1) then
    call get_command_argument(1, arg)
    read (arg, *) particles
  end if
  if (command_argument_count() >= 2) then
    call get_command_argument(2, arg)
    read (arg, *) t_end
  end if
  if (command_argument_count() >= 3) then
    call get_command_argument(3, arg)
    read (arg, *) rows
  end if
  if (command_argument_count() >= 4) then
    call get_command_argument(4, arg)
    read (arg, *) time_scale
  end if

  ! The getters that cannot fail return their derived type by value (a bind(c) function
  ! result); the calls that can fail return a status.
  version = shearcell_version()
  write (*, '(a, i0, ".", i0, ".", i0)') "shearcell ", version%major, version%minor, version%patch
  def = shearcell_cell_def_default()
  write (*, '(a, 3es25.16e3, 2(1x, i0))') "default cell: length_x top_z k_n ", def%length_x, &
      def%top_z, def%law%normal_stiffness, def%side_walls, def%manifold

  ! The paper's sample at this count: the cell side scales with the cube root of the count,
  ! which keeps the paper's solid fraction.
  call check(shearcell_sample_scaled(SHEARCELL_SCENARIO_SPHERES_LOOSE, particles, sample), "sample")
  call check(shearcell_protocol_default(sample, protocol), "protocol")
  protocol%shear_start_time = protocol%shear_start_time * time_scale

  status = shearcell_cell_create_scenario(sample, protocol, cell, message)
  if (status /= SHEARCELL_STATUS_OK) then
    write (*, '(a)') "cannot create the sample: " // shearcell_message_text(message)
    stop 1
  end if

  ! A refused call: the status, the handle's message, and the state is unchanged.
  call check(shearcell_cell_time_step(cell, dt), "time step")
  status = shearcell_cell_set_time_step(cell, -1.0_c_double)
  write (*, '(a)') "refused: " // shearcell_status_text(status)
  write (*, '(a)') "message: " // shearcell_last_error_text(cell)
  ! Vectors go by value: no gravity (as in the paper), and a NaN component is refused by name.
  call check(shearcell_cell_set_gravity(cell, ShearcellVec3(0.0_c_double, 0.0_c_double, 0.0_c_double)), &
             "gravity")
  status = shearcell_cell_set_gravity(cell, &
      ShearcellVec3(0.0_c_double, ieee_value(0.0_c_double, ieee_quiet_nan), 0.0_c_double))
  write (*, '(a)') "refused: " // shearcell_status_text(status)
  write (*, '(a)') "message: " // shearcell_last_error_text(cell)

  total_steps = int(ceiling(t_end / dt), c_size_t)
  per_row = max(1_c_size_t, total_steps / int(rows, c_size_t))
  done = 0
  do while (done < total_steps)
    n = min(per_row, total_steps - done)
    call check(shearcell_cell_protocol_step(cell, n, taken), "protocol step")
    done = done + taken
    call check(shearcell_cell_measure_cell(cell, m), "measure")
    call check(shearcell_cell_protocol_state(cell, state), "state")
    write (*, '(es25.16e3, i3, 9es25.16e3)') m%time, state%stage, (m%stress(i), i = 1, 9)
  end do

  call check(shearcell_cell_destroy(cell), "destroy")

contains

  subroutine check(status, what)
    integer(c_int32_t), intent(in) :: status
    character(len=*), intent(in) :: what
    if (status /= SHEARCELL_STATUS_OK) then
      write (*, '(a)') what // " failed: " // shearcell_status_text(status)
      if (c_associated(cell)) write (*, '(a)') "  " // shearcell_last_error_text(cell)
      stop 1
    end if
  end subroutine check

end program drive_cell
