! femxdem_column.f90: the 1D finite-element column of the Fortran femxdem driver (no MPI,
! no shearcell): the same operations in the same order as column.c, so that both drivers
! give the same bits. column.h documents the scheme (nodes, free DOFs, residual, banded
! Jacobian); indices below are column.c's 0-based ones, arrays are 1-based.
module femxdem_column
  use, intrinsic :: iso_c_binding, only: c_double
  implicit none
  private

  !> How the top node moves vertically.
  integer, parameter, public :: FX_TOP_Z_STRAIN = 0, FX_TOP_Z_LOAD = 1
  !> Sub- and super-diagonals of the Jacobian in the free-DOF numbering.
  integer, parameter, public :: FX_BAND = 3
  integer, parameter :: WIDTH = 3 * FX_BAND + 1

  !> Geometry and boundary conditions of the column.
  type, public :: fx_column
    integer :: elements = 1                 ! N
    real(c_double) :: height = 1.0_c_double ! H, m
    real(c_double) :: element_height = 1.0_c_double ! h = H / N, m
    integer :: top_z = FX_TOP_Z_LOAD
    real(c_double) :: normal_stress = 0.0_c_double ! p, Pa, compression positive
  end type fx_column

  public :: fx_column_init, fx_free_count, fx_free_to_full, fx_element_increments, &
            fx_residual, fx_solve, fx_solve_work_doubles

contains

  !> Fill `column`; h = H / N.
  subroutine fx_column_init(column, elements, height, top_z, normal_stress)
    type(fx_column), intent(out) :: column
    integer, intent(in) :: elements, top_z
    real(c_double), intent(in) :: height, normal_stress
    column%elements = elements
    column%height = height
    column%element_height = height / real(elements, c_double)
    column%top_z = top_z
    column%normal_stress = normal_stress
  end subroutine fx_column_init

  !> Number of free degrees of freedom: 2 (N - 1), plus 1 when the top is under load.
  integer function fx_free_count(column)
    type(fx_column), intent(in) :: column
    fx_free_count = 2 * (column%elements - 1)
    if (column%top_z == FX_TOP_Z_LOAD) fx_free_count = fx_free_count + 1
  end function fx_free_count

  !> The full index (2 i + c, 0-based) of free DOF `k` (0-based).
  integer function fx_free_to_full(column, k)
    type(fx_column), intent(in) :: column
    integer, intent(in) :: k
    if (k == 2 * column%elements - 2) then
      fx_free_to_full = 2 * column%elements + 1
    else
      fx_free_to_full = k + 2
    end if
  end function fx_free_to_full

  ! The free index of a full index, or -1 for a prescribed DOF (both 0-based).
  integer function full_to_free(column, full)
    type(fx_column), intent(in) :: column
    integer, intent(in) :: full
    integer :: n
    n = column%elements
    full_to_free = -1
    if (full >= 2 .and. full <= 2 * n - 1) then
      full_to_free = full - 2
    else if (full == 2 * n + 1 .and. column%top_z == FX_TOP_Z_LOAD) then
      full_to_free = 2 * n - 2
    end if
  end function full_to_free

  !> Element increments (dgamma, deps per element) of nodal increments `du` (full numbering).
  subroutine fx_element_increments(column, du, increments)
    type(fx_column), intent(in) :: column
    real(c_double), intent(in) :: du(0:)
    real(c_double), intent(out) :: increments(0:)
    integer :: e
    real(c_double) :: h
    h = column%element_height
    do e = 0, column%elements - 1
      increments(2 * e) = (du(2 * (e + 1)) - du(2 * e)) / h
      increments(2 * e + 1) = (du(2 * (e + 1) + 1) - du(2 * e + 1)) / h
    end do
  end subroutine fx_element_increments

  !> The residual g (Pa) of element stress pairs `s`; returns max |g|.
  real(c_double) function fx_residual(column, s, g) result(worst)
    type(fx_column), intent(in) :: column
    real(c_double), intent(in) :: s(0:)
    real(c_double), intent(out) :: g(0:)
    integer :: n, i, c, k
    n = column%elements
    k = 0
    worst = 0.0_c_double
    do i = 1, n - 1
      do c = 0, 1
        g(k) = s(2 * i + c) - s(2 * (i - 1) + c)
        if (abs(g(k)) > worst) worst = abs(g(k))
        k = k + 1
      end do
    end do
    if (column%top_z == FX_TOP_Z_LOAD) then
      g(k) = s(2 * (n - 1) + 1) - column%normal_stress
      if (abs(g(k)) > worst) worst = abs(g(k))
    end if
  end function fx_residual

  !> Doubles of scratch fx_solve needs.
  integer function fx_solve_work_doubles(column)
    type(fx_column), intent(in) :: column
    fx_solve_work_doubles = max(fx_free_count(column), 1) * (WIDTH + 1)
  end function fx_solve_work_doubles

  ! The position in band storage of (row r, column j).
  integer function ab(r, j)
    integer, intent(in) :: r, j
    ab = r * WIDTH + (j - r + FX_BAND) + 1
  end function ab

  subroutine put(column, a, row, full, value)
    type(fx_column), intent(in) :: column
    real(c_double), intent(inout) :: a(:)
    integer, intent(in) :: row, full
    real(c_double), intent(in) :: value
    integer :: j
    j = full_to_free(column, full)
    if (j >= 0) a(ab(row, j)) = a(ab(row, j)) + value
  end subroutine put

  subroutine assemble(column, tangent, a)
    type(fx_column), intent(in) :: column
    real(c_double), intent(in) :: tangent(0:)
    real(c_double), intent(inout) :: a(:)
    integer :: n, i, c, d, row, above, below, top
    real(c_double) :: h
    n = column%elements
    h = column%element_height
    row = 0
    do i = 1, n - 1
      above = 4 * i
      below = 4 * (i - 1)
      do c = 0, 1
        do d = 0, 1
          call put(column, a, row, 2 * (i + 1) + d, tangent(above + 2 * c + d) / h)
          call put(column, a, row, 2 * i + d, &
                   -(tangent(above + 2 * c + d) + tangent(below + 2 * c + d)) / h)
          call put(column, a, row, 2 * (i - 1) + d, tangent(below + 2 * c + d) / h)
        end do
        row = row + 1
      end do
    end do
    if (column%top_z == FX_TOP_Z_LOAD) then
      top = 4 * (n - 1)
      do d = 0, 1
        call put(column, a, row, 2 * n + d, tangent(top + 2 + d) / h)
        call put(column, a, row, 2 * (n - 1) + d, -tangent(top + 2 + d) / h)
      end do
    end if
  end subroutine assemble

  !> Solve J delta = -g (banded Gaussian elimination with partial pivoting, as column.c);
  !> returns 0, or -1 for a zero pivot.
  integer function fx_solve(column, tangent, g, delta, work) result(status)
    type(fx_column), intent(in) :: column
    real(c_double), intent(in) :: tangent(0:), g(0:)
    real(c_double), intent(out) :: delta(0:)
    real(c_double), intent(inout) :: work(:)
    integer :: n, k, r, j, p, last, right, boff
    real(c_double) :: best, t, f, x
    n = fx_free_count(column)
    status = 0
    if (n == 0) return
    boff = max(n, 1) * WIDTH
    work = 0.0_c_double
    call assemble(column, tangent, work)
    do k = 0, n - 1
      work(boff + k + 1) = -g(k)
    end do
    do k = 0, n - 1
      best = abs(work(ab(k, k)))
      last = min(k + FX_BAND, n - 1)
      right = min(k + 2 * FX_BAND, n - 1)
      p = k
      do r = k + 1, last
        if (abs(work(ab(r, k))) > best) then
          best = abs(work(ab(r, k)))
          p = r
        end if
      end do
      if (best == 0.0_c_double) then
        status = -1
        return
      end if
      if (p /= k) then
        do j = k, right
          t = work(ab(k, j))
          work(ab(k, j)) = work(ab(p, j))
          work(ab(p, j)) = t
        end do
        t = work(boff + k + 1)
        work(boff + k + 1) = work(boff + p + 1)
        work(boff + p + 1) = t
      end if
      do r = k + 1, last
        f = work(ab(r, k)) / work(ab(k, k))
        do j = k + 1, right
          work(ab(r, j)) = work(ab(r, j)) - f * work(ab(k, j))
        end do
        work(boff + r + 1) = work(boff + r + 1) - f * work(boff + k + 1)
      end do
    end do
    do k = n - 1, 0, -1
      x = work(boff + k + 1)
      right = min(k + 2 * FX_BAND, n - 1)
      do j = k + 1, right
        x = x - work(ab(k, j)) * delta(j)
      end do
      delta(k) = x / work(ab(k, k))
    end do
  end function fx_solve

end module femxdem_column
