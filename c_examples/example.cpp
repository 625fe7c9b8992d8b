// example.cpp: a shear cell built by hand with the C++ wrapper (shearcell.hpp).
//
// A cubic lattice of spheres between the walls is compressed by a load-controlled bottom
// wall (5 kPa), then sheared by moving the top and bottom walls in opposite x directions.
// After each phase it prints the whole-sample stress (Pa, compression positive, row-major)
// and the bottom wall's normal stress. It also shows the wrapper's error handling (an
// unstable time step and a moved-from handle throw shearcell::Error) and an exact rollback
// through a snapshot.
//
// usage: example [spheres_per_edge [compression_steps [shear_steps]]]   (default 5 4000 2000)
#include "shearcell.hpp"

#include <cstdio>
#include <cstdlib>

namespace {

void print_row(const char *phase, const shearcell::Cell &cell) {
    ShearcellMeasurement m = cell.measure_cell();
    std::printf("%s,%.17g", phase, m.time);
    for (int i = 0; i < 9; ++i) {
        std::printf(",%.17g", m.stress[i]);
    }
    std::printf(",%.17g\n", m.wall_sigma_bottom);
}

} // namespace

int main(int argc, char **argv) {
    const int side = argc > 1 ? std::atoi(argv[1]) : 5;
    const std::size_t compression_steps = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 4000;
    const std::size_t shear_steps = argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 2000;
    const double spacing = 5.2e-3;     // lattice spacing, m
    const double stress = 5.0e3;       // applied normal stress, Pa
    const double wall_mass = 0.05;     // kg
    const double shear_rate = 1.0;     // 1/s

    try {
        // The getters that cannot fail return their struct by value.
        const ShearcellVersion version = shearcell::version();
        std::printf("shearcell %u.%u.%u\n", version.major, version.minor, version.patch);
        ShearcellCellDef def = shearcell::cell_def_default();
        def.length_x = side * spacing;
        def.length_y = side * spacing;
        def.bottom_z = 0.0;
        def.top_z = side * spacing;
        shearcell::Cell cell =
            shearcell::Cell::create(def, shearcell::capacity_spheres(static_cast<std::size_t>(side * side * side)));

        ShearcellSphereDef sphere = shearcell::sphere_def_default();
        for (int k = 0; k < side; ++k) {
            for (int j = 0; j < side; ++j) {
                for (int i = 0; i < side; ++i) {
                    sphere.position[0] = (i + 0.5) * spacing;
                    sphere.position[1] = (j + 0.5) * spacing;
                    sphere.position[2] = (k + 0.5) * spacing;
                    sphere.radius = 2.3e-3 + 0.05e-3 * ((i + 2 * j + 3 * k) % 4);
                    cell.add_sphere(sphere);
                }
            }
        }

        // An unstable time step is refused with a status and a message; the cell is unchanged.
        const double dt = cell.time_step();
        try {
            cell.set_time_step(1.0);
        } catch (const shearcell::Error &e) {
            std::printf("refused: %s\n", shearcell::status_string(e.status()).c_str());
            std::fprintf(stderr, "  %s\n", e.what());
        }
        if (cell.time_step() != dt) {
            std::fprintf(stderr, "the time step changed after a refused call\n");
            return 1;
        }

        // Compression under the load.
        cell.set_wall_load(SHEARCELL_WALL_BOTTOM, wall_mass, stress * def.length_x * def.length_y);
        cell.step(compression_steps);
        print_row("compressed", cell);

        // Shear: walls in opposite x directions.
        const double v = 0.5 * shear_rate * cell.info().gap;
        cell.set_wall_velocity(SHEARCELL_WALL_TOP, {-v, 0.0, 0.0});
        cell.set_wall_velocity(SHEARCELL_WALL_BOTTOM, {v, 0.0, 0.0});
        cell.step(shear_steps);
        print_row("sheared", cell);

        // Ownership moves; the moved-from object holds no handle and refuses calls.
        shearcell::Cell owner = std::move(cell);
        try {
            cell.step(1);
        } catch (const shearcell::Error &e) {
            std::printf("moved-from: %s\n", shearcell::status_string(e.status()).c_str());
        }

        // Exact rollback: snapshot, step, restore, step again: the same bits.
        const std::vector<std::uint8_t> snapshot = owner.snapshot();
        const std::uint64_t before = owner.state_hash();
        owner.step(100);
        const std::uint64_t first = owner.state_hash();
        owner.restore(snapshot);
        const bool restored = owner.state_hash() == before;
        owner.step(100);
        const bool replayed = owner.state_hash() == first;
        std::printf("rollback: restored %s, replay %s\n", restored ? "identical" : "DIFFERENT",
                    replayed ? "identical" : "DIFFERENT");

        // The same replay on the handle's own pool of threads: the same bits again.
        owner.restore(snapshot);
        owner.set_threads(2);
        owner.step(100);
        const bool pooled = owner.state_hash() == first;
        std::printf("pool of %zu threads: replay %s\n", owner.threads(),
                    pooled ? "identical" : "DIFFERENT");

        // The continuum model, RAII as well.
        shearcell::Continuum continuum(
            shearcell::continuum_params_default(SHEARCELL_CONTINUUM_CASE_DENSE));
        continuum.step(0.01, 10);
        std::printf("continuum: t = %.2f s, sigma_zz = %.1f Pa, %zu rows\n",
                    continuum.measure().time, continuum.measure().sigma_zz,
                    continuum.profile(0).size());
        return restored && replayed && pooled ? 0 : 1;
    } catch (const shearcell::Error &e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
