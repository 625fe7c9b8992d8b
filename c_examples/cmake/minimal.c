/* The smallest shearcell host: the library version and a short run of the paper's sample
 * at 60 particles, built through CMake's find_package(shearcell). Prints "shearcell X.Y.Z
 * <particles> <contacts>" and exits 0. */
#include "shearcell.h"
#include <stdio.h>

int main(void) {
    ShearcellVersion v = shearcell_version(); /* cannot fail: returned by value */
    ShearcellSampleDef sample;
    ShearcellCell *cell = NULL;
    ShearcellMessage msg;
    size_t particles = 0, contacts = 0;
    shearcell_sample_scaled(SHEARCELL_SCENARIO_SPHERES_DENSE, 60, &sample);
    if (shearcell_cell_create_scenario(&sample, NULL, &cell, &msg) != SHEARCELL_STATUS_OK) {
        fprintf(stderr, "%s\n", msg.text);
        return 1;
    }
    if (shearcell_cell_protocol_step(cell, 2000, NULL) != SHEARCELL_STATUS_OK) return 1;
    shearcell_cell_particle_count(cell, &particles);
    shearcell_cell_contacts(cell, NULL, &contacts); /* the size query */
    printf("shearcell %u.%u.%u %zu %zu\n", v.major, v.minor, v.patch, particles, contacts);
    shearcell_cell_destroy(cell);
    return particles == 60 ? 0 : 1;
}
