/*
 * column.h: the 1D finite-element column of femxdem (no MPI, no shearcell).
 *
 * A layer of height H (m) along z, N linear two-node elements of height h = H / N, one
 * Gauss point each (the element's strain is constant). Node i (0..N) sits at z_i = i h and
 * has two displacement degrees of freedom, u_x and u_z (m); its full index is 2 i + c with
 * c = 0 for x, 1 for z. The bottom node is fixed; the top node's u_x is prescribed (the
 * shear); its u_z is prescribed too (FX_TOP_Z_STRAIN) or free under the normal stress p
 * (FX_TOP_Z_LOAD).
 *
 * Element e's increment, tension positive, as the RVE takes it:
 *   dgamma_e = (du_x[e+1] - du_x[e]) / h   -> dh[2] = d(du_x)/dz
 *   deps_e   = (du_z[e+1] - du_z[e]) / h   -> dh[8] = d(du_z)/dz
 * Its stress pair s_e = (sym(sigma)_xz, sigma_zz) is the RVE's, Pa, compression positive.
 *
 * Equilibrium without body forces (quasi-static): at every interior node the stress pair
 * of the element above equals that of the element below, and with the top under load,
 * sigma_zz of the top element equals p. The residual over the free degrees of freedom is
 *   g(i, c) = s_i[c] - s_{i-1}[c]   (interior node i, 1 <= i <= N-1)
 *   g(N, z) = s_{N-1}[z] - p        (top node under load)
 * in Pa. The Jacobian uses each element's 2x2 tangent D_e = d s_e / d(dgamma, deps) (Pa).
 * Free DOFs are numbered in the order of their full index (x and z of node 1, ..., of node
 * N-1, then z of node N), which makes the Jacobian banded: 3 sub- and 3 super-diagonals.
 */
#ifndef FEMXDEM_COLUMN_H
#define FEMXDEM_COLUMN_H

#include <stddef.h>

/** How the top node moves vertically. */
enum { FX_TOP_Z_STRAIN = 0, FX_TOP_Z_LOAD = 1 };

/** Sub- and super-diagonals of the Jacobian in the free-DOF numbering. */
#define FX_BAND 3

/** Geometry and boundary conditions of the column. */
typedef struct FxColumn {
    int elements;          /* N >= 1 */
    double height;         /* H, m (> 0) */
    double element_height; /* h = H / N, m */
    int top_z;             /* FX_TOP_Z_STRAIN or FX_TOP_Z_LOAD */
    double normal_stress;  /* p, Pa, compression positive (the load of FX_TOP_Z_LOAD) */
} FxColumn;

/** Fill `column`; h = H / N. */
void fx_column_init(FxColumn *column, int elements, double height, int top_z,
                    double normal_stress);

/** Number of free degrees of freedom: 2 (N - 1), plus 1 when the top is under load. */
int fx_free_count(const FxColumn *column);

/** The full index (2 i + c) of free DOF `k`. */
int fx_free_to_full(const FxColumn *column, int k);

/** Element increments (dgamma, deps per element, 2 N doubles) of nodal increments `du`
 *  (2 (N + 1) doubles, full numbering). */
void fx_element_increments(const FxColumn *column, const double *du, double *increments);

/** The residual g (Pa, fx_free_count doubles) of element stress pairs `s` (2 N doubles);
 *  returns max |g| (0 without free DOFs). */
double fx_residual(const FxColumn *column, const double *s, double *g);

/** Solve J delta = -g for the correction `delta` of the free DOFs, where J is assembled from
 *  the element tangents `tangent` (4 doubles per element, row-major d(s_xz, s_zz)/d(dgamma,
 *  deps)). `work` holds fx_solve_work_doubles(column) doubles. Banded Gaussian elimination
 *  with partial pivoting; returns 0, or -1 if a pivot is zero (a singular Jacobian). */
int fx_solve(const FxColumn *column, const double *tangent, const double *g, double *delta,
             double *work);

/** Doubles of scratch fx_solve needs. */
size_t fx_solve_work_doubles(const FxColumn *column);

#endif /* FEMXDEM_COLUMN_H */
