/*
 * column.c: residual, Jacobian and banded solve of the femxdem column (see column.h).
 * The Fortran driver (femxdem_column.f90) does the same operations in the same order, so
 * both give the same bits.
 */
#include "column.h"

#include <math.h>
#include <string.h>

/* Band storage: row r keeps columns r - FX_BAND .. r + 2 FX_BAND (the upper part widens by
 * FX_BAND through the row exchanges of partial pivoting). */
#define WIDTH (3 * FX_BAND + 1)
#define AB(a, r, j) ((a)[(size_t)(r) * WIDTH + (size_t)((j) - (r) + FX_BAND)])

void fx_column_init(FxColumn *column, int elements, double height, int top_z,
                    double normal_stress) {
    column->elements = elements;
    column->height = height;
    column->element_height = height / (double)elements;
    column->top_z = top_z;
    column->normal_stress = normal_stress;
}

int fx_free_count(const FxColumn *column) {
    return 2 * (column->elements - 1) + (column->top_z == FX_TOP_Z_LOAD ? 1 : 0);
}

int fx_free_to_full(const FxColumn *column, int k) {
    /* x, z of nodes 1 .. N-1 are full 2 .. 2N-1; the top z (free k = 2N-2) is full 2N+1 */
    return k == 2 * column->elements - 2 ? 2 * column->elements + 1 : k + 2;
}

/* The free index of a full index, or -1 for a prescribed DOF. */
static int full_to_free(const FxColumn *column, int full) {
    int n = column->elements;
    if (full >= 2 && full <= 2 * n - 1) {
        return full - 2;
    }
    if (full == 2 * n + 1 && column->top_z == FX_TOP_Z_LOAD) {
        return 2 * n - 2;
    }
    return -1;
}

void fx_element_increments(const FxColumn *column, const double *du, double *increments) {
    int e;
    double h = column->element_height;
    for (e = 0; e < column->elements; ++e) {
        increments[2 * e] = (du[2 * (e + 1)] - du[2 * e]) / h;
        increments[2 * e + 1] = (du[2 * (e + 1) + 1] - du[2 * e + 1]) / h;
    }
}

double fx_residual(const FxColumn *column, const double *s, double *g) {
    int n = column->elements, i, c, k = 0;
    double worst = 0.0;
    for (i = 1; i <= n - 1; ++i) {
        for (c = 0; c < 2; ++c) {
            g[k] = s[2 * i + c] - s[2 * (i - 1) + c];
            if (fabs(g[k]) > worst) {
                worst = fabs(g[k]);
            }
            ++k;
        }
    }
    if (column->top_z == FX_TOP_Z_LOAD) {
        g[k] = s[2 * (n - 1) + 1] - column->normal_stress;
        if (fabs(g[k]) > worst) {
            worst = fabs(g[k]);
        }
    }
    return worst;
}

size_t fx_solve_work_doubles(const FxColumn *column) {
    int n = fx_free_count(column);
    return (size_t)(n > 0 ? n : 1) * (WIDTH + 1);
}

/* Add `value` at (row, column of the full DOF `full`) when that DOF is free. */
static void put(const FxColumn *column, double *a, int row, int full, double value) {
    int j = full_to_free(column, full);
    if (j >= 0) {
        AB(a, row, j) += value;
    }
}

/* Assemble J into band storage `a` (zeroed by the caller). */
static void assemble(const FxColumn *column, const double *tangent, double *a) {
    int n = column->elements, i, c, d, row = 0;
    double h = column->element_height;
    for (i = 1; i <= n - 1; ++i) {
        const double *above = tangent + 4 * i;      /* element i: nodes i, i+1 */
        const double *below = tangent + 4 * (i - 1); /* element i-1: nodes i-1, i */
        for (c = 0; c < 2; ++c) {
            for (d = 0; d < 2; ++d) {
                put(column, a, row, 2 * (i + 1) + d, above[2 * c + d] / h);
                put(column, a, row, 2 * i + d, -(above[2 * c + d] + below[2 * c + d]) / h);
                put(column, a, row, 2 * (i - 1) + d, below[2 * c + d] / h);
            }
            ++row;
        }
    }
    if (column->top_z == FX_TOP_Z_LOAD) {
        const double *top = tangent + 4 * (n - 1);
        for (d = 0; d < 2; ++d) {
            put(column, a, row, 2 * n + d, top[2 + d] / h);
            put(column, a, row, 2 * (n - 1) + d, -top[2 + d] / h);
        }
    }
}

int fx_solve(const FxColumn *column, const double *tangent, const double *g, double *delta,
             double *work) {
    int n = fx_free_count(column), k, r, j, p, last, right;
    double *a = work, *b = work + (size_t)(n > 0 ? n : 1) * WIDTH;
    if (n == 0) {
        return 0;
    }
    memset(work, 0, fx_solve_work_doubles(column) * sizeof(double));
    assemble(column, tangent, a);
    for (k = 0; k < n; ++k) {
        b[k] = -g[k];
    }
    for (k = 0; k < n; ++k) {
        double best = fabs(AB(a, k, k));
        last = k + FX_BAND < n - 1 ? k + FX_BAND : n - 1;
        right = k + 2 * FX_BAND < n - 1 ? k + 2 * FX_BAND : n - 1;
        p = k;
        for (r = k + 1; r <= last; ++r) {
            if (fabs(AB(a, r, k)) > best) {
                best = fabs(AB(a, r, k));
                p = r;
            }
        }
        if (best == 0.0) {
            return -1;
        }
        if (p != k) {
            double t;
            for (j = k; j <= right; ++j) {
                t = AB(a, k, j);
                AB(a, k, j) = AB(a, p, j);
                AB(a, p, j) = t;
            }
            t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
        for (r = k + 1; r <= last; ++r) {
            double f = AB(a, r, k) / AB(a, k, k);
            for (j = k + 1; j <= right; ++j) {
                AB(a, r, j) -= f * AB(a, k, j);
            }
            b[r] -= f * b[k];
        }
    }
    for (k = n - 1; k >= 0; --k) {
        double x = b[k];
        right = k + 2 * FX_BAND < n - 1 ? k + 2 * FX_BAND : n - 1;
        for (j = k + 1; j <= right; ++j) {
            x -= AB(a, k, j) * delta[j];
        }
        delta[k] = x / AB(a, k, k);
    }
    return 0;
}
