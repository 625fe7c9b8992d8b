/*
 * parallel.c: the same run of the paper's protocol three ways -- serially, on the host's
 * pthreads through a ShearcellParallelFor callback, and on the handle's own pool
 * (shearcell_cell_set_threads) -- and the proof that they agree bit for bit: the state
 * hashes are printed and compared.
 *
 *   parallel [particles] [steps] [threads] [scenario]
 *
 * scenario: 0 = spheres dense (default), 2 = the polyhedron mixture, dense.
 */
#define _POSIX_C_SOURCE 200809L

#include "shearcell.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>

#define MAX_HOST_THREADS 64

/* ----- a minimal pthreads "parallel for" ----------------------------------------------- */

typedef struct Host {
    size_t threads;
} Host;

typedef struct Job {
    ShearcellTaskFn task;
    void *task_ctx;
    size_t count;
    size_t next;
    pthread_mutex_t lock;
} Job;

static void *worker(void *arg) {
    Job *job = (Job *)arg;
    for (;;) {
        size_t k;
        pthread_mutex_lock(&job->lock);
        k = job->next++;
        pthread_mutex_unlock(&job->lock);
        if (k >= job->count) {
            return NULL;
        }
        job->task(job->task_ctx, k);
    }
}

/* The contract: call task(task_ctx, k) once for every k in 0..count, on any threads, and
 * return when all calls have returned. Threads are started per call to keep the example
 * short; a real host would keep a pool. */
static void pthread_run(void *user, size_t count, ShearcellTaskFn task, void *task_ctx) {
    const Host *host = (const Host *)user;
    pthread_t threads[MAX_HOST_THREADS];
    size_t started = 0;
    size_t i;
    Job job;
    job.task = task;
    job.task_ctx = task_ctx;
    job.count = count;
    job.next = 0;
    pthread_mutex_init(&job.lock, NULL);
    for (i = 1; i < host->threads && i < MAX_HOST_THREADS; ++i) {
        if (pthread_create(&threads[started], NULL, worker, &job) == 0) {
            ++started;
        }
    }
    worker(&job); /* the calling thread works too (and finishes alone if none started) */
    for (i = 0; i < started; ++i) {
        pthread_join(threads[i], NULL);
    }
    pthread_mutex_destroy(&job.lock);
}

/* ----- the runs ------------------------------------------------------------------------ */

static void fail(ShearcellCell *cell, ShearcellStatus status, const char *what) {
    char text[512];
    size_t written = 0;
    fprintf(stderr, "%s: %s\n", what, shearcell_status_string(status));
    if (cell != NULL && shearcell_cell_last_error(cell, text, sizeof text, &written) ==
                            SHEARCELL_STATUS_OK) {
        fprintf(stderr, "  %s\n", text);
    }
    exit(1);
}

static ShearcellCell *create(size_t particles, uint32_t scenario) {
    ShearcellSampleDef sample;
    ShearcellProtocol protocol;
    ShearcellMessage msg;
    ShearcellCell *cell = NULL;
    /* the paper's number density: the side scaled by (n / 5000)^(1/3) */
    ShearcellStatus s = shearcell_sample_scaled(scenario, particles, &sample);
    if (s != SHEARCELL_STATUS_OK) {
        fail(NULL, s, "shearcell_sample_scaled");
    }
    shearcell_protocol_default(&sample, &protocol);
    protocol.approach_velocity = 0.5;
    s = shearcell_cell_create_scenario(&sample, &protocol, &cell, &msg);
    if (s != SHEARCELL_STATUS_OK) {
        fprintf(stderr, "%s\n", msg.text);
        fail(NULL, s, "shearcell_cell_create_scenario");
    }
    return cell;
}

static uint64_t finish(ShearcellCell *cell) {
    uint64_t hash = 0;
    ShearcellStatus s = shearcell_cell_state_hash(cell, &hash);
    if (s != SHEARCELL_STATUS_OK) {
        fail(cell, s, "shearcell_cell_state_hash");
    }
    shearcell_cell_destroy(cell);
    return hash;
}

int main(int argc, char **argv) {
    size_t particles = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 1500;
    size_t steps = argc > 2 ? (size_t)strtoul(argv[2], NULL, 10) : 300;
    size_t threads = argc > 3 ? (size_t)strtoul(argv[3], NULL, 10) : 4;
    uint32_t scenario = argc > 4 ? (uint32_t)strtoul(argv[4], NULL, 10) : 0;
    uint64_t serial, hosted, pooled;
    size_t done = 0, pool_threads = 0;
    ShearcellCell *cell;
    ShearcellStatus s;
    Host host;
    ShearcellParallelFor pool;

    /* 1. serial */
    cell = create(particles, scenario);
    s = shearcell_cell_protocol_step(cell, steps, &done);
    if (s != SHEARCELL_STATUS_OK) {
        fail(cell, s, "shearcell_cell_protocol_step");
    }
    serial = finish(cell);

    /* 2. the host's pthreads */
    host.threads = threads;
    pool.run = pthread_run;
    pool.threads = threads;
    pool.user = &host;
    cell = create(particles, scenario);
    s = shearcell_cell_protocol_step_parallel(cell, steps, &pool, &done);
    if (s != SHEARCELL_STATUS_OK) {
        fail(cell, s, "shearcell_cell_protocol_step_parallel");
    }
    hosted = finish(cell);

    /* 3. the handle's own pool */
    cell = create(particles, scenario);
    s = shearcell_cell_set_threads(cell, threads);
    if (s != SHEARCELL_STATUS_OK) {
        fail(cell, s, "shearcell_cell_set_threads");
    }
    shearcell_cell_threads(cell, &pool_threads);
    s = shearcell_cell_protocol_step(cell, steps, &done);
    if (s != SHEARCELL_STATUS_OK) {
        fail(cell, s, "shearcell_cell_protocol_step (pool)");
    }
    pooled = finish(cell);

    printf("serial   hash %016llx\n", (unsigned long long)serial);
    printf("pthreads hash %016llx (%lu threads)\n", (unsigned long long)hosted,
           (unsigned long)threads);
    printf("pool     hash %016llx (%lu threads)\n", (unsigned long long)pooled,
           (unsigned long)pool_threads);
    if (serial == hosted && serial == pooled) {
        printf("identical\n");
        return 0;
    }
    printf("DIFFERENT\n");
    return 2;
}
