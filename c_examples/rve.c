/*
 * rve.c: the shear cell as a representative volume (RVE) of a continuum (FEM) host.
 *
 * 1. Prepare a sample: the paper's spheres-dense sample compressed under its protocol (no
 *    shear) for `prep_time` seconds.
 * 2. Run `increments` host increments. Each one is a small simple shear plus a small
 *    vertical compression, given as a displacement-gradient increment dh (row-major,
 *    dh[3*i + j] = d(du_i)/dx_j, tension positive) and applied over `steps` DEM steps; the
 *    whole-sample stress comes back (Pa, compression positive).
 *    Like an implicit host, every increment is first tried at twice the size and
 *    "rejected": the cell is rolled back to the snapshot taken before it, and the hash is
 *    checked against the one before the trial. The accepted increment is then applied, and
 *    applied once more after a second rollback: the replay must reach the same state hash.
 * 3. Print CSV rows (increment, stress tensor of the accepted increment with %.17g) and
 *    exit non-zero if a rollback or a replay was not exact.
 *
 * usage: rve [particles [prep_time [increments [steps [shear_increment]]]]]
 *        defaults: 300 0.3 5 200 1e-4
 */
#include "shearcell.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static ShearcellCell *g_cell_for_messages = NULL;

static void check(ShearcellStatus status, const char *what) {
    char message[512];
    size_t written = 0;
    if (status == SHEARCELL_STATUS_OK) {
        return;
    }
    fprintf(stderr, "%s failed: %s\n", what, shearcell_status_string(status));
    if (g_cell_for_messages != NULL) {
        ShearcellStatus s = shearcell_cell_last_error(g_cell_for_messages, message, sizeof message, &written);
        if (s == SHEARCELL_STATUS_OK || s == SHEARCELL_STATUS_BUFFER_TOO_SMALL) {
            fprintf(stderr, "  %s\n", message);
        }
    }
    exit(2);
}

int main(int argc, char **argv) {
    size_t particles = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 300;
    double prep_time = argc > 2 ? strtod(argv[2], NULL) : 0.3;
    int increments = argc > 3 ? atoi(argv[3]) : 5;
    size_t steps = argc > 4 ? (size_t)strtoul(argv[4], NULL, 10) : 200;
    double shear = argc > 5 ? strtod(argv[5], NULL) : 1e-4;

    ShearcellSampleDef sample;
    ShearcellProtocol protocol;
    ShearcellMessage message;
    ShearcellCell *cell = NULL;
    ShearcellMeasurement m;
    unsigned char *snapshot = NULL;
    size_t size = 0, written = 0, prep_steps;
    double dt;
    int k, failures = 0;

    /* 1. A compressed sample. */
    /* The paper's sample at this count: the cell side scaled by (particles / 5000)^(1/3). */
    check(shearcell_sample_scaled(SHEARCELL_SCENARIO_SPHERES_DENSE, particles, &sample), "sample");
    check(shearcell_protocol_default(&sample, &protocol), "protocol");
    protocol.load_change_time = 0.5 * prep_time;
    protocol.friction_start_time = 0.5 * prep_time;
    protocol.shear_start_time = 1.0e9; /* never: compression only */
    if (shearcell_cell_create_scenario(&sample, &protocol, &cell, &message) != SHEARCELL_STATUS_OK) {
        fprintf(stderr, "cannot create the sample: %s\n", message.text);
        return 2;
    }
    g_cell_for_messages = cell;
    check(shearcell_cell_time_step(cell, &dt), "time step");
    prep_steps = (size_t)ceil(prep_time / dt);
    check(shearcell_cell_protocol_step(cell, prep_steps, NULL), "preparation");

    /* 2. Host increments. */
    printf("increment,sxx,sxy,sxz,syx,syy,syz,szx,szy,szz\n");
    for (k = 0; k < increments; ++k) {
        double dh[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        double trial[9];
        unsigned long long h_before, h_after, h_accepted, h_replay;
        int i;
        dh[2] = shear;          /* d(du_x)/dz: simple shear */
        dh[8] = -0.25 * shear;  /* d(du_z)/dz: a little compression */
        for (i = 0; i < 9; ++i) {
            trial[i] = 2.0 * dh[i];
        }

        check(shearcell_cell_snapshot_size(cell, &size), "snapshot size");
        snapshot = (unsigned char *)realloc(snapshot, size);
        if (snapshot == NULL) {
            fprintf(stderr, "out of memory\n");
            return 2;
        }
        check(shearcell_cell_write_snapshot(cell, snapshot, size, &written), "write snapshot");
        {
            uint64_t h;
            check(shearcell_cell_state_hash(cell, &h), "hash");
            h_before = (unsigned long long)h;
        }

        /* A trial at twice the size, rejected by the host: roll back. */
        check(shearcell_cell_apply_strain_increment(cell, trial, steps, 0, &m), "trial increment");
        check(shearcell_cell_restore_snapshot(cell, snapshot, written), "restore");
        {
            uint64_t h;
            check(shearcell_cell_state_hash(cell, &h), "hash");
            h_after = (unsigned long long)h;
        }
        if (h_after != h_before) {
            fprintf(stderr, "increment %d: the rollback did not restore the state\n", k);
            ++failures;
        }

        /* The accepted increment, then a replay of it after another rollback. */
        check(shearcell_cell_apply_strain_increment(cell, dh, steps, 0, &m), "increment");
        {
            uint64_t h;
            check(shearcell_cell_state_hash(cell, &h), "hash");
            h_accepted = (unsigned long long)h;
        }
        check(shearcell_cell_restore_snapshot(cell, snapshot, written), "restore");
        check(shearcell_cell_apply_strain_increment(cell, dh, steps, 0, &m), "replayed increment");
        {
            uint64_t h;
            check(shearcell_cell_state_hash(cell, &h), "hash");
            h_replay = (unsigned long long)h;
        }
        if (h_replay != h_accepted) {
            fprintf(stderr, "increment %d: the replay after rollback differs\n", k);
            ++failures;
        }

        printf("%d", k);
        for (i = 0; i < 9; ++i) {
            printf(",%.17g", m.stress[i]);
        }
        printf("\n");
    }
    printf("rollback and replay: %s\n", failures == 0 ? "exact" : "NOT EXACT");

    free(snapshot);
    check(shearcell_cell_destroy(cell), "destroy");
    return failures == 0 ? 0 : 1;
}
