/*
 * femxdem.c: an MPI FEM x DEM host. A 1D finite-element column of a granular layer under
 * simple shear, with one shearcell RVE per Gauss point as its material (docs/femxdem.md).
 *
 * Each macro increment: the top node moves by shear * H in x (and, with --top-z strain, by
 * vertical_strain * shear * H in z; with --top-z load the top carries the normal stress p).
 * A modified Newton iteration finds the nodal increments that put every node in
 * equilibrium: every rank applies the element increments of its own RVEs (trials that
 * start from the kept converged state), the stresses are gathered on every rank, and every
 * rank solves the same small banded system (column.c), so all ranks hold the same bits.
 * The tangent of each RVE is formed once per piece (the increment, or a half of it after a
 * cut) by forward differences at the predictor. A converged piece is kept (each RVE
 * snapshots its state); an unconverged one is rolled back from the snapshots and retried in
 * halves (the DEM steps halved too, so the strain rate stays about the same).
 *
 * Cells move between ranks through their snapshot bytes (MPI_Send, restored into a fresh
 * handle on the receiver, which checks the state hash) and a run stops and restarts from
 * snapshot files; both continue bit for bit. The results do not depend on the number of
 * ranks.
 *
 * usage: mpirun -np K femxdem [options]   (femxdem --help lists them)
 * Output (rank 0, stdout): CSV lines tagged config, dt, step, elem, tangent, node, migrate,
 * checkpoint, restart, timing (docs/femxdem.md lists their fields); diagnostics on stderr.
 */
#include "column.h"
#include "femxdem_options.h"
#include "rve_cells.h"

#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Doubles per element in the exchange: status, stress (9), tangent (4). */
enum { RECORD = 14 };

/* Wall time per activity, s: preparation, RVE trials and snapshots, waiting for the other
 * ranks before an exchange (load imbalance), communication, the FE solve, file I/O. */
typedef struct Timers {
    double prep, rve, wait, comm, solve, io;
} Timers;

/* Everything a rank holds. The column state is the same on every rank. */
typedef struct Run {
    FxOptions opt;
    FxColumn column;
    int rank, ranks, n;
    int *owner;       /* owner[e]: the rank of element e */
    FxRve *rve;       /* rve[e]: a handle when this rank owns e */
    double *record;   /* RECORD doubles per element, element order */
    double *packed;   /* this rank's records */
    double *gathered; /* all records in rank order */
    int *counts, *displs;
    double *u;         /* total nodal displacements, m, 2 (N + 1) */
    double *du;        /* the current piece's nodal increments */
    double *du_prev;   /* the last converged piece's */
    double *du_sum;    /* this increment's, summed over its pieces */
    double *inc;       /* element increments (dgamma, deps), 2 N */
    double *inc_sum;   /* summed over the pieces of this increment */
    double *s;         /* element stress pairs (sym xz, zz), Pa, 2 N */
    double *tangent;   /* 4 N */
    double *g, *delta, *work;
    int have_prev;
    double prev_top_x; /* the last converged piece's top increment, m */
    double dt;         /* the common DEM time step, s */
    double time;       /* macro time, s */
    long done;         /* increments completed */
    Timers t;
} Run;

static double now(void) { return MPI_Wtime(); }

static void *alloc(size_t count, size_t size) {
    void *p = calloc(count > 0 ? count : 1, size);
    if (p == NULL) {
        fprintf(stderr, "femxdem: out of memory\n");
        MPI_Abort(MPI_COMM_WORLD, 2);
    }
    return p;
}

/* Whether any rank failed (a collective every rank must call). */
static int any_failed(Run *run, int failed) {
    int global = 0;
    double t0 = now();
    MPI_Allreduce(&failed, &global, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    run->t.comm += now() - t0;
    return global;
}

static void report(const Run *run, const FxError *error, int element) {
    fprintf(stderr, "femxdem: rank %d: element %d: %s\n", run->rank, element, error->text);
}

/* ----- ownership and the exchange -------------------------------------------------------- */

static void block_split(Run *run) {
    int e, r;
    for (r = 0; r < run->ranks; ++r) {
        int first = (int)((long)r * run->n / run->ranks);
        int last = (int)((long)(r + 1) * run->n / run->ranks);
        for (e = first; e < last; ++e) {
            run->owner[e] = r;
        }
    }
}

static int owns(const Run *run, int e) { return run->owner[e] == run->rank; }

/* Gather every element's record on every rank: each rank sends its own in element order. */
static void exchange(Run *run) {
    int e, r, k = 0;
    double t0 = now();
    MPI_Barrier(MPI_COMM_WORLD); /* timed apart: the wait for the slowest rank */
    run->t.wait += now() - t0;
    t0 = now();
    for (r = 0; r < run->ranks; ++r) {
        run->counts[r] = 0;
    }
    for (e = 0; e < run->n; ++e) {
        run->counts[run->owner[e]] += RECORD;
        if (owns(run, e)) {
            memcpy(run->packed + (size_t)k * RECORD, run->record + (size_t)e * RECORD,
                   RECORD * sizeof(double));
            ++k;
        }
    }
    run->displs[0] = 0;
    for (r = 1; r < run->ranks; ++r) {
        run->displs[r] = run->displs[r - 1] + run->counts[r - 1];
    }
    MPI_Allgatherv(run->packed, k * RECORD, MPI_DOUBLE, run->gathered, run->counts, run->displs,
                   MPI_DOUBLE, MPI_COMM_WORLD);
    for (r = 0; r < run->ranks; ++r) {
        k = 0;
        for (e = 0; e < run->n; ++e) {
            if (run->owner[e] == r) {
                memcpy(run->record + (size_t)e * RECORD,
                       run->gathered + run->displs[r] + (size_t)k * RECORD,
                       RECORD * sizeof(double));
                ++k;
            }
        }
    }
    run->t.comm += now() - t0;
}

/* Every element's state hash on rank 0 (element order). */
static void gather_hashes(Run *run, uint64_t *hashes) {
    uint64_t *mine = (uint64_t *)alloc((size_t)run->n, sizeof(uint64_t));
    uint64_t *all = (uint64_t *)alloc((size_t)run->n, sizeof(uint64_t));
    int e, r, k = 0;
    double t0;
    FxError error;
    for (e = 0; e < run->n; ++e) {
        if (owns(run, e)) {
            double t1 = now();
            if (fx_rve_hash(&run->rve[e], &mine[k], &error) != 0) {
                report(run, &error, e);
                mine[k] = 0;
            }
            run->t.rve += now() - t1;
            ++k;
        }
    }
    t0 = now();
    for (r = 0; r < run->ranks; ++r) {
        run->counts[r] = 0;
    }
    for (e = 0; e < run->n; ++e) {
        run->counts[run->owner[e]] += 1;
    }
    run->displs[0] = 0;
    for (r = 1; r < run->ranks; ++r) {
        run->displs[r] = run->displs[r - 1] + run->counts[r - 1];
    }
    MPI_Gatherv(mine, k, MPI_UINT64_T, all, run->counts, run->displs, MPI_UINT64_T, 0,
                MPI_COMM_WORLD);
    run->t.comm += now() - t0;
    if (run->rank == 0) {
        for (r = 0; r < run->ranks; ++r) {
            k = 0;
            for (e = 0; e < run->n; ++e) {
                if (run->owner[e] == r) {
                    hashes[e] = all[run->displs[r] + k];
                    ++k;
                }
            }
        }
    }
    free(mine);
    free(all);
}

/* ----- output (rank 0) ------------------------------------------------------------------- */

static void stress_pairs(Run *run) {
    int e;
    for (e = 0; e < run->n; ++e) {
        const double *m = run->record + (size_t)e * RECORD + 1;
        run->s[2 * e] = 0.5 * (m[2] + m[6]); /* sym(sigma)_xz */
        run->s[2 * e + 1] = m[8];            /* sigma_zz */
    }
}

static void print_state(Run *run, long k, double step_time) {
    uint64_t *hashes = (uint64_t *)alloc((size_t)run->n, sizeof(uint64_t));
    int e, i, c;
    gather_hashes(run, hashes);
    if (run->rank == 0) {
        double h = run->column.element_height;
        for (e = 0; e < run->n; ++e) {
            const double *m = run->record + (size_t)e * RECORD + 1;
            printf("elem,%ld,%d,%.17g,%.17g,%.17g", k, e, (e + 0.5) * h, run->inc_sum[2 * e],
                   run->inc_sum[2 * e + 1]);
            for (c = 0; c < 9; ++c) {
                printf(",%.17g", m[c]);
            }
            printf(",%016llx\n", (unsigned long long)hashes[e]);
        }
        for (e = 0; e < run->n; ++e) {
            const double *d = run->record + (size_t)e * RECORD + 10;
            printf("tangent,%ld,%d,%.17g,%.17g,%.17g,%.17g\n", k, e, d[0], d[1], d[2], d[3]);
        }
        for (i = 0; i <= run->n; ++i) {
            double vx = step_time > 0.0 ? run->du_sum[2 * i] / step_time : 0.0;
            double vz = step_time > 0.0 ? run->du_sum[2 * i + 1] / step_time : 0.0;
            printf("node,%ld,%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", k, i, i * h, run->u[2 * i],
                   run->u[2 * i + 1], vx, vz);
        }
        fflush(stdout);
    }
    free(hashes);
}

/* ----- one Newton solve of a piece of an increment -------------------------------------- */

/* Trials of this rank's RVEs at the element increments run->inc (with the tangent probes on
 * the first iteration); fills their records. */
static void trials(Run *run, size_t steps, int probe) {
    int e, c;
    for (e = 0; e < run->n; ++e) {
        double *rec = run->record + (size_t)e * RECORD;
        double dh[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
        double t0;
        ShearcellMeasurement m, mg, me;
        FxError error;
        int status = 0;
        if (!owns(run, e)) {
            continue;
        }
        t0 = now();
        if (probe) {
            dh[2] = run->inc[2 * e] + run->opt.probe_shear;
            dh[8] = run->inc[2 * e + 1];
            status = fx_rve_trial(&run->rve[e], dh, steps, &mg, &error);
            if (status == 0) {
                dh[2] = run->inc[2 * e];
                dh[8] = run->inc[2 * e + 1] - run->opt.probe_normal;
                status = fx_rve_trial(&run->rve[e], dh, steps, &me, &error);
            }
        }
        if (status == 0) {
            dh[2] = run->inc[2 * e];
            dh[8] = run->inc[2 * e + 1];
            status = fx_rve_trial(&run->rve[e], dh, steps, &m, &error);
        }
        run->t.rve += now() - t0;
        rec[0] = (double)status;
        if (status != 0) {
            report(run, &error, e);
            continue;
        }
        for (c = 0; c < 9; ++c) {
            rec[1 + c] = m.stress[c];
        }
        if (probe) {
            double s0x = 0.5 * (m.stress[2] + m.stress[6]), s0z = m.stress[8];
            double sgx = 0.5 * (mg.stress[2] + mg.stress[6]), sgz = mg.stress[8];
            double sex = 0.5 * (me.stress[2] + me.stress[6]), sez = me.stress[8];
            double dn = -run->opt.probe_normal;
            rec[10] = (sgx - s0x) / run->opt.probe_shear; /* d s_xz / d dgamma */
            rec[11] = (sex - s0x) / dn;                   /* d s_xz / d deps */
            rec[12] = (sgz - s0z) / run->opt.probe_shear; /* d s_zz / d dgamma */
            rec[13] = (sez - s0z) / dn;                   /* d s_zz / d deps */
        }
    }
}

static void rollback_all(Run *run) {
    int e;
    FxError error;
    double t0 = now();
    for (e = 0; e < run->n; ++e) {
        if (owns(run, e) && fx_rve_rollback(&run->rve[e], &error) != 0) {
            report(run, &error, e);
        }
    }
    run->t.rve += now() - t0;
}

/* Solve one piece: top increments (dux, duz), `steps` DEM steps. Returns 1 when converged
 * (the state kept), 0 when not (every RVE rolled back). */
static int newton_piece(Run *run, double dux, double duz, size_t steps, int *iterations,
                        double *residual) {
    FxColumn *col = &run->column;
    int n = run->n, nfree = fx_free_count(col), i, e, k, it;
    double t0;
    /* Predictor: the last converged piece scaled to this top increment, else uniform. */
    t0 = now();
    if (run->have_prev && run->prev_top_x != 0.0) {
        double ratio = dux / run->prev_top_x;
        for (i = 0; i < 2 * (n + 1); ++i) {
            run->du[i] = run->du_prev[i] * ratio;
        }
    } else {
        for (i = 0; i <= n; ++i) {
            double f = (double)i / (double)n;
            run->du[2 * i] = dux * f;
            run->du[2 * i + 1] = col->top_z == FX_TOP_Z_LOAD ? 0.0 : duz * f;
        }
    }
    run->du[0] = 0.0;
    run->du[1] = 0.0;
    run->du[2 * n] = dux;
    if (col->top_z == FX_TOP_Z_STRAIN) {
        run->du[2 * n + 1] = duz;
    }
    run->t.solve += now() - t0;
    for (it = 0; it < run->opt.max_iterations; ++it) {
        int failed = 0;
        fx_element_increments(col, run->du, run->inc);
        trials(run, steps, it == 0 && nfree > 0);
        exchange(run);
        for (e = 0; e < n; ++e) {
            if (run->record[(size_t)e * RECORD] != 0.0) {
                failed = 1;
            }
        }
        *iterations = it + 1;
        if (failed) {
            *residual = -1.0;
            break;
        }
        t0 = now();
        stress_pairs(run);
        *residual = fx_residual(col, run->s, run->g);
        if (*residual <= run->opt.tolerance) {
            run->t.solve += now() - t0;
            t0 = now();
            for (e = 0; e < n; ++e) {
                FxError error;
                if (owns(run, e) && fx_rve_keep(&run->rve[e], &error) != 0) {
                    report(run, &error, e);
                    failed = 1;
                }
            }
            run->t.rve += now() - t0;
            if (any_failed(run, failed)) {
                fprintf(stderr, "femxdem: rank %d: cannot keep a converged state\n", run->rank);
                MPI_Abort(MPI_COMM_WORLD, 2);
            }
            for (i = 0; i < 2 * (n + 1); ++i) {
                run->du_prev[i] = run->du[i];
                run->u[i] += run->du[i];
                run->du_sum[i] += run->du[i];
            }
            for (e = 0; e < 2 * n; ++e) {
                run->inc_sum[e] += run->inc[e];
            }
            run->have_prev = 1;
            run->prev_top_x = dux;
            run->time += (double)steps * run->dt;
            return 1;
        }
        if (it + 1 == run->opt.max_iterations) {
            run->t.solve += now() - t0;
            break;
        }
        if (it == 0) {
            for (e = 0; e < n; ++e) {
                memcpy(run->tangent + 4 * e, run->record + (size_t)e * RECORD + 10,
                       4 * sizeof(double));
            }
        }
        if (fx_solve(col, run->tangent, run->g, run->delta, run->work) != 0) {
            if (run->rank == 0) {
                fprintf(stderr, "femxdem: the column's Jacobian is singular\n");
            }
            run->t.solve += now() - t0;
            break;
        }
        for (k = 0; k < nfree; ++k) {
            run->du[fx_free_to_full(col, k)] += run->delta[k];
        }
        run->t.solve += now() - t0;
    }
    rollback_all(run);
    return 0;
}

/* One macro increment, cut into halves (down to --max-cuts) while a piece does not
 * converge. Returns 1 on success. */
static int increment(Run *run, long k) {
    double dux = run->opt.shear * run->column.height;
    double duz = run->opt.vertical_strain * run->opt.shear * run->column.height;
    long units = 1L << run->opt.max_cuts, remaining = units;
    int level = 0, iterations = 0, total_iterations = 0, i;
    double residual = 0.0, step_time = 0.0;
    for (i = 0; i < 2 * (run->n + 1); ++i) {
        run->du_sum[i] = 0.0;
    }
    for (i = 0; i < 2 * run->n; ++i) {
        run->inc_sum[i] = 0.0;
    }
    while (remaining > 0) {
        double scale = 1.0 / (double)(1L << level);
        size_t steps = (size_t)run->opt.steps >> level;
        if (steps > 0 &&
            newton_piece(run, dux * scale, duz * scale, steps, &iterations, &residual)) {
            remaining -= units >> level;
            step_time += (double)steps * run->dt;
            total_iterations += iterations;
            continue;
        }
        total_iterations += iterations;
        if (run->rank == 0) {
            fprintf(stderr,
                    "femxdem: increment %ld: a piece of 1/%ld did not converge in %d "
                    "iterations (residual %.3g Pa, tolerance %.3g Pa): rolled back\n",
                    k, 1L << level, iterations, residual, run->opt.tolerance);
        }
        if (level == run->opt.max_cuts || steps <= 1) {
            return 0;
        }
        ++level;
    }
    run->done = k;
    if (run->rank == 0) {
        printf("step,%ld,%.17g,%.17g,%.17g,%d,%d,%.17g\n", k, run->time, run->u[2 * run->n],
               run->u[2 * run->n + 1], total_iterations, level, residual);
    }
    print_state(run, k, step_time);
    return 1;
}

/* ----- migration ------------------------------------------------------------------------- */

/* Move element e to rank `to`: the owner sends a header (element, state hash, capacity) and
 * the kept snapshot bytes; the receiver restores them into a fresh handle and checks the
 * hash, then tells everyone (a broadcast) whether it took the cell. A refused cell stays
 * where it was. --wire-fault truncates or corrupts the bytes on the way (a test). */
static void migrate(Run *run, int e, int to) {
    int from = run->owner[e], accepted = 0;
    double t0 = now();
    if (to == from) {
        return;
    }
    if (run->rank == from) {
        FxRve *rve = &run->rve[e];
        int64_t header[8];
        uint64_t hash = 0;
        unsigned char *bytes = (unsigned char *)alloc(rve->kept_length, 1);
        size_t length = rve->kept_length;
        FxError error;
        if (fx_rve_hash(rve, &hash, &error) != 0) {
            report(run, &error, e);
        }
        header[0] = e;
        memcpy(&header[1], &hash, sizeof hash);
        header[2] = (int64_t)rve->capacity.particles;
        header[3] = (int64_t)rve->capacity.sphere_pairs;
        header[4] = (int64_t)rve->capacity.shape_pairs;
        header[5] = (int64_t)rve->capacity.wall_contacts;
        header[6] = (int64_t)rve->capacity.bins;
        header[7] = (int64_t)rve->capacity.shapes;
        memcpy(bytes, rve->kept, length);
        if (run->opt.wire_fault == FX_WIRE_TRUNCATE) {
            length /= 2;
        } else if (run->opt.wire_fault == FX_WIRE_FLIP) {
            bytes[length / 2] ^= 0x40;
        }
        MPI_Send(header, 8, MPI_INT64_T, to, 100 + e, MPI_COMM_WORLD);
        MPI_Send(bytes, (int)length, MPI_BYTE, to, 200 + e, MPI_COMM_WORLD);
        free(bytes);
    } else if (run->rank == to) {
        int64_t header[8];
        uint64_t sent_hash, hash = 0;
        ShearcellCapacity capacity;
        MPI_Status status;
        int length = 0;
        unsigned char *bytes;
        FxError error;
        MPI_Recv(header, 8, MPI_INT64_T, from, 100 + e, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        MPI_Probe(from, 200 + e, MPI_COMM_WORLD, &status);
        MPI_Get_count(&status, MPI_BYTE, &length);
        bytes = (unsigned char *)alloc((size_t)length, 1);
        MPI_Recv(bytes, length, MPI_BYTE, from, 200 + e, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        memcpy(&sent_hash, &header[1], sizeof sent_hash);
        capacity.particles = (size_t)header[2];
        capacity.sphere_pairs = (size_t)header[3];
        capacity.shape_pairs = (size_t)header[4];
        capacity.wall_contacts = (size_t)header[5];
        capacity.bins = (size_t)header[6];
        capacity.shapes = (size_t)header[7];
        if (header[0] != e) {
            fprintf(stderr, "femxdem: rank %d: expected element %d from rank %d, got %lld\n",
                    run->rank, e, from, (long long)header[0]);
        } else if (fx_rve_from_bytes(&run->rve[e], e, &capacity, bytes, (size_t)length, &error) !=
                   0) {
            fprintf(stderr,
                    "femxdem: rank %d: element %d: the snapshot from rank %d (%d bytes) was "
                    "refused, the cell stays on rank %d: %s\n",
                    run->rank, e, from, length, from, error.text);
        } else if (fx_rve_hash(&run->rve[e], &hash, &error) != 0 || hash != sent_hash) {
            fprintf(stderr,
                    "femxdem: rank %d: element %d: the restored state hash %016llx differs "
                    "from the sender's %016llx, the cell stays on rank %d\n",
                    run->rank, e, (unsigned long long)hash, (unsigned long long)sent_hash, from);
            fx_rve_destroy(&run->rve[e]);
        } else {
            accepted = 1;
        }
        free(bytes);
    }
    MPI_Bcast(&accepted, 1, MPI_INT, to, MPI_COMM_WORLD);
    if (accepted) {
        if (run->rank == from) {
            fx_rve_destroy(&run->rve[e]);
        }
        run->owner[e] = to;
    }
    if (run->rank == 0) {
        printf("migrate,%ld,%d,%d,%d,%s\n", run->done, e, from, to,
               accepted ? "accepted" : "refused");
        fflush(stdout);
    }
    run->t.comm += now() - t0;
}

/* ----- checkpoint and restart ------------------------------------------------------------ */

static const char COLUMN_MAGIC[8] = {'F', 'X', 'D', 'M', 'C', 'O', 'L', '1'};
enum { COLUMN_INTS = 8, COLUMN_DOUBLES = 10 };

static void column_header(const Run *run, int64_t *ints, double *dbl) {
    ints[0] = 1; /* version */
    ints[1] = run->n;
    ints[2] = run->done;
    ints[3] = run->column.top_z;
    ints[4] = run->opt.steps;
    ints[5] = run->have_prev;
    ints[6] = run->opt.max_iterations;
    ints[7] = run->opt.max_cuts;
    dbl[0] = run->column.height;
    dbl[1] = run->column.normal_stress;
    dbl[2] = run->opt.shear;
    dbl[3] = run->opt.vertical_strain;
    dbl[4] = run->opt.tolerance;
    dbl[5] = run->opt.probe_shear;
    dbl[6] = run->opt.probe_normal;
    dbl[7] = run->dt;
    dbl[8] = run->time;
    dbl[9] = run->prev_top_x;
}

/* Every rank writes its cells to dir/cell_<e>.cell; then rank 0 writes dir/column.bin (the
 * column state: a checkpoint is complete once it exists). */
static int checkpoint(Run *run, const char *dir) {
    int e, failed = 0;
    char path[1100];
    FxError error;
    double t0 = now();
    for (e = 0; e < run->n; ++e) {
        if (owns(run, e)) {
            snprintf(path, sizeof path, "%s/cell_%d.cell", dir, e);
            if (fx_rve_write_file(&run->rve[e], path, &error) != 0) {
                report(run, &error, e);
                failed = 1;
            }
        }
    }
    if (any_failed(run, failed)) {
        return -1;
    }
    if (run->rank == 0) {
        int64_t ints[COLUMN_INTS];
        double dbl[COLUMN_DOUBLES];
        char tmp[1110];
        size_t nodes = 2 * (size_t)(run->n + 1);
        FILE *f;
        column_header(run, ints, dbl);
        snprintf(path, sizeof path, "%s/column.bin", dir);
        snprintf(tmp, sizeof tmp, "%s.tmp", path);
        f = fopen(tmp, "wb");
        failed = f == NULL;
        if (f != NULL) {
            failed = fwrite(COLUMN_MAGIC, 8, 1, f) != 1 || fwrite(ints, sizeof ints, 1, f) != 1 ||
                     fwrite(dbl, sizeof dbl, 1, f) != 1 ||
                     fwrite(run->u, sizeof(double), nodes, f) != nodes ||
                     fwrite(run->du_prev, sizeof(double), nodes, f) != nodes;
            failed = (fclose(f) != 0) || failed;
        }
        if (failed || rename(tmp, path) != 0) {
            fprintf(stderr, "femxdem: cannot write %s\n", path);
            failed = 1;
        }
    }
    run->t.io += now() - t0;
    if (any_failed(run, failed)) {
        return -1;
    }
    if (run->rank == 0) {
        printf("checkpoint,%ld,%s\n", run->done, dir);
        fflush(stdout);
    }
    return 0;
}

static const char *const INT_NAMES[COLUMN_INTS] = {"version", "elements", "done", "top_z",
                                                   "steps", "have_prev", "max_iter", "max_cuts"};
static const char *const DOUBLE_NAMES[COLUMN_DOUBLES] = {
    "height", "normal_stress", "shear", "vertical_strain", "tol",
    "probe_shear", "probe_normal", "dt", "time", "prev_top_x"};

/* Read dir/column.bin on every rank and check it was written for this column (elements,
 * top condition, height: naming the first field that differs); then each rank loads its
 * cells. The loading and solver options are this run's: with the options of the run that
 * wrote the checkpoint, the restart continues it bit for bit. */
static int restart(Run *run, const char *dir) {
    int64_t ints[COLUMN_INTS], want_ints[COLUMN_INTS];
    double dbl[COLUMN_DOUBLES], want_dbl[COLUMN_DOUBLES];
    char path[1100], magic[8], why[256];
    size_t nodes = 2 * (size_t)(run->n + 1);
    int e, i, failed = 0;
    FILE *f;
    FxError error;
    double t0 = now();
    why[0] = '\0';
    snprintf(path, sizeof path, "%s/column.bin", dir);
    f = fopen(path, "rb");
    if (f == NULL) {
        snprintf(why, sizeof why, "cannot open it");
    } else if (fread(magic, 8, 1, f) != 1 || memcmp(magic, COLUMN_MAGIC, 8) != 0 ||
               fread(ints, sizeof ints, 1, f) != 1 || fread(dbl, sizeof dbl, 1, f) != 1) {
        snprintf(why, sizeof why, "not a femxdem column file");
    } else {
        run->done = (long)ints[2];
        run->have_prev = (int)ints[5];
        column_header(run, want_ints, want_dbl);
        for (i = 0; i < COLUMN_INTS && why[0] == '\0'; ++i) {
            /* the column itself must be the same; the loading and the solver may change */
            if ((i == 0 || i == 1 || i == 3) && ints[i] != want_ints[i]) {
                snprintf(why, sizeof why, "written with %s = %lld, this run has %lld",
                         INT_NAMES[i], (long long)ints[i], (long long)want_ints[i]);
            }
        }
        for (i = 0; i < 1 && why[0] == '\0'; ++i) {
            if (dbl[i] != want_dbl[i]) {
                snprintf(why, sizeof why, "written with %s = %.17g, this run has %.17g",
                         DOUBLE_NAMES[i], dbl[i], want_dbl[i]);
            }
        }
        if (why[0] == '\0' && (fread(run->u, sizeof(double), nodes, f) != nodes ||
                               fread(run->du_prev, sizeof(double), nodes, f) != nodes)) {
            snprintf(why, sizeof why, "truncated");
        }
        run->dt = dbl[7];
        run->time = dbl[8];
        run->prev_top_x = dbl[9];
    }
    if (f != NULL) {
        fclose(f);
    }
    if (why[0] != '\0') {
        fprintf(stderr, "femxdem: rank %d: restart: %s: %s\n", run->rank, path, why);
        failed = 1;
    }
    if (any_failed(run, failed)) {
        return -1;
    }
    for (e = 0; e < run->n; ++e) {
        if (owns(run, e)) {
            snprintf(path, sizeof path, "%s/cell_%d.cell", dir, e);
            if (fx_rve_read_file(&run->rve[e], e, path, &error) != 0) {
                fprintf(stderr, "femxdem: rank %d: restart: element %d: %s\n", run->rank, e,
                        error.text);
                failed = 1;
            }
        }
    }
    run->t.io += now() - t0;
    if (any_failed(run, failed)) {
        return -1;
    }
    if (run->rank == 0) {
        printf("restart,%ld,%s\n", run->done, dir);
    }
    return 0;
}

/* ----- preparation ----------------------------------------------------------------------- */

/* Prepare this rank's RVEs (or load them: --init-cell, the preparation cache), then give
 * every cell the smallest time step of them all (an MPI_MIN), so that an increment lasts
 * the same time everywhere. */
static int prepare(Run *run) {
    int e, failed = 0, have_base = 0, base = -1;
    double dt_local = 1e300;
    FxError error;
    double t0 = now();
    for (e = 0; e < run->n && !failed; ++e) {
        if (!owns(run, e)) {
            continue;
        }
        if (run->opt.init_cell != NULL) {
            failed = fx_rve_read_file(&run->rve[e], e, run->opt.init_cell, &error) != 0;
        } else if (run->opt.prep.homogeneous && have_base) {
            /* one sample for every element: restore the first one's bytes */
            FxRve *first = &run->rve[base];
            failed = fx_rve_from_bytes(&run->rve[e], e, &first->capacity, first->kept,
                                       first->kept_length, &error) != 0;
        } else {
            failed = fx_rve_prepare(&run->rve[e], &run->opt.prep, e, &error) != 0;
            have_base = 1;
            base = e;
        }
        if (!failed) {
            double dt;
            failed = fx_rve_time_step(&run->rve[e], &dt, &error) != 0;
            if (dt < dt_local) {
                dt_local = dt;
            }
        }
        if (failed) {
            report(run, &error, e);
        }
    }
    run->t.prep += now() - t0;
    if (any_failed(run, failed)) {
        return -1;
    }
    t0 = now();
    MPI_Allreduce(&dt_local, &run->dt, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
    run->t.comm += now() - t0;
    t0 = now();
    for (e = 0; e < run->n && !failed; ++e) {
        if (owns(run, e) && fx_rve_set_time_step(&run->rve[e], run->dt, &error) != 0) {
            report(run, &error, e);
            failed = 1;
        }
    }
    run->t.prep += now() - t0;
    return any_failed(run, failed) ? -1 : 0;
}

/* The state after preparation as increment 0: measured stresses, no increments. */
static void initial_state(Run *run) {
    int e, c;
    FxError error;
    for (e = 0; e < run->n; ++e) {
        double *rec = run->record + (size_t)e * RECORD;
        ShearcellMeasurement m;
        if (!owns(run, e)) {
            continue;
        }
        rec[0] = (double)fx_rve_measure(&run->rve[e], &m, &error);
        if (rec[0] != 0.0) {
            report(run, &error, e);
            continue;
        }
        for (c = 0; c < 9; ++c) {
            rec[1 + c] = m.stress[c];
        }
    }
    exchange(run);
    print_state(run, 0, 0.0);
}

/* ----- timing ---------------------------------------------------------------------------- */

static void print_timing(Run *run, double total) {
    double mine[10], *all = NULL;
    uint64_t trials = 0, steps = 0;
    int e, r;
    for (e = 0; e < run->n; ++e) {
        if (owns(run, e)) {
            trials += run->rve[e].trials;
            steps += run->rve[e].dem_steps;
        }
    }
    mine[0] = run->t.prep;
    mine[1] = run->t.rve;
    mine[2] = run->t.wait;
    mine[3] = run->t.comm;
    mine[4] = run->t.solve;
    mine[5] = run->t.io;
    mine[6] = total - (run->t.prep + run->t.rve + run->t.wait + run->t.comm + run->t.solve +
                       run->t.io);
    mine[7] = total;
    mine[8] = (double)trials;
    mine[9] = (double)steps;
    if (run->rank == 0) {
        all = (double *)alloc((size_t)run->ranks * 10, sizeof(double));
    }
    MPI_Gather(mine, 10, MPI_DOUBLE, all, 10, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (run->rank == 0) {
        printf("timing,rank,prep_s,rve_s,wait_s,comm_s,solve_s,io_s,other_s,total_s,trials,"
               "dem_steps\n");
        for (r = 0; r < run->ranks; ++r) {
            const double *t = all + 10 * r;
            printf("timing,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.0f,%.0f\n", r, t[0], t[1],
                   t[2], t[3], t[4], t[5], t[6], t[7], t[8], t[9]);
        }
        free(all);
    }
}

/* ----- main ------------------------------------------------------------------------------ */

static void allocate(Run *run) {
    size_t n = (size_t)run->n, nodes = 2 * (n + 1);
    run->owner = (int *)alloc(n, sizeof(int));
    run->rve = (FxRve *)alloc(n, sizeof(FxRve));
    run->record = (double *)alloc(n * RECORD, sizeof(double));
    run->packed = (double *)alloc(n * RECORD, sizeof(double));
    run->gathered = (double *)alloc(n * RECORD, sizeof(double));
    run->counts = (int *)alloc((size_t)run->ranks, sizeof(int));
    run->displs = (int *)alloc((size_t)run->ranks, sizeof(int));
    run->u = (double *)alloc(nodes, sizeof(double));
    run->du = (double *)alloc(nodes, sizeof(double));
    run->du_prev = (double *)alloc(nodes, sizeof(double));
    run->du_sum = (double *)alloc(nodes, sizeof(double));
    run->inc = (double *)alloc(2 * n, sizeof(double));
    run->inc_sum = (double *)alloc(2 * n, sizeof(double));
    run->s = (double *)alloc(2 * n, sizeof(double));
    run->tangent = (double *)alloc(4 * n, sizeof(double));
    run->g = (double *)alloc(2 * n, sizeof(double));
    run->delta = (double *)alloc(2 * n, sizeof(double));
    run->work = (double *)alloc(fx_solve_work_doubles(&run->column), sizeof(double));
}

static void release(Run *run) {
    int e;
    for (e = 0; e < run->n; ++e) {
        fx_rve_destroy(&run->rve[e]);
    }
    free(run->owner);
    free(run->rve);
    free(run->record);
    free(run->packed);
    free(run->gathered);
    free(run->counts);
    free(run->displs);
    free(run->u);
    free(run->du);
    free(run->du_prev);
    free(run->du_sum);
    free(run->inc);
    free(run->inc_sum);
    free(run->s);
    free(run->tangent);
    free(run->g);
    free(run->delta);
    free(run->work);
}

int main(int argc, char **argv) {
    Run run;
    char why[512];
    int status = 0, m;
    long k;
    double start;

    MPI_Init(&argc, &argv);
    start = now();
    memset(&run, 0, sizeof run);
    MPI_Comm_rank(MPI_COMM_WORLD, &run.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &run.ranks);
    switch (fx_parse_options(argc, argv, &run.opt, why, sizeof why)) {
    case 0:
        break;
    case 1: /* --help */
        if (run.rank == 0) {
            fx_print_usage(stdout);
        }
        MPI_Finalize();
        return 0;
    default:
        if (run.rank == 0) {
            fprintf(stderr, "femxdem: %s (--help lists the options)\n", why);
        }
        MPI_Finalize();
        return 2;
    }
    for (m = 0; m < run.opt.migrations; ++m) {
        if (run.opt.migrate[m].to >= run.ranks) {
            if (run.rank == 0) {
                fprintf(stderr, "femxdem: --migrate: rank %d does not exist (%d ranks)\n",
                        run.opt.migrate[m].to, run.ranks);
            }
            MPI_Finalize();
            return 2;
        }
    }
    run.n = run.opt.elements;
    fx_column_init(&run.column, run.n, run.opt.height, run.opt.top_z, run.opt.normal_stress);
    allocate(&run);
    block_split(&run);
    if (run.rank == 0) {
        fx_print_config(stdout, &run.opt, run.ranks);
    }
    if (run.opt.restart != NULL) {
        status = restart(&run, run.opt.restart);
    } else {
        status = prepare(&run);
        if (status == 0) {
            if (run.rank == 0) {
                printf("dt,%.17g\n", run.dt);
            }
            initial_state(&run);
        }
    }
    for (k = run.done + 1; status == 0 && k <= run.opt.increments; ++k) {
        if (!increment(&run, k)) {
            if (run.rank == 0) {
                fprintf(stderr, "femxdem: increment %ld failed; stopping\n", k);
            }
            status = 3;
            break;
        }
        for (m = 0; m < run.opt.migrations; ++m) {
            if (run.opt.migrate[m].after == k) {
                migrate(&run, run.opt.migrate[m].element, run.opt.migrate[m].to);
            }
        }
        if (run.opt.checkpoint_dir != NULL && run.opt.checkpoint_after == k &&
            checkpoint(&run, run.opt.checkpoint_dir) != 0) {
            status = 2;
        }
        if (run.opt.stop_after == k) {
            break;
        }
    }
    print_timing(&run, now() - start);
    release(&run);
    MPI_Finalize();
    return status == 0 ? 0 : (status < 0 ? 2 : status);
}
