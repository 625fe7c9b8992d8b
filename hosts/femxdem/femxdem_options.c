/*
 * femxdem_options.c: the command line of femxdem (see femxdem_options.h).
 */
#include "femxdem_options.h"

#include "column.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void fx_print_usage(FILE *out) {
    fputs("usage: mpirun -np K femxdem [options]\n"
          "  column\n"
          "    --elements N          elements, one RVE each (4)\n"
          "    --height H            column height, m (1)\n"
          "    --increments K        macro increments (5)\n"
          "    --shear G             nominal shear strain per increment: top du_x = G H (1e-4)\n"
          "    --steps M             DEM steps per increment (200)\n"
          "    --top-z load|strain   top under the normal stress p, or top du_z prescribed (load)\n"
          "    --normal-stress P     p, Pa, compression positive (5000)\n"
          "    --vertical-strain R   with strain: top du_z = R G H (0)\n"
          "  solver\n"
          "    --tol T               equilibrium tolerance, Pa (5)\n"
          "    --max-iter I          Newton iterations per piece (10)\n"
          "    --max-cuts C          halvings of an increment that does not converge (3)\n"
          "    --probe-shear D       shear strain of the tangent probe (2.5e-5)\n"
          "    --probe-normal D      compressive vertical strain of the tangent probe (2e-6)\n"
          "  RVEs\n"
          "    --particles n         particles per RVE (300)\n"
          "    --scenario S          0 spheres dense, 1 spheres loose, 2 mix dense, 3 mix loose\n"
          "                          (0)\n"
          "    --prep-time T         preparation (compression, no shear), s (0.3)\n"
          "    --approach V          approach velocity of the preparation, m/s (the protocol's)\n"
          "    --seed S              base seed; element e uses S + e (the sample's)\n"
          "    --homogeneous         every element gets the same sample\n"
          "    --prep-dir DIR        cache of prepared samples (read if present, else written)\n"
          "    --init-cell FILE      (one element) start from this cell file\n"
          "  snapshots\n"
          "    --migrate K:E:R[,...] after increment K move element E to rank R\n"
          "    --wire-fault none|truncate|flip   damage the migrated bytes (a test)\n"
          "    --checkpoint K:DIR    after increment K write DIR/cell_<e>.cell, DIR/column.bin\n"
          "    --stop-after K        stop after increment K\n"
          "    --restart DIR         continue from a checkpoint\n",
          out);
}

static int bad(char *why, size_t room, const char *text, const char *value) {
    snprintf(why, room, "%s: '%s'", text, value);
    return -1;
}

static int parse_double(const char *s, double *out) {
    char *end = NULL;
    *out = strtod(s, &end);
    return end != s && *end == '\0' && isfinite(*out);
}

static int parse_long(const char *s, long *out) {
    char *end = NULL;
    *out = strtol(s, &end, 10);
    return end != s && *end == '\0';
}

static int parse_migrations(const char *s, FxOptions *o) {
    const char *p = s;
    while (*p != '\0') {
        long k, e, r;
        char *end;
        if (o->migrations == FX_MAX_MIGRATIONS) {
            return 0;
        }
        k = strtol(p, &end, 10);
        if (end == p || *end != ':') {
            return 0;
        }
        p = end + 1;
        e = strtol(p, &end, 10);
        if (end == p || *end != ':') {
            return 0;
        }
        p = end + 1;
        r = strtol(p, &end, 10);
        if (end == p || (*end != ',' && *end != '\0') || k < 1 || e < 0 || r < 0) {
            return 0;
        }
        o->migrate[o->migrations].after = k;
        o->migrate[o->migrations].element = (int)e;
        o->migrate[o->migrations].to = (int)r;
        o->migrations += 1;
        p = *end == ',' ? end + 1 : end;
    }
    return 1;
}

int fx_parse_options(int argc, char **argv, FxOptions *o, char *why, size_t room) {
    int i, m;
    memset(o, 0, sizeof *o);
    o->elements = 4;
    o->height = 1.0;
    o->prep.scenario = 0;
    o->prep.particles = 300;
    o->prep.prep_time = 0.3;
    o->prep.approach_velocity = -1.0;
    o->increments = 5;
    o->steps = 200;
    o->shear = 1e-4;
    o->top_z = FX_TOP_Z_LOAD;
    o->vertical_strain = 0.0;
    o->normal_stress = 5000.0;
    o->tolerance = 5.0;
    o->max_iterations = 10;
    o->max_cuts = 3;
    o->probe_shear = 2.5e-5;
    o->probe_normal = 2e-6;
    for (i = 1; i < argc; ++i) {
        const char *name = argv[i], *v;
        long l;
        if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0) {
            return 1;
        }
        if (strcmp(name, "--homogeneous") == 0) {
            o->prep.homogeneous = 1;
            continue;
        }
        if (i + 1 >= argc) {
            return bad(why, room, "missing value or unknown option", name);
        }
        v = argv[++i];
        if (strcmp(name, "--elements") == 0) {
            if (!parse_long(v, &l) || l < 1 || l > 1000000) {
                return bad(why, room, "--elements must be 1 ..= 1000000", v);
            }
            o->elements = (int)l;
        } else if (strcmp(name, "--height") == 0) {
            if (!parse_double(v, &o->height) || o->height <= 0.0) {
                return bad(why, room, "--height must be > 0 (m)", v);
            }
        } else if (strcmp(name, "--increments") == 0) {
            if (!parse_long(v, &o->increments) || o->increments < 0) {
                return bad(why, room, "--increments must be >= 0", v);
            }
        } else if (strcmp(name, "--shear") == 0) {
            if (!parse_double(v, &o->shear)) {
                return bad(why, room, "--shear must be a finite number", v);
            }
        } else if (strcmp(name, "--steps") == 0) {
            if (!parse_long(v, &o->steps) || o->steps < 1 || o->steps > 2147483647L) {
                return bad(why, room, "--steps must be 1 ..= 2^31 - 1", v);
            }
        } else if (strcmp(name, "--top-z") == 0) {
            if (strcmp(v, "load") == 0) {
                o->top_z = FX_TOP_Z_LOAD;
            } else if (strcmp(v, "strain") == 0) {
                o->top_z = FX_TOP_Z_STRAIN;
            } else {
                return bad(why, room, "--top-z must be load or strain", v);
            }
        } else if (strcmp(name, "--normal-stress") == 0) {
            if (!parse_double(v, &o->normal_stress)) {
                return bad(why, room, "--normal-stress must be a finite number (Pa)", v);
            }
        } else if (strcmp(name, "--vertical-strain") == 0) {
            if (!parse_double(v, &o->vertical_strain)) {
                return bad(why, room, "--vertical-strain must be a finite number", v);
            }
        } else if (strcmp(name, "--tol") == 0) {
            if (!parse_double(v, &o->tolerance) || o->tolerance <= 0.0) {
                return bad(why, room, "--tol must be > 0 (Pa)", v);
            }
        } else if (strcmp(name, "--max-iter") == 0) {
            if (!parse_long(v, &l) || l < 1 || l > 1000) {
                return bad(why, room, "--max-iter must be 1 ..= 1000", v);
            }
            o->max_iterations = (int)l;
        } else if (strcmp(name, "--max-cuts") == 0) {
            if (!parse_long(v, &l) || l < 0 || l > 20) {
                return bad(why, room, "--max-cuts must be 0 ..= 20", v);
            }
            o->max_cuts = (int)l;
        } else if (strcmp(name, "--probe-shear") == 0) {
            if (!parse_double(v, &o->probe_shear) || o->probe_shear == 0.0) {
                return bad(why, room, "--probe-shear must be finite and non-zero", v);
            }
        } else if (strcmp(name, "--probe-normal") == 0) {
            if (!parse_double(v, &o->probe_normal) || o->probe_normal == 0.0) {
                return bad(why, room, "--probe-normal must be finite and non-zero", v);
            }
        } else if (strcmp(name, "--particles") == 0) {
            if (!parse_long(v, &l) || l < 1) {
                return bad(why, room, "--particles must be >= 1", v);
            }
            o->prep.particles = (size_t)l;
        } else if (strcmp(name, "--scenario") == 0) {
            if (!parse_long(v, &l) || l < 0 || l > 3) {
                return bad(why, room, "--scenario must be 0 ..= 3", v);
            }
            o->prep.scenario = (uint32_t)l;
        } else if (strcmp(name, "--prep-time") == 0) {
            if (!parse_double(v, &o->prep.prep_time) || o->prep.prep_time <= 0.0) {
                return bad(why, room, "--prep-time must be > 0 (s)", v);
            }
        } else if (strcmp(name, "--approach") == 0) {
            if (!parse_double(v, &o->prep.approach_velocity) || o->prep.approach_velocity < 0.0) {
                return bad(why, room, "--approach must be >= 0 (m/s)", v);
            }
        } else if (strcmp(name, "--seed") == 0) {
            char *end = NULL;
            unsigned long long s = strtoull(v, &end, 10);
            if (end == v || *end != '\0') {
                return bad(why, room, "--seed must be an unsigned integer", v);
            }
            o->prep.has_seed = 1;
            o->prep.seed = (uint64_t)s;
        } else if (strcmp(name, "--prep-dir") == 0) {
            o->prep.prep_dir = v;
        } else if (strcmp(name, "--init-cell") == 0) {
            o->init_cell = v;
        } else if (strcmp(name, "--migrate") == 0) {
            if (!parse_migrations(v, o)) {
                return bad(why, room, "--migrate takes K:E:R[,K:E:R...] (at most 16)", v);
            }
        } else if (strcmp(name, "--wire-fault") == 0) {
            if (strcmp(v, "none") == 0) {
                o->wire_fault = FX_WIRE_NONE;
            } else if (strcmp(v, "truncate") == 0) {
                o->wire_fault = FX_WIRE_TRUNCATE;
            } else if (strcmp(v, "flip") == 0) {
                o->wire_fault = FX_WIRE_FLIP;
            } else {
                return bad(why, room, "--wire-fault must be none, truncate or flip", v);
            }
        } else if (strcmp(name, "--checkpoint") == 0) {
            char *end = NULL;
            o->checkpoint_after = strtol(v, &end, 10);
            if (end == v || *end != ':' || end[1] == '\0' || o->checkpoint_after < 1) {
                return bad(why, room, "--checkpoint takes K:DIR", v);
            }
            o->checkpoint_dir = end + 1;
        } else if (strcmp(name, "--stop-after") == 0) {
            if (!parse_long(v, &o->stop_after) || o->stop_after < 1) {
                return bad(why, room, "--stop-after must be >= 1", v);
            }
        } else if (strcmp(name, "--restart") == 0) {
            o->restart = v;
        } else {
            return bad(why, room, "unknown option", name);
        }
    }
    for (m = 0; m < o->migrations; ++m) {
        if (o->migrate[m].element >= o->elements) {
            snprintf(why, room, "--migrate: element %d does not exist (%d elements)",
                     o->migrate[m].element, o->elements);
            return -1;
        }
    }
    if (o->init_cell != NULL && o->elements != 1) {
        snprintf(why, room, "--init-cell needs --elements 1");
        return -1;
    }
    if (o->init_cell != NULL && o->restart != NULL) {
        snprintf(why, room, "--init-cell and --restart exclude each other");
        return -1;
    }
    return 0;
}

void fx_print_config(FILE *out, const FxOptions *o, int ranks) {
    fprintf(out,
            "config,ranks=%d,elements=%d,height=%.17g,increments=%ld,shear=%.17g,steps=%ld,"
            "top_z=%s,normal_stress=%.17g,vertical_strain=%.17g,tol=%.17g,max_iter=%d,"
            "max_cuts=%d,probe_shear=%.17g,probe_normal=%.17g,particles=%lu,scenario=%u,"
            "prep_time=%.17g,homogeneous=%d\n",
            ranks, o->elements, o->height, o->increments, o->shear, o->steps,
            o->top_z == FX_TOP_Z_LOAD ? "load" : "strain", o->normal_stress, o->vertical_strain,
            o->tolerance, o->max_iterations, o->max_cuts, o->probe_shear, o->probe_normal,
            (unsigned long)o->prep.particles, (unsigned)o->prep.scenario, o->prep.prep_time,
            o->prep.homogeneous);
}
