/*
 * femxdem_options.h: the command line of femxdem (the Fortran driver takes the same).
 */
#ifndef FEMXDEM_OPTIONS_H
#define FEMXDEM_OPTIONS_H

#include "rve_cells.h"

#include <stdio.h>

/** Most --migrate moves of one run. */
#define FX_MAX_MIGRATIONS 16

/** What --wire-fault does to the snapshot bytes of a migration (a test of the receiver). */
enum { FX_WIRE_NONE = 0, FX_WIRE_TRUNCATE = 1, FX_WIRE_FLIP = 2 };

/** After increment `after`, move element `element` to rank `to`. */
typedef struct FxMigration {
    long after;
    int element;
    int to;
} FxMigration;

/** Every option; defaults in fx_parse_options. */
typedef struct FxOptions {
    int elements;           /* N */
    double height;          /* H, m */
    FxPrep prep;            /* the RVE samples */
    long increments;        /* macro increments */
    long steps;             /* DEM steps per increment */
    double shear;           /* nominal shear strain per increment (top du_x = shear H) */
    int top_z;              /* FX_TOP_Z_LOAD or FX_TOP_Z_STRAIN */
    double vertical_strain; /* with strain: top du_z = vertical_strain shear H */
    double normal_stress;   /* p, Pa */
    double tolerance;       /* Pa */
    int max_iterations;
    int max_cuts;
    double probe_shear;  /* dgamma of the tangent probe */
    double probe_normal; /* compressive deps of the tangent probe (> 0) */
    FxMigration migrate[FX_MAX_MIGRATIONS];
    int migrations;
    int wire_fault;
    long checkpoint_after; /* 0: none */
    const char *checkpoint_dir;
    long stop_after; /* 0: run every increment */
    const char *restart;
    const char *init_cell;
} FxOptions;

/** Parse argv: 0 ok, 1 --help, -1 a bad option (described in `why`). */
int fx_parse_options(int argc, char **argv, FxOptions *options, char *why, size_t room);

/** The usage text. */
void fx_print_usage(FILE *out);

/** The "config," line of the output. */
void fx_print_config(FILE *out, const FxOptions *options, int ranks);

#endif /* FEMXDEM_OPTIONS_H */
