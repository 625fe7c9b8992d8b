/*
 * spheres_dense.c: the paper's spheres-dense shear cell (Langston, Ai & Yu 2013, Section 2.2)
 * driven step by step through the shearcell C ABI. Prints CSV: time, stage and the stress
 * tensor of the central region (diameter 0.8 of the smallest cell dimension), Pa,
 * compression positive, with %.17g so that every value round-trips exactly.
 *
 * usage: spheres_dense [particles [t_end [output_interval [seed [time_scale]]]]]
 *   particles        default 5000 (the paper); the cell side scales with the cube root of
 *                    the count to keep the paper's solid fraction (shearcell_sample_scaled)
 *   t_end            simulated seconds, default 6.0
 *   output_interval  seconds between rows, default 0.01
 *   seed             placement seed, default 1
 *   time_scale       multiplies the protocol's times (load change 2.5 s, shear start 3.0 s),
 *                    default 1; tests use a small value for a short run
 *
 * Build: cc -std=c99 spheres_dense.c -I include libshearcell.a -lm -lpthread -ldl
 */
#include "shearcell.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* Report a failed call with the handle's message (or the static status text) and exit. */
static void check(ShearcellStatus status, const ShearcellCell *cell, const char *what) {
    char message[512];
    size_t written = 0;
    if (status == SHEARCELL_STATUS_OK) {
        return;
    }
    fprintf(stderr, "%s failed: %s\n", what, shearcell_status_string(status));
    if (cell != NULL) {
        ShearcellStatus s = shearcell_cell_last_error(cell, message, sizeof message, &written);
        if (s == SHEARCELL_STATUS_OK || s == SHEARCELL_STATUS_BUFFER_TOO_SMALL) {
            fprintf(stderr, "  %s\n", message);
        }
    }
    exit(1);
}

static double arg_double(int argc, char **argv, int i, double fallback) {
    return argc > i ? strtod(argv[i], NULL) : fallback;
}

int main(int argc, char **argv) {
    size_t particles = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 5000;
    double t_end = arg_double(argc, argv, 2, 6.0);
    double interval = arg_double(argc, argv, 3, 0.01);
    unsigned long long seed = argc > 4 ? strtoull(argv[4], NULL, 10) : 1ULL;
    double time_scale = arg_double(argc, argv, 5, 1.0);

    ShearcellSampleDef sample;
    ShearcellProtocol protocol;
    ShearcellMessage message;
    ShearcellCell *cell = NULL;
    ShearcellMeasurement m;
    ShearcellProtocolState state;
    double dt;
    size_t total_steps, steps_per_row, done = 0;
    int k0_recorded = 0;

    check(shearcell_sample_scaled(SHEARCELL_SCENARIO_SPHERES_DENSE, particles, &sample), NULL,
          "shearcell_sample_scaled");
    sample.seed = seed;
    check(shearcell_protocol_default(&sample, &protocol), NULL, "shearcell_protocol_default");
    protocol.load_change_time *= time_scale;
    protocol.friction_start_time *= time_scale;
    protocol.shear_start_time *= time_scale;

    if (shearcell_cell_create_scenario(&sample, &protocol, &cell, &message) != SHEARCELL_STATUS_OK) {
        fprintf(stderr, "cannot create the sample: %s\n", message.text);
        return 1;
    }
    check(shearcell_cell_time_step(cell, &dt), cell, "shearcell_cell_time_step");
    total_steps = (size_t)ceil(t_end / dt);
    steps_per_row = (size_t)round(interval / dt);
    if (steps_per_row < 1) {
        steps_per_row = 1;
    }

    printf("time,stage,sxx,sxy,sxz,syx,syy,syz,szx,szy,szz,solid_fraction,wall_sigma_bottom\n");
    while (done < total_steps) {
        size_t n = total_steps - done < steps_per_row ? total_steps - done : steps_per_row;
        size_t i;
        for (i = 0; i < n; ++i) {
            check(shearcell_cell_protocol_step(cell, 1, NULL), cell, "shearcell_cell_protocol_step");
        }
        done += n;
        check(shearcell_cell_measure_central(cell, 0.8, &m), cell, "shearcell_cell_measure_central");
        check(shearcell_cell_protocol_state(cell, &state), cell, "shearcell_cell_protocol_state");
        if (state.stage == SHEARCELL_STAGE_SHEAR && !k0_recorded && m.ratios_valid) {
            check(shearcell_cell_protocol_record_k0(cell, m.ratio_xx_zz), cell,
                  "shearcell_cell_protocol_record_k0");
            k0_recorded = 1;
        }
        printf("%.17g,%u", m.time, (unsigned)state.stage);
        for (i = 0; i < 9; ++i) {
            printf(",%.17g", m.stress[i]);
        }
        printf(",%.17g,%.17g\n", m.solid_fraction_region, m.wall_sigma_bottom);
    }
    check(shearcell_cell_protocol_state(cell, &state), cell, "shearcell_cell_protocol_state");
    if (state.k0_valid) {
        fprintf(stderr, "K0 = %.4f\n", state.k0);
    }
    check(shearcell_cell_destroy(cell), NULL, "shearcell_cell_destroy");
    return 0;
}
