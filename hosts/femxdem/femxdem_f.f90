! femxdem_f.f90: the femxdem driver in Fortran 2008 with iso_c_binding and mpi_f08 (the
! shearcell module's optional bind(c) arguments need -std=f2018 or none). The same scheme,
! options and output as femxdem.c, operation for operation, so that both print the same
! lines bit for bit (docs/femxdem.md): a 1D FE column under simple shear, one shearcell RVE
! per Gauss point, a block split over the ranks, a modified Newton iteration per macro
! increment with rollback from the snapshots, migration of cells through their snapshot
! bytes, checkpoints and restarts through the cell files of rve_cells.h.
!
! usage: mpirun -np K femxdem_f [options]   (the options of femxdem --help)
program femxdem_f
  use, intrinsic :: iso_c_binding
  use mpi_f08
  use shearcell
  use femxdem_column
  use femxdem_cells
  use femxdem_options
  implicit none

  ! Doubles per element in the exchange: status, stress (9), tangent (4).
  integer, parameter :: RECORD = 14

  ! ----- the run (the column state is the same on every rank) --------------------------------
  type(fx_column) :: column
  integer :: rank, ranks
  integer, allocatable :: owner(:), counts(:), displs(:)
  type(fx_rve), allocatable :: rve(:)
  real(c_double), allocatable :: rec(:), packed(:), gathered(:), u(:), du(:), du_prev(:), &
                                 du_sum(:), inc(:), inc_sum(:), s(:), tangent(:), g(:), &
                                 delta(:), work(:)
  logical :: have_prev = .false.
  real(c_double) :: prev_top_x = 0.0_c_double, dt = 0.0_c_double, time = 0.0_c_double
  integer(c_int64_t) :: done = 0, k
  ! Wall time per activity, s (as femxdem.c's Timers).
  real(c_double) :: t_prep = 0, t_rve = 0, t_wait = 0, t_comm = 0, t_solve = 0, t_io = 0, start
  integer :: status, m, e

  call MPI_Init()
  start = MPI_Wtime()
  call MPI_Comm_rank(MPI_COMM_WORLD, rank)
  call MPI_Comm_size(MPI_COMM_WORLD, ranks)
  prep%prep_dir = ''
  checkpoint_dir = ''
  restart_dir = ''
  init_cell = ''
  call parse_options(rank == 0, status)
  if (status /= 0) then
    call MPI_Finalize()
    if (status == 1) stop
    stop 2, quiet=.true.
  end if
  do m = 1, migrations
    if (mig_to(m) >= ranks) then
      if (rank == 0) write (0, '(a)') 'femxdem: --migrate: rank '//itoa(int(mig_to(m), c_int64_t)) &
        //' does not exist ('//itoa(int(ranks, c_int64_t))//' ranks)'
      call MPI_Finalize()
      stop 2, quiet=.true.
    end if
  end do
  call fx_column_init(column, n, height, top_z, normal_stress)
  call allocate_run()
  call block_split()
  if (rank == 0) then
    write (*, '(a)') 'config,driver=fortran,ranks='//itoa(int(ranks, c_int64_t))//',elements='// &
      itoa(int(n, c_int64_t))//',increments='//itoa(increments)//',shear='//g17(shear)// &
      ',steps='//itoa(steps)//',particles='//itoa(int(prep%particles, c_int64_t))
  end if
  if (len(restart_dir) > 0) then
    status = restart(restart_dir)
  else
    status = prepare()
    if (status == 0) then
      if (rank == 0) write (*, '(a)') 'dt,'//g17(dt)
      call initial_state()
    end if
  end if
  k = done + 1
  do while (status == 0 .and. k <= increments)
    if (.not. increment(k)) then
      if (rank == 0) write (0, '(a)') 'femxdem: increment '//itoa(k)//' failed; stopping'
      status = 3
      exit
    end if
    do m = 1, migrations
      if (mig_after(m) == k) call migrate(mig_element(m), mig_to(m))
    end do
    if (len(checkpoint_dir) > 0 .and. checkpoint_after == k) then
      if (checkpoint(checkpoint_dir) /= 0) status = 2
    end if
    if (stop_after == k) exit
    k = k + 1
  end do
  call print_timing(MPI_Wtime() - start)
  do e = 0, n - 1
    call fx_rve_destroy(rve(e))
  end do
  call MPI_Finalize()
  if (status /= 0) then
    if (status == 3) stop 3, quiet=.true.
    stop 2, quiet=.true.
  end if

contains

  ! ----- ownership and the exchange -------------------------------------------------------

  subroutine allocate_run()
    integer :: nodes
    nodes = 2 * (n + 1)
    allocate (owner(0:n - 1), rve(0:n - 1), counts(0:ranks - 1), displs(0:ranks - 1))
    allocate (rec(0:RECORD * n - 1), packed(0:RECORD * n - 1), gathered(0:RECORD * n - 1))
    allocate (u(0:nodes - 1), du(0:nodes - 1), du_prev(0:nodes - 1), du_sum(0:nodes - 1))
    allocate (inc(0:2 * n - 1), inc_sum(0:2 * n - 1), s(0:2 * n - 1), tangent(0:4 * n - 1))
    allocate (g(0:2 * n - 1), delta(0:2 * n - 1), work(fx_solve_work_doubles(column)))
    rec = 0
    u = 0
    du = 0
    du_prev = 0
    du_sum = 0
    inc = 0
    inc_sum = 0
    s = 0
    tangent = 0
    g = 0
    delta = 0
  end subroutine allocate_run

  subroutine block_split()
    integer :: r, first, last
    do r = 0, ranks - 1
      first = int(int(r, c_int64_t) * n / ranks)
      last = int(int(r + 1, c_int64_t) * n / ranks)
      owner(first:last - 1) = r
    end do
  end subroutine block_split

  logical function owns(element)
    integer, intent(in) :: element
    owns = owner(element) == rank
  end function owns

  subroutine report(error, element)
    type(fx_error), intent(in) :: error
    integer, intent(in) :: element
    write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))//': element '// &
      itoa(int(element, c_int64_t))//': '//trim(error%text)
  end subroutine report

  ! Whether any rank failed (a collective every rank must call).
  logical function any_failed(failed)
    logical, intent(in) :: failed
    integer :: mine, global
    real(c_double) :: t0
    t0 = MPI_Wtime()
    mine = merge(1, 0, failed)
    call MPI_Allreduce(mine, global, 1, MPI_INTEGER, MPI_MAX, MPI_COMM_WORLD)
    t_comm = t_comm + (MPI_Wtime() - t0)
    any_failed = global /= 0
  end function any_failed

  ! Element counts per rank (times `per`) and their displacements.
  subroutine layout(per)
    integer, intent(in) :: per
    integer :: r, el
    counts = 0
    do el = 0, n - 1
      counts(owner(el)) = counts(owner(el)) + per
    end do
    displs(0) = 0
    do r = 1, ranks - 1
      displs(r) = displs(r - 1) + counts(r - 1)
    end do
  end subroutine layout

  ! Gather every element's record on every rank, each rank sending its own in element order.
  subroutine exchange()
    integer :: el, r, j
    real(c_double) :: t0
    t0 = MPI_Wtime()
    call MPI_Barrier(MPI_COMM_WORLD) ! timed apart: the wait for the slowest rank
    t_wait = t_wait + (MPI_Wtime() - t0)
    t0 = MPI_Wtime()
    call layout(RECORD)
    j = 0
    do el = 0, n - 1
      if (owns(el)) then
        packed(j * RECORD:(j + 1) * RECORD - 1) = rec(el * RECORD:(el + 1) * RECORD - 1)
        j = j + 1
      end if
    end do
    call MPI_Allgatherv(packed, j * RECORD, MPI_DOUBLE_PRECISION, gathered, counts, displs, &
                        MPI_DOUBLE_PRECISION, MPI_COMM_WORLD)
    do r = 0, ranks - 1
      j = 0
      do el = 0, n - 1
        if (owner(el) == r) then
          rec(el * RECORD:(el + 1) * RECORD - 1) = &
            gathered(displs(r) + j * RECORD:displs(r) + (j + 1) * RECORD - 1)
          j = j + 1
        end if
      end do
    end do
    t_comm = t_comm + (MPI_Wtime() - t0)
  end subroutine exchange

  ! Every element's state hash on rank 0 (element order).
  subroutine gather_hashes(hashes)
    integer(c_int64_t), intent(out) :: hashes(0:)
    integer(c_int64_t) :: mine(0:n - 1), all(0:n - 1)
    integer :: el, r, j
    real(c_double) :: t0, t1
    type(fx_error) :: error
    j = 0
    mine = 0
    do el = 0, n - 1
      if (owns(el)) then
        t1 = MPI_Wtime()
        if (fx_rve_hash(rve(el), mine(j), error) /= 0) then
          call report(error, el)
          mine(j) = 0
        end if
        t_rve = t_rve + (MPI_Wtime() - t1)
        j = j + 1
      end if
    end do
    t0 = MPI_Wtime()
    call layout(1)
    call MPI_Gatherv(mine, j, MPI_INTEGER8, all, counts, displs, MPI_INTEGER8, 0, MPI_COMM_WORLD)
    t_comm = t_comm + (MPI_Wtime() - t0)
    if (rank == 0) then
      do r = 0, ranks - 1
        j = 0
        do el = 0, n - 1
          if (owner(el) == r) then
            hashes(el) = all(displs(r) + j)
            j = j + 1
          end if
        end do
      end do
    end if
  end subroutine gather_hashes

  ! ----- output (rank 0) -------------------------------------------------------------------

  subroutine stress_pairs()
    integer :: el, b
    do el = 0, n - 1
      b = el * RECORD + 1
      s(2 * el) = 0.5_c_double * (rec(b + 2) + rec(b + 6)) ! sym(sigma)_xz
      s(2 * el + 1) = rec(b + 8)                           ! sigma_zz
    end do
  end subroutine stress_pairs

  subroutine print_state(step, step_time)
    integer(c_int64_t), intent(in) :: step
    real(c_double), intent(in) :: step_time
    integer(c_int64_t) :: hashes(0:n - 1)
    character(len=:), allocatable :: line
    integer :: el, i, c
    real(c_double) :: h, vx, vz
    call gather_hashes(hashes)
    if (rank /= 0) return
    h = column%element_height
    do el = 0, n - 1
      line = 'elem,'//itoa(step)//','//itoa(int(el, c_int64_t))//','// &
             g17((real(el, c_double) + 0.5_c_double) * h)//','//g17(inc_sum(2 * el))//','// &
             g17(inc_sum(2 * el + 1))
      do c = 0, 8
        line = line//','//g17(rec(el * RECORD + 1 + c))
      end do
      write (*, '(a)') line//','//hex16(hashes(el))
    end do
    do el = 0, n - 1
      line = 'tangent,'//itoa(step)//','//itoa(int(el, c_int64_t))
      do c = 0, 3
        line = line//','//g17(rec(el * RECORD + 10 + c))
      end do
      write (*, '(a)') line
    end do
    do i = 0, n
      vx = 0
      vz = 0
      if (step_time > 0) then
        vx = du_sum(2 * i) / step_time
        vz = du_sum(2 * i + 1) / step_time
      end if
      write (*, '(a)') 'node,'//itoa(step)//','//itoa(int(i, c_int64_t))//','// &
        g17(real(i, c_double) * h)//','//g17(u(2 * i))//','//g17(u(2 * i + 1))//','// &
        g17(vx)//','//g17(vz)
    end do
    flush (6)
  end subroutine print_state

  ! ----- one Newton solve of a piece of an increment ---------------------------------------

  ! Trials of this rank's RVEs at the element increments `inc` (with the tangent probes on
  ! the first iteration); fills their records.
  subroutine trials(piece_steps, probe)
    integer(c_size_t), intent(in) :: piece_steps
    logical, intent(in) :: probe
    integer :: el, c, b, st
    real(c_double) :: dh(9), t0, s0x, s0z, sgx, sgz, sex, sez, dn
    type(ShearcellMeasurement) :: mm, mg, me
    type(fx_error) :: error
    do el = 0, n - 1
      if (.not. owns(el)) cycle
      b = el * RECORD
      dh = 0
      st = 0
      t0 = MPI_Wtime()
      if (probe) then
        dh(3) = inc(2 * el) + probe_shear
        dh(9) = inc(2 * el + 1)
        st = fx_rve_trial(rve(el), dh, piece_steps, mg, error)
        if (st == 0) then
          dh(3) = inc(2 * el)
          dh(9) = inc(2 * el + 1) - probe_normal
          st = fx_rve_trial(rve(el), dh, piece_steps, me, error)
        end if
      end if
      if (st == 0) then
        dh(3) = inc(2 * el)
        dh(9) = inc(2 * el + 1)
        st = fx_rve_trial(rve(el), dh, piece_steps, mm, error)
      end if
      t_rve = t_rve + (MPI_Wtime() - t0)
      rec(b) = real(st, c_double)
      if (st /= 0) then
        call report(error, el)
        cycle
      end if
      do c = 0, 8
        rec(b + 1 + c) = mm%stress(c + 1)
      end do
      if (probe) then
        s0x = 0.5_c_double * (mm%stress(3) + mm%stress(7))
        s0z = mm%stress(9)
        sgx = 0.5_c_double * (mg%stress(3) + mg%stress(7))
        sgz = mg%stress(9)
        sex = 0.5_c_double * (me%stress(3) + me%stress(7))
        sez = me%stress(9)
        dn = -probe_normal
        rec(b + 10) = (sgx - s0x) / probe_shear ! d s_xz / d dgamma
        rec(b + 11) = (sex - s0x) / dn          ! d s_xz / d deps
        rec(b + 12) = (sgz - s0z) / probe_shear ! d s_zz / d dgamma
        rec(b + 13) = (sez - s0z) / dn          ! d s_zz / d deps
      end if
    end do
  end subroutine trials

  subroutine rollback_all()
    integer :: el
    type(fx_error) :: error
    real(c_double) :: t0
    t0 = MPI_Wtime()
    do el = 0, n - 1
      if (owns(el)) then
        if (fx_rve_rollback(rve(el), error) /= 0) call report(error, el)
      end if
    end do
    t_rve = t_rve + (MPI_Wtime() - t0)
  end subroutine rollback_all

  ! Solve one piece: top increments (dux, duz), `piece_steps` DEM steps. .true. when
  ! converged (the state kept), .false. when not (every RVE rolled back).
  logical function newton_piece(dux, duz, piece_steps, iterations, residual) result(converged)
    real(c_double), intent(in) :: dux, duz
    integer(c_size_t), intent(in) :: piece_steps
    integer, intent(out) :: iterations
    real(c_double), intent(out) :: residual
    integer :: nfree, i, el, j, it
    logical :: failed
    real(c_double) :: t0, ratio, f
    type(fx_error) :: error
    converged = .false.
    nfree = fx_free_count(column)
    iterations = 0
    residual = 0
    ! Predictor: the last converged piece scaled to this top increment, else uniform.
    t0 = MPI_Wtime()
    if (have_prev .and. prev_top_x /= 0.0_c_double) then
      ratio = dux / prev_top_x
      do i = 0, 2 * (n + 1) - 1
        du(i) = du_prev(i) * ratio
      end do
    else
      do i = 0, n
        f = real(i, c_double) / real(n, c_double)
        du(2 * i) = dux * f
        if (column%top_z == FX_TOP_Z_LOAD) then
          du(2 * i + 1) = 0
        else
          du(2 * i + 1) = duz * f
        end if
      end do
    end if
    du(0) = 0
    du(1) = 0
    du(2 * n) = dux
    if (column%top_z == FX_TOP_Z_STRAIN) du(2 * n + 1) = duz
    t_solve = t_solve + (MPI_Wtime() - t0)
    do it = 0, max_iterations - 1
      failed = .false.
      call fx_element_increments(column, du, inc)
      call trials(piece_steps, it == 0 .and. nfree > 0)
      call exchange()
      do el = 0, n - 1
        if (rec(el * RECORD) /= 0.0_c_double) failed = .true.
      end do
      iterations = it + 1
      if (failed) then
        residual = -1
        exit
      end if
      t0 = MPI_Wtime()
      call stress_pairs()
      residual = fx_residual(column, s, g)
      if (residual <= tolerance) then
        t_solve = t_solve + (MPI_Wtime() - t0)
        t0 = MPI_Wtime()
        do el = 0, n - 1
          if (owns(el)) then
            if (fx_rve_keep(rve(el), error) /= 0) then
              call report(error, el)
              failed = .true.
            end if
          end if
        end do
        t_rve = t_rve + (MPI_Wtime() - t0)
        if (any_failed(failed)) then
          write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))// &
            ': cannot keep a converged state'
          call MPI_Abort(MPI_COMM_WORLD, 2)
        end if
        do i = 0, 2 * (n + 1) - 1
          du_prev(i) = du(i)
          u(i) = u(i) + du(i)
          du_sum(i) = du_sum(i) + du(i)
        end do
        do i = 0, 2 * n - 1
          inc_sum(i) = inc_sum(i) + inc(i)
        end do
        have_prev = .true.
        prev_top_x = dux
        time = time + real(piece_steps, c_double) * dt
        converged = .true.
        return
      end if
      if (it + 1 == max_iterations) then
        t_solve = t_solve + (MPI_Wtime() - t0)
        exit
      end if
      if (it == 0) then
        do el = 0, n - 1
          tangent(4 * el:4 * el + 3) = rec(el * RECORD + 10:el * RECORD + 13)
        end do
      end if
      if (fx_solve(column, tangent, g, delta, work) /= 0) then
        if (rank == 0) write (0, '(a)') "femxdem: the column's Jacobian is singular"
        t_solve = t_solve + (MPI_Wtime() - t0)
        exit
      end if
      do j = 0, nfree - 1
        i = fx_free_to_full(column, j)
        du(i) = du(i) + delta(j)
      end do
      t_solve = t_solve + (MPI_Wtime() - t0)
    end do
    call rollback_all()
  end function newton_piece

  ! One macro increment, cut into halves (down to --max-cuts) while a piece does not
  ! converge. .true. on success.
  logical function increment(step) result(ok)
    integer(c_int64_t), intent(in) :: step
    real(c_double) :: dux, duz, scale, residual, step_time
    integer(c_int64_t) :: units, remaining
    integer(c_size_t) :: piece_steps
    integer :: level, iterations, total_iterations
    ok = .false.
    dux = shear * column%height
    duz = vertical_strain * shear * column%height
    units = shiftl(1_c_int64_t, max_cuts)
    remaining = units
    level = 0
    total_iterations = 0
    iterations = 0
    residual = 0
    step_time = 0
    du_sum = 0
    inc_sum = 0
    do while (remaining > 0)
      scale = 1.0_c_double / real(shiftl(1_c_int64_t, level), c_double)
      piece_steps = int(shiftr(steps, level), c_size_t)
      if (piece_steps > 0) then
        if (newton_piece(dux * scale, duz * scale, piece_steps, iterations, residual)) then
          remaining = remaining - shiftr(units, level)
          step_time = step_time + real(piece_steps, c_double) * dt
          total_iterations = total_iterations + iterations
          cycle
        end if
      end if
      total_iterations = total_iterations + iterations
      if (rank == 0) write (0, '(a)') 'femxdem: increment '//itoa(step)//': a piece of 1/'// &
        itoa(shiftl(1_c_int64_t, level))//' did not converge in '// &
        itoa(int(iterations, c_int64_t))//' iterations (residual '//g17(residual)// &
        ' Pa): rolled back'
      if (level == max_cuts .or. piece_steps <= 1) return
      level = level + 1
    end do
    done = step
    if (rank == 0) then
      write (*, '(a)') 'step,'//itoa(step)//','//g17(time)//','//g17(u(2 * n))//','// &
        g17(u(2 * n + 1))//','//itoa(int(total_iterations, c_int64_t))//','// &
        itoa(int(level, c_int64_t))//','//g17(residual)
    end if
    call print_state(step, step_time)
    ok = .true.
  end function increment

  ! ----- migration ---------------------------------------------------------------------------

  ! Move element el to rank `to` (as femxdem.c's migrate): a header (element, state hash,
  ! capacity) and the kept snapshot bytes by MPI_Send; the receiver restores them into a
  ! fresh handle, checks the hash and tells everyone whether it took the cell.
  subroutine migrate(el, to)
    integer, intent(in) :: el, to
    integer :: from, accepted, count
    integer(c_int64_t) :: header(8), hash, sent_hash
    integer(c_int8_t), allocatable :: bytes(:)
    integer(c_size_t) :: length
    type(ShearcellCapacity) :: capacity
    type(MPI_Status) :: st
    type(fx_error) :: error
    real(c_double) :: t0
    character(len=8) :: verdict
    from = owner(el)
    accepted = 0
    t0 = MPI_Wtime()
    if (to == from) return
    if (rank == from) then
      hash = 0
      if (fx_rve_hash(rve(el), hash, error) /= 0) call report(error, el)
      header = [int(el, c_int64_t), hash, int(rve(el)%capacity%particles, c_int64_t), &
                int(rve(el)%capacity%sphere_pairs, c_int64_t), &
                int(rve(el)%capacity%shape_pairs, c_int64_t), &
                int(rve(el)%capacity%wall_contacts, c_int64_t), &
                int(rve(el)%capacity%bins, c_int64_t), int(rve(el)%capacity%shapes, c_int64_t)]
      length = rve(el)%kept_length
      bytes = rve(el)%kept(1:length)
      if (wire_fault == WIRE_TRUNCATE) then
        length = length / 2
      else if (wire_fault == WIRE_FLIP) then
        bytes(length / 2 + 1) = ieor(bytes(length / 2 + 1), int(z'40', c_int8_t))
      end if
      call MPI_Send(header, 8, MPI_INTEGER8, to, 100 + el, MPI_COMM_WORLD)
      call MPI_Send(bytes, int(length), MPI_BYTE, to, 200 + el, MPI_COMM_WORLD)
    else if (rank == to) then
      call MPI_Recv(header, 8, MPI_INTEGER8, from, 100 + el, MPI_COMM_WORLD, MPI_STATUS_IGNORE)
      call MPI_Probe(from, 200 + el, MPI_COMM_WORLD, st)
      call MPI_Get_count(st, MPI_BYTE, count)
      allocate (bytes(max(count, 1)))
      call MPI_Recv(bytes, count, MPI_BYTE, from, 200 + el, MPI_COMM_WORLD, MPI_STATUS_IGNORE)
      sent_hash = header(2)
      capacity%particles = int(header(3), c_size_t)
      capacity%sphere_pairs = int(header(4), c_size_t)
      capacity%shape_pairs = int(header(5), c_size_t)
      capacity%wall_contacts = int(header(6), c_size_t)
      capacity%bins = int(header(7), c_size_t)
      capacity%shapes = int(header(8), c_size_t)
      if (header(1) /= el) then
        write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))//': expected element '// &
          itoa(int(el, c_int64_t))//', got '//itoa(header(1))
      else if (fx_rve_from_bytes(rve(el), el, capacity, bytes, int(count, c_size_t), error) &
               /= 0) then
        write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))//': element '// &
          itoa(int(el, c_int64_t))//': the snapshot from rank '//itoa(int(from, c_int64_t))// &
          ' ('//itoa(int(count, c_int64_t))//' bytes) was refused, the cell stays on rank '// &
          itoa(int(from, c_int64_t))//': '//trim(error%text)
      else if (fx_rve_hash(rve(el), hash, error) /= 0 .or. hash /= sent_hash) then
        write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))//': element '// &
          itoa(int(el, c_int64_t))//': the restored state hash '//hex16(hash)// &
          ' differs from the sender''s '//hex16(sent_hash)//', the cell stays on rank '// &
          itoa(int(from, c_int64_t))
        call fx_rve_destroy(rve(el))
      else
        accepted = 1
      end if
    end if
    call MPI_Bcast(accepted, 1, MPI_INTEGER, to, MPI_COMM_WORLD)
    if (accepted == 1) then
      if (rank == from) call fx_rve_destroy(rve(el))
      owner(el) = to
    end if
    if (rank == 0) then
      verdict = 'refused'
      if (accepted == 1) verdict = 'accepted'
      write (*, '(a)') 'migrate,'//itoa(done)//','//itoa(int(el, c_int64_t))//','// &
        itoa(int(from, c_int64_t))//','//itoa(int(to, c_int64_t))//','//trim(verdict)
      flush (6)
    end if
    t_comm = t_comm + (MPI_Wtime() - t0)
  end subroutine migrate

  ! ----- checkpoint and restart (femxdem.c's files) ----------------------------------------

  subroutine column_header(ints, dbl)
    integer(c_int64_t), intent(out) :: ints(8)
    real(c_double), intent(out) :: dbl(10)
    ints = [1_c_int64_t, int(n, c_int64_t), done, int(column%top_z, c_int64_t), steps, &
            merge(1_c_int64_t, 0_c_int64_t, have_prev), int(max_iterations, c_int64_t), &
            int(max_cuts, c_int64_t)]
    dbl = [column%height, column%normal_stress, shear, vertical_strain, tolerance, &
           probe_shear, probe_normal, dt, time, prev_top_x]
  end subroutine column_header

  ! Every rank writes its cells to dir/cell_<e>.cell, then rank 0 writes dir/column.bin.
  integer function checkpoint(dir) result(out)
    character(len=*), intent(in) :: dir
    integer :: el, u_, ios
    logical :: failed
    integer(c_int64_t) :: ints(8)
    real(c_double) :: dbl(10), t0
    type(fx_error) :: error
    character(len=:), allocatable :: path, tmp
    out = 0
    failed = .false.
    t0 = MPI_Wtime()
    do el = 0, n - 1
      if (owns(el)) then
        path = dir//'/cell_'//itoa(int(el, c_int64_t))//'.cell'
        if (fx_rve_write_file(rve(el), path, error) /= 0) then
          call report(error, el)
          failed = .true.
        end if
      end if
    end do
    if (any_failed(failed)) then
      out = -1
      return
    end if
    if (rank == 0) then
      call column_header(ints, dbl)
      path = dir//'/column.bin'
      tmp = path//'.tmp'
      open (newunit=u_, file=tmp, access='stream', form='unformatted', status='replace', &
            action='write', iostat=ios)
      if (ios == 0) then
        write (u_, iostat=ios) 'FXDMCOL1', ints, dbl, u, du_prev
        close (u_)
      end if
      if (ios /= 0 .or. .not. fx_rename(tmp, path)) then
        write (0, '(a)') 'femxdem: cannot write '//path
        failed = .true.
      end if
    end if
    t_io = t_io + (MPI_Wtime() - t0)
    if (any_failed(failed)) then
      out = -1
      return
    end if
    if (rank == 0) write (*, '(a)') 'checkpoint,'//itoa(done)//','//dir
  end function checkpoint

  ! Read dir/column.bin (written for this column: elements, top condition, height) and
  ! each rank's cells; the loading and solver options are this run's.
  integer function restart(dir) result(out)
    character(len=*), intent(in) :: dir
    integer(c_int64_t) :: ints(8), want_ints(8)
    real(c_double) :: dbl(10), want_dbl(10), t0
    character(len=8) :: magic
    character(len=:), allocatable :: path, why
    integer :: el, u_, ios
    logical :: failed
    type(fx_error) :: error
    out = 0
    failed = .false.
    t0 = MPI_Wtime()
    why = ''
    path = dir//'/column.bin'
    open (newunit=u_, file=path, access='stream', form='unformatted', status='old', &
          action='read', iostat=ios)
    if (ios /= 0) then
      why = 'cannot open it'
    else
      read (u_, iostat=ios) magic, ints, dbl
      if (ios /= 0 .or. magic /= 'FXDMCOL1') then
        why = 'not a femxdem column file'
      else
        done = ints(3)
        have_prev = ints(6) /= 0
        call column_header(want_ints, want_dbl)
        if (ints(1) /= want_ints(1)) why = 'written with version = '//itoa(ints(1))
        if (len(why) == 0 .and. ints(2) /= want_ints(2)) why = 'written with elements = '// &
          itoa(ints(2))//', this run has '//itoa(want_ints(2))
        if (len(why) == 0 .and. ints(4) /= want_ints(4)) why = 'written with top_z = '// &
          itoa(ints(4))//', this run has '//itoa(want_ints(4))
        if (len(why) == 0 .and. dbl(1) /= want_dbl(1)) why = 'written with height = '// &
          g17(dbl(1))//', this run has '//g17(want_dbl(1))
        if (len(why) == 0) then
          read (u_, iostat=ios) u, du_prev
          if (ios /= 0) why = 'truncated'
        end if
        dt = dbl(8)
        time = dbl(9)
        prev_top_x = dbl(10)
      end if
      close (u_)
    end if
    if (len(why) > 0) then
      write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))//': restart: '//path// &
        ': '//why
      failed = .true.
    end if
    if (any_failed(failed)) then
      out = -1
      return
    end if
    do el = 0, n - 1
      if (owns(el)) then
        if (fx_rve_read_file(rve(el), el, dir//'/cell_'//itoa(int(el, c_int64_t))//'.cell', &
                             error) /= 0) then
          write (0, '(a)') 'femxdem: rank '//itoa(int(rank, c_int64_t))//': restart: element '// &
            itoa(int(el, c_int64_t))//': '//trim(error%text)
          failed = .true.
        end if
      end if
    end do
    t_io = t_io + (MPI_Wtime() - t0)
    if (any_failed(failed)) then
      out = -1
      return
    end if
    if (rank == 0) write (*, '(a)') 'restart,'//itoa(done)//','//dir
  end function restart

  ! ----- preparation -------------------------------------------------------------------------

  ! Prepare this rank's RVEs (or load them: --init-cell, the cache), then give every cell the
  ! smallest time step of them all (MPI_MIN).
  integer function prepare() result(out)
    integer :: el, base
    logical :: failed, have_base
    real(c_double) :: dt_local, dt_el, t0
    type(fx_error) :: error
    out = 0
    failed = .false.
    have_base = .false.
    base = -1
    dt_local = 1e300_c_double
    t0 = MPI_Wtime()
    do el = 0, n - 1
      if (failed) exit
      if (.not. owns(el)) cycle
      if (len(init_cell) > 0) then
        failed = fx_rve_read_file(rve(el), el, init_cell, error) /= 0
      else if (prep%homogeneous .and. have_base) then
        failed = fx_rve_from_bytes(rve(el), el, rve(base)%capacity, rve(base)%kept, &
                                   rve(base)%kept_length, error) /= 0
      else
        failed = fx_rve_prepare(rve(el), prep, el, error) /= 0
        have_base = .true.
        base = el
      end if
      if (.not. failed) then
        failed = fx_rve_time_step(rve(el), dt_el, error) /= 0
        if (dt_el < dt_local) dt_local = dt_el
      end if
      if (failed) call report(error, el)
    end do
    t_prep = t_prep + (MPI_Wtime() - t0)
    if (any_failed(failed)) then
      out = -1
      return
    end if
    t0 = MPI_Wtime()
    call MPI_Allreduce(dt_local, dt, 1, MPI_DOUBLE_PRECISION, MPI_MIN, MPI_COMM_WORLD)
    t_comm = t_comm + (MPI_Wtime() - t0)
    t0 = MPI_Wtime()
    do el = 0, n - 1
      if (failed) exit
      if (owns(el)) then
        if (fx_rve_set_time_step(rve(el), dt, error) /= 0) then
          call report(error, el)
          failed = .true.
        end if
      end if
    end do
    t_prep = t_prep + (MPI_Wtime() - t0)
    if (any_failed(failed)) out = -1
  end function prepare

  ! The state after preparation as increment 0: measured stresses, no increments.
  subroutine initial_state()
    integer :: el, c
    type(ShearcellMeasurement) :: mm
    type(fx_error) :: error
    do el = 0, n - 1
      if (.not. owns(el)) cycle
      rec(el * RECORD) = real(fx_rve_measure(rve(el), mm, error), c_double)
      if (rec(el * RECORD) /= 0) then
        call report(error, el)
        cycle
      end if
      do c = 0, 8
        rec(el * RECORD + 1 + c) = mm%stress(c + 1)
      end do
    end do
    call exchange()
    call print_state(0_c_int64_t, 0.0_c_double)
  end subroutine initial_state

  ! ----- timing ------------------------------------------------------------------------------

  subroutine print_timing(total)
    real(c_double), intent(in) :: total
    real(c_double) :: mine(10)
    real(c_double), allocatable :: all(:)
    integer(c_int64_t) :: trial_count, step_count
    integer :: el, r, c
    character(len=:), allocatable :: line
    character(len=32) :: buf
    trial_count = 0
    step_count = 0
    do el = 0, n - 1
      if (owns(el)) then
        trial_count = trial_count + rve(el)%trials
        step_count = step_count + rve(el)%dem_steps
      end if
    end do
    mine = [t_prep, t_rve, t_wait, t_comm, t_solve, t_io, &
            total - (t_prep + t_rve + t_wait + t_comm + t_solve + t_io), total, &
            real(trial_count, c_double), real(step_count, c_double)]
    allocate (all(10 * ranks))
    call MPI_Gather(mine, 10, MPI_DOUBLE_PRECISION, all, 10, MPI_DOUBLE_PRECISION, 0, &
                    MPI_COMM_WORLD)
    if (rank /= 0) return
    write (*, '(a)') 'timing,rank,prep_s,rve_s,wait_s,comm_s,solve_s,io_s,other_s,total_s,'// &
      'trials,dem_steps'
    do r = 0, ranks - 1
      line = 'timing,'//itoa(int(r, c_int64_t))
      do c = 1, 8
        write (buf, '(F0.6)') all(10 * r + c)
        if (buf(1:1) == '.') buf = '0'//trim(buf)
        line = line//','//trim(buf)
      end do
      write (*, '(a)') line//','//itoa(int(all(10 * r + 9), c_int64_t))//','// &
        itoa(int(all(10 * r + 10), c_int64_t))
    end do
  end subroutine print_timing

end program femxdem_f
