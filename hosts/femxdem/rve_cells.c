/*
 * rve_cells.c: the shearcell RVEs of femxdem (see rve_cells.h).
 */
#define _POSIX_C_SOURCE 200809L /* getpid */
#include "rve_cells.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char CELL_MAGIC[8] = {'F', 'X', 'D', 'M', 'C', 'E', 'L', 'L'};
enum { CELL_VERSION = 1, CELL_HEADER_WORDS = 9 };

int fx_errorf(FxError *error, int status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(error->text, sizeof error->text, format, args);
    va_end(args);
    error->status = status;
    return status;
}

int fx_fail(FxError *error, ShearcellStatus status, const ShearcellCell *cell, const char *what) {
    char last[512];
    size_t written = 0;
    last[0] = '\0';
    if (cell != NULL) {
        ShearcellStatus s = shearcell_cell_last_error(cell, last, sizeof last, &written);
        if (s != SHEARCELL_STATUS_OK && s != SHEARCELL_STATUS_BUFFER_TOO_SMALL) {
            last[0] = '\0';
        }
    }
    return fx_errorf(error, (int)status, "%s: %s%s%s", what, shearcell_status_string(status),
                     last[0] != '\0' ? ": " : "", last);
}

static int host_fail(FxError *error, const char *what, const char *path) {
    return fx_errorf(error, -1, "%s: %s", path, what);
}

uint64_t fx_prep_seed(const FxPrep *prep, int element) {
    ShearcellSampleDef sample;
    uint64_t base = prep->seed;
    if (!prep->has_seed) {
        shearcell_sample_scaled(prep->scenario, prep->particles, &sample);
        base = sample.seed;
    }
    return prep->homogeneous ? base : base + (uint64_t)element;
}

int fx_rve_keep(FxRve *rve, FxError *error) {
    size_t size = 0, written = 0;
    ShearcellStatus s = shearcell_cell_snapshot_size(rve->cell, &size);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "snapshot size");
    }
    if (size > rve->kept_room) {
        unsigned char *grown = (unsigned char *)realloc(rve->kept, size);
        if (grown == NULL) {
            return host_fail(error, "out of memory for the kept snapshot", "keep");
        }
        rve->kept = grown;
        rve->kept_room = size;
    }
    s = shearcell_cell_write_snapshot(rve->cell, rve->kept, rve->kept_room, &written);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "write snapshot");
    }
    rve->kept_length = written;
    return 0;
}

int fx_rve_from_bytes(FxRve *rve, int element, const ShearcellCapacity *capacity,
                      const unsigned char *bytes, size_t length, FxError *error) {
    ShearcellCellDef def = shearcell_cell_def_default();
    ShearcellMessage message;
    ShearcellStatus s;
    memset(rve, 0, sizeof *rve);
    rve->element = element;
    rve->capacity = *capacity;
    s = shearcell_cell_create(&def, capacity, &rve->cell, &message);
    if (s != SHEARCELL_STATUS_OK) {
        rve->cell = NULL;
        return fx_errorf(error, (int)s, "create a fresh cell: %s: %s", shearcell_status_string(s),
                         message.text);
    }
    s = shearcell_cell_restore_snapshot(rve->cell, bytes, length);
    if (s != SHEARCELL_STATUS_OK) {
        fx_fail(error, s, rve->cell, "restore the snapshot");
        fx_rve_destroy(rve);
        return (int)s;
    }
    if (fx_rve_keep(rve, error) != 0) {
        fx_rve_destroy(rve);
        return error->status;
    }
    return 0;
}

/* The cache file of a prepared sample. */
static void prep_path(const FxPrep *prep, int element, char *path, size_t room) {
    snprintf(path, room, "%s/prep_s%u_n%lu_seed%llu_t%.17g_v%.17g.cell", prep->prep_dir,
             (unsigned)prep->scenario, (unsigned long)prep->particles,
             (unsigned long long)fx_prep_seed(prep, element), prep->prep_time,
             prep->approach_velocity);
}

int fx_rve_prepare(FxRve *rve, const FxPrep *prep, int element, FxError *error) {
    ShearcellSampleDef sample;
    ShearcellProtocol protocol;
    ShearcellMessage message;
    ShearcellCellInfo info;
    ShearcellStatus s;
    char path[FX_PATH];
    FILE *probe;
    double dt;

    if (prep->prep_dir != NULL) {
        prep_path(prep, element, path, sizeof path);
        probe = fopen(path, "rb");
        if (probe != NULL) {
            fclose(probe);
            return fx_rve_read_file(rve, element, path, error);
        }
    }
    memset(rve, 0, sizeof *rve);
    rve->element = element;
    /* The paper's sample at this count (the side scaled by (n / 5000)^(1/3)), compressed
     * under its protocol without shear: c_examples/rve.c's preparation. */
    s = shearcell_sample_scaled(prep->scenario, prep->particles, &sample);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, NULL, "sample");
    }
    sample.seed = fx_prep_seed(prep, element);
    shearcell_protocol_default(&sample, &protocol);
    protocol.load_change_time = 0.5 * prep->prep_time;
    protocol.friction_start_time = 0.5 * prep->prep_time;
    protocol.shear_start_time = 1.0e9; /* never: compression only */
    if (prep->approach_velocity >= 0.0) {
        protocol.approach_velocity = prep->approach_velocity;
    }
    s = shearcell_cell_create_scenario(&sample, &protocol, &rve->cell, &message);
    if (s != SHEARCELL_STATUS_OK) {
        rve->cell = NULL;
        return fx_errorf(error, (int)s, "create the sample: %s: %s", shearcell_status_string(s),
                         message.text);
    }
    s = shearcell_cell_time_step(rve->cell, &dt);
    if (s == SHEARCELL_STATUS_OK) {
        s = shearcell_cell_protocol_step(rve->cell, (size_t)ceil(prep->prep_time / dt), NULL);
    }
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "preparation");
    }
    s = shearcell_cell_info(rve->cell, &info);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "info");
    }
    rve->capacity = info.capacity;
    if (fx_rve_keep(rve, error) != 0) {
        return error->status;
    }
    if (prep->prep_dir != NULL) {
        return fx_rve_write_file(rve, path, error);
    }
    return 0;
}

int fx_rve_rollback(FxRve *rve, FxError *error) {
    ShearcellStatus s = shearcell_cell_restore_snapshot(rve->cell, rve->kept, rve->kept_length);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "rollback");
    }
    return 0;
}

int fx_rve_trial(FxRve *rve, const double dh[9], size_t steps, ShearcellMeasurement *out,
                 FxError *error) {
    ShearcellStatus s;
    if (fx_rve_rollback(rve, error) != 0) {
        return error->status;
    }
    rve->trials += 1;
    rve->dem_steps += steps;
    s = shearcell_cell_apply_strain_increment(rve->cell, dh, steps, 0, out);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "strain increment");
    }
    return 0;
}

int fx_rve_measure(const FxRve *rve, ShearcellMeasurement *out, FxError *error) {
    ShearcellStatus s = shearcell_cell_measure_cell(rve->cell, out);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "measure");
    }
    return 0;
}

int fx_rve_time_step(const FxRve *rve, double *dt, FxError *error) {
    ShearcellStatus s = shearcell_cell_time_step(rve->cell, dt);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "time step");
    }
    return 0;
}

int fx_rve_set_time_step(FxRve *rve, double dt, FxError *error) {
    double now = 0.0;
    ShearcellStatus s;
    if (fx_rve_time_step(rve, &now, error) != 0) {
        return error->status;
    }
    if (now == dt) {
        return 0;
    }
    s = shearcell_cell_set_time_step(rve->cell, dt);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "set time step");
    }
    return fx_rve_keep(rve, error);
}

int fx_rve_hash(const FxRve *rve, uint64_t *hash, FxError *error) {
    ShearcellStatus s = shearcell_cell_state_hash(rve->cell, hash);
    if (s != SHEARCELL_STATUS_OK) {
        return fx_fail(error, s, rve->cell, "state hash");
    }
    return 0;
}

void fx_rve_destroy(FxRve *rve) {
    if (rve->cell != NULL) {
        shearcell_cell_destroy(rve->cell);
    }
    free(rve->kept);
    rve->cell = NULL;
    rve->kept = NULL;
    rve->kept_length = 0;
    rve->kept_room = 0;
}

int fx_cell_file_write(const char *path, const ShearcellCapacity *capacity,
                       const unsigned char *bytes, size_t length, FxError *error) {
    uint64_t header[CELL_HEADER_WORDS];
    char tmp[FX_PATH + 32];
    FILE *f;
    int ok;
    memcpy(&header[0], CELL_MAGIC, 8);
    header[1] = CELL_VERSION;
    header[2] = capacity->particles;
    header[3] = capacity->sphere_pairs;
    header[4] = capacity->shape_pairs;
    header[5] = capacity->wall_contacts;
    header[6] = capacity->bins;
    header[7] = capacity->shapes;
    header[8] = length;
    if (strlen(path) >= FX_PATH) {
        return host_fail(error, "the path is too long", path);
    }
    /* one temporary name per process: ranks preparing the same sample write it at once */
    snprintf(tmp, sizeof tmp, "%s.%ld.tmp", path, (long)getpid());
    f = fopen(tmp, "wb");
    if (f == NULL) {
        return host_fail(error, "cannot create the file", tmp);
    }
    ok = fwrite(header, sizeof header, 1, f) == 1 && fwrite(bytes, 1, length, f) == length;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        return host_fail(error, "cannot write the file", path);
    }
    return 0;
}

int fx_cell_file_read(const char *path, ShearcellCapacity *capacity, unsigned char **bytes,
                      size_t *length, FxError *error) {
    uint64_t header[CELL_HEADER_WORDS];
    FILE *f = fopen(path, "rb");
    long end;
    *bytes = NULL;
    if (f == NULL) {
        return host_fail(error, "cannot open the cell file", path);
    }
    if (fread(header, sizeof header, 1, f) != 1) {
        fclose(f);
        return host_fail(error, "not a femxdem cell file (shorter than its header)", path);
    }
    if (memcmp(&header[0], CELL_MAGIC, 8) != 0 || header[1] != CELL_VERSION) {
        fclose(f);
        return host_fail(error, "not a femxdem cell file (magic or version)", path);
    }
    fseek(f, 0, SEEK_END);
    end = ftell(f);
    if (end < 0 || (uint64_t)end - sizeof header != header[8]) {
        fclose(f);
        return host_fail(error, "truncated cell file (the snapshot length disagrees)", path);
    }
    fseek(f, (long)sizeof header, SEEK_SET);
    capacity->particles = (size_t)header[2];
    capacity->sphere_pairs = (size_t)header[3];
    capacity->shape_pairs = (size_t)header[4];
    capacity->wall_contacts = (size_t)header[5];
    capacity->bins = (size_t)header[6];
    capacity->shapes = (size_t)header[7];
    *length = (size_t)header[8];
    *bytes = (unsigned char *)malloc(*length > 0 ? *length : 1);
    if (*bytes == NULL || fread(*bytes, 1, *length, f) != *length) {
        fclose(f);
        free(*bytes);
        *bytes = NULL;
        return host_fail(error, "cannot read the snapshot", path);
    }
    fclose(f);
    return 0;
}

int fx_rve_write_file(const FxRve *rve, const char *path, FxError *error) {
    return fx_cell_file_write(path, &rve->capacity, rve->kept, rve->kept_length, error);
}

int fx_rve_read_file(FxRve *rve, int element, const char *path, FxError *error) {
    ShearcellCapacity capacity;
    unsigned char *bytes = NULL;
    size_t length = 0;
    int status;
    memset(rve, 0, sizeof *rve);
    if (fx_cell_file_read(path, &capacity, &bytes, &length, error) != 0) {
        return error->status;
    }
    status = fx_rve_from_bytes(rve, element, &capacity, bytes, length, error);
    free(bytes);
    if (status != 0) {
        char text[sizeof error->text];
        memcpy(text, error->text, sizeof text);
        fx_errorf(error, status, "%s: %s", path, text);
    }
    return status;
}
