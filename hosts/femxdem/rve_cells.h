/*
 * rve_cells.h: the shearcell RVEs of femxdem (no MPI): one handle per Gauss point, its
 * converged state kept as snapshot bytes, trials that start from it, and the cell files
 * of the preparation cache and of checkpoints.
 *
 * A cell file is a 72-byte header of 8-byte fields in the machine's byte order
 * (little-endian on x86-64): the magic "FXDMCELL", the format version 1, the capacity
 * (particles, sphere_pairs, shape_pairs, wall_contacts, bins, shapes) and the snapshot's
 * length, then the snapshot bytes of shearcell_cell_write_snapshot. The capacity lets a
 * reader create a fresh handle that the snapshot restores into.
 */
#ifndef FEMXDEM_RVE_CELLS_H
#define FEMXDEM_RVE_CELLS_H

#include "shearcell.h"

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

/** Longest path femxdem builds (bytes, with the NUL). */
#define FX_PATH 1024

/** A failure: the shearcell status (or -1 for the host's own errors) and a message. */
typedef struct FxError {
    int status;
    char text[2048];
} FxError;

/** How a Gauss point's sample is prepared (as c_examples/rve.c does). */
typedef struct FxPrep {
    uint32_t scenario;        /* ShearcellScenario */
    size_t particles;         /* particles per RVE */
    double prep_time;         /* s: compression under the protocol, no shear */
    double approach_velocity; /* m/s; < 0: the protocol's default */
    int has_seed;             /* 0: the sample's default seed */
    uint64_t seed;            /* base seed; element e uses seed + e */
    int homogeneous;          /* 1: every element uses the base seed */
    const char *prep_dir;     /* cache of prepared samples, or NULL */
} FxPrep;

/** One RVE: its handle, capacity and converged state. */
typedef struct FxRve {
    int element;
    ShearcellCell *cell;
    ShearcellCapacity capacity;
    unsigned char *kept; /* snapshot of the converged state */
    size_t kept_length;
    size_t kept_room;
    uint64_t trials;    /* strain increments applied */
    uint64_t dem_steps; /* DEM steps they took */
} FxRve;

/** The seed of element `element`'s sample. */
uint64_t fx_prep_seed(const FxPrep *prep, int element);

/** Prepare element `element`'s sample (or load it from the cache) and keep its state. */
int fx_rve_prepare(FxRve *rve, const FxPrep *prep, int element, FxError *error);

/** A fresh handle of `capacity` restored from snapshot bytes; the state is kept. On failure
 *  (a refused snapshot: BAD_SNAPSHOT, CAPACITY_EXCEEDED) `rve` holds no handle. */
int fx_rve_from_bytes(FxRve *rve, int element, const ShearcellCapacity *capacity,
                      const unsigned char *bytes, size_t length, FxError *error);

/** Keep the current state as the converged one (a snapshot into `kept`). */
int fx_rve_keep(FxRve *rve, FxError *error);

/** Return to the kept state. */
int fx_rve_rollback(FxRve *rve, FxError *error);

/** A trial from the kept state: restore it, then apply the increment `dh` (row-major,
 *  tension positive) over `steps` DEM steps; `out` receives the whole-cell measurement. */
int fx_rve_trial(FxRve *rve, const double dh[9], size_t steps, ShearcellMeasurement *out,
                 FxError *error);

/** Measure the whole cell now (Pa, compression positive). */
int fx_rve_measure(const FxRve *rve, ShearcellMeasurement *out, FxError *error);

/** The cell's time step, s. */
int fx_rve_time_step(const FxRve *rve, double *dt, FxError *error);

/** Set the time step (left alone when it already is `dt`) and keep the state. */
int fx_rve_set_time_step(FxRve *rve, double dt, FxError *error);

/** The state hash of the cell now. */
int fx_rve_hash(const FxRve *rve, uint64_t *hash, FxError *error);

/** Destroy the handle and free the kept bytes. */
void fx_rve_destroy(FxRve *rve);

/** Write the kept state to `path` as a cell file (through `path`.tmp and a rename). */
int fx_rve_write_file(const FxRve *rve, const char *path, FxError *error);

/** Load a cell file into a fresh handle (fx_rve_from_bytes). */
int fx_rve_read_file(FxRve *rve, int element, const char *path, FxError *error);

/** Write a cell file of `capacity` and snapshot bytes. */
int fx_cell_file_write(const char *path, const ShearcellCapacity *capacity,
                       const unsigned char *bytes, size_t length, FxError *error);

/** Read a cell file; `*bytes` is malloc'ed (the caller frees it). */
int fx_cell_file_read(const char *path, ShearcellCapacity *capacity, unsigned char **bytes,
                      size_t *length, FxError *error);

/** Set `error` to `status` and a printf-formatted message (truncated to fit). */
int fx_errorf(FxError *error, int status, const char *format, ...);

/** Record a failed shearcell call: "<what>: <status text>: <the handle's last error>". */
int fx_fail(FxError *error, ShearcellStatus status, const ShearcellCell *cell, const char *what);

#endif /* FEMXDEM_RVE_CELLS_H */
