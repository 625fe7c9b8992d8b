// shearcell.hpp: a small C++11 RAII wrapper over the shearcell C ABI (include/shearcell.h).
//
// - shearcell::Cell owns one handle: move-only, destroyed in its destructor.
// - Every failed call throws shearcell::Error, which carries the ShearcellStatus and the
//   handle's last-error message (or the creation message).
// - The getters that cannot fail (version, the contact laws, the cell, sphere and polyhedron
//   defaults) return the C function's struct as it is and are noexcept.
// - A moved-from Cell holds no handle; calling it throws Error with
//   SHEARCELL_STATUS_NULL_POINTER (the C ABI refuses the NULL handle).
//
// Header-only; link the program with libshearcell.a -lm -lpthread -ldl (or
// `pkg-config --libs --static shearcell`).
#ifndef SHEARCELL_HPP
#define SHEARCELL_HPP

#include "shearcell.h"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace shearcell {

// A failed call: its status and a readable message.
class Error : public std::runtime_error {
public:
    Error(ShearcellStatus status, const std::string &message)
        : std::runtime_error(message), status_(status) {}
    ShearcellStatus status() const noexcept { return status_; }

private:
    ShearcellStatus status_;
};

// Static text of a status ("SHEARCELL_STATUS_...: ...").
inline std::string status_string(ShearcellStatus status) {
    return shearcell_status_string(status);
}

namespace detail {
inline void check(ShearcellStatus status, const char *what) {
    if (status != SHEARCELL_STATUS_OK) {
        throw Error(status, std::string(what) + ": " + shearcell_status_string(status));
    }
}
} // namespace detail

// The getters that cannot fail return their struct (no status, nothing to throw).
inline ShearcellVersion version() noexcept { return shearcell_version(); }

inline ShearcellContactLaw contact_law_paper() noexcept { return shearcell_contact_law_paper(); }

inline ShearcellContactLaw contact_law_peer_scene() noexcept {
    return shearcell_contact_law_peer_scene();
}

inline ShearcellCellDef cell_def_default() noexcept { return shearcell_cell_def_default(); }

inline ShearcellSphereDef sphere_def_default() noexcept { return shearcell_sphere_def_default(); }

inline ShearcellCapacity capacity_spheres(std::size_t particles) {
    ShearcellCapacity capacity;
    detail::check(shearcell_capacity_spheres(particles, &capacity), "shearcell_capacity_spheres");
    return capacity;
}

inline ShearcellSampleDef sample_def_default(ShearcellScenario scenario) {
    ShearcellSampleDef def;
    detail::check(shearcell_sample_def_default(scenario, &def), "shearcell_sample_def_default");
    return def;
}

// The paper's sample with `particles` particles in a cell scaled by (particles / 5000)^(1/3).
inline ShearcellSampleDef sample_scaled(ShearcellScenario scenario, std::size_t particles) {
    ShearcellSampleDef def;
    detail::check(shearcell_sample_scaled(scenario, particles, &def), "shearcell_sample_scaled");
    return def;
}

inline ShearcellProtocol protocol_default(const ShearcellSampleDef &sample) {
    ShearcellProtocol protocol;
    detail::check(shearcell_protocol_default(&sample, &protocol), "shearcell_protocol_default");
    return protocol;
}

// One shear cell. Not copyable; movable. One thread at a time per Cell.
class Cell {
public:
    // An empty cell of the given definition and capacity.
    static Cell create(const ShearcellCellDef &def, const ShearcellCapacity &capacity) {
        ShearcellCell *handle = nullptr;
        ShearcellMessage message;
        ShearcellStatus status = shearcell_cell_create(&def, &capacity, &handle, &message);
        if (status != SHEARCELL_STATUS_OK) {
            throw Error(status, message.text);
        }
        return Cell(handle);
    }

    // One of the paper's samples with its protocol (nullptr: the scenario's own).
    static Cell create_scenario(const ShearcellSampleDef &sample,
                                const ShearcellProtocol *protocol = nullptr) {
        ShearcellCell *handle = nullptr;
        ShearcellMessage message;
        ShearcellStatus status = shearcell_cell_create_scenario(&sample, protocol, &handle, &message);
        if (status != SHEARCELL_STATUS_OK) {
            throw Error(status, message.text);
        }
        return Cell(handle);
    }

    Cell(Cell &&other) noexcept : handle_(other.handle_) { other.handle_ = nullptr; }
    Cell &operator=(Cell &&other) noexcept {
        if (this != &other) {
            reset();
            handle_ = other.handle_;
            other.handle_ = nullptr;
        }
        return *this;
    }
    Cell(const Cell &) = delete;
    Cell &operator=(const Cell &) = delete;
    ~Cell() { reset(); }

    // Whether this object owns a handle.
    explicit operator bool() const noexcept { return handle_ != nullptr; }
    // The raw handle, for calls the wrapper does not cover (still owned by this object).
    ShearcellCell *get() const noexcept { return handle_; }

    std::size_t add_sphere(const ShearcellSphereDef &def) {
        std::size_t index = 0;
        check(shearcell_cell_add_sphere(handle_, &def, &index), "shearcell_cell_add_sphere");
        return index;
    }

    void step(std::size_t count) {
        check(shearcell_cell_step(handle_, count, nullptr), "shearcell_cell_step");
    }
    void protocol_step(std::size_t count) {
        check(shearcell_cell_protocol_step(handle_, count, nullptr), "shearcell_cell_protocol_step");
    }

    // Vectors by value, m/s: cell.set_wall_velocity(SHEARCELL_WALL_TOP, {-v, 0.0, 0.0}).
    void set_wall_velocity(ShearcellWall wall, ShearcellVec3 velocity) {
        check(shearcell_cell_set_wall_velocity(handle_, wall, velocity),
              "shearcell_cell_set_wall_velocity");
    }
    void set_particle_velocity(std::size_t index, ShearcellVec3 velocity,
                               ShearcellVec3 angular_velocity) {
        check(shearcell_cell_set_particle_velocity(handle_, index, velocity, angular_velocity),
              "shearcell_cell_set_particle_velocity");
    }
    void set_gravity(ShearcellVec3 gravity) {
        check(shearcell_cell_set_gravity(handle_, gravity), "shearcell_cell_set_gravity");
    }
    void set_wall_load(ShearcellWall wall, double mass, double load) {
        check(shearcell_cell_set_wall_load(handle_, wall, mass, load), "shearcell_cell_set_wall_load");
    }
    void set_wall_kinematic(ShearcellWall wall) {
        check(shearcell_cell_set_wall_kinematic(handle_, wall), "shearcell_cell_set_wall_kinematic");
    }
    ShearcellWallState wall_state(ShearcellWall wall) const {
        ShearcellWallState state;
        check(shearcell_cell_wall_state(handle_, wall, &state), "shearcell_cell_wall_state");
        return state;
    }

    ShearcellContactLaw law() const {
        ShearcellContactLaw law;
        check(shearcell_cell_law(handle_, &law), "shearcell_cell_law");
        return law;
    }
    void set_law(const ShearcellContactLaw &law) {
        check(shearcell_cell_set_law(handle_, &law), "shearcell_cell_set_law");
    }
    void set_friction(double particle, double wall, double side_wall) {
        check(shearcell_cell_set_friction(handle_, particle, wall, side_wall),
              "shearcell_cell_set_friction");
    }

    double time_step() const {
        double dt = 0.0;
        check(shearcell_cell_time_step(handle_, &dt), "shearcell_cell_time_step");
        return dt;
    }
    double stable_time_step() const {
        double dt = 0.0;
        check(shearcell_cell_stable_time_step(handle_, &dt), "shearcell_cell_stable_time_step");
        return dt;
    }
    void set_time_step(double dt) {
        check(shearcell_cell_set_time_step(handle_, dt), "shearcell_cell_set_time_step");
    }

    ShearcellCellInfo info() const {
        ShearcellCellInfo info;
        check(shearcell_cell_info(handle_, &info), "shearcell_cell_info");
        return info;
    }
    ShearcellProtocolState protocol_state() const {
        ShearcellProtocolState state;
        check(shearcell_cell_protocol_state(handle_, &state), "shearcell_cell_protocol_state");
        return state;
    }

    ShearcellMeasurement measure_central(double fraction = 0.8) const {
        ShearcellMeasurement m;
        check(shearcell_cell_measure_central(handle_, fraction, &m), "shearcell_cell_measure_central");
        return m;
    }
    ShearcellMeasurement measure_cell() const {
        ShearcellMeasurement m;
        check(shearcell_cell_measure_cell(handle_, &m), "shearcell_cell_measure_cell");
        return m;
    }

    // Particle centres, 3 doubles per particle, x wrapped.
    std::vector<double> positions() const {
        std::size_t count = 0;
        check(shearcell_cell_particle_count(handle_, &count), "shearcell_cell_particle_count");
        std::vector<double> out(3 * count + 3);
        check(shearcell_cell_positions(handle_, out.data(), &count), "shearcell_cell_positions");
        out.resize(3 * count);
        return out;
    }

    // RVE increment: dh row-major (tension positive), then the whole-sample measurement.
    ShearcellMeasurement apply_strain_increment(const double dh[9], std::size_t steps, bool affine) {
        ShearcellMeasurement m;
        check(shearcell_cell_apply_strain_increment(handle_, dh, steps, affine ? 1u : 0u, &m),
              "shearcell_cell_apply_strain_increment");
        return m;
    }

    std::vector<std::uint8_t> snapshot() const {
        std::size_t size = 0;
        check(shearcell_cell_snapshot_size(handle_, &size), "shearcell_cell_snapshot_size");
        std::vector<std::uint8_t> bytes(size);
        std::size_t written = 0;
        check(shearcell_cell_write_snapshot(handle_, bytes.data(), bytes.size(), &written),
              "shearcell_cell_write_snapshot");
        bytes.resize(written);
        return bytes;
    }
    void restore(const std::vector<std::uint8_t> &bytes) {
        check(shearcell_cell_restore_snapshot(handle_, bytes.data(), bytes.size()),
              "shearcell_cell_restore_snapshot");
    }
    std::uint64_t state_hash() const {
        std::uint64_t hash = 0;
        check(shearcell_cell_state_hash(handle_, &hash), "shearcell_cell_state_hash");
        return hash;
    }

    // ----- polyhedra -----
    // A built-in shape (core circumradius; half edge for a cube); returns its shape id.
    std::uint32_t add_regular_shape(ShearcellShapeKind kind, double core_size, double rounding) {
        std::uint32_t id = 0;
        check(shearcell_cell_add_regular_shape(handle_, kind, core_size, rounding, &id),
              "shearcell_cell_add_regular_shape");
        return id;
    }
    // The convex hull of points {x, y, z} (3 doubles each), rounded; returns its shape id.
    std::uint32_t add_convex_shape(const std::vector<double> &points, double rounding,
                                   ShearcellBodyFrame *frame = nullptr) {
        std::uint32_t id = 0;
        check(shearcell_cell_add_convex_shape(handle_, points.data(), points.size() / 3, rounding,
                                              &id, frame),
              "shearcell_cell_add_convex_shape");
        return id;
    }
    std::size_t add_polyhedron(const ShearcellPolyhedronDef &def) {
        std::size_t index = 0;
        check(shearcell_cell_add_polyhedron(handle_, &def, &index), "shearcell_cell_add_polyhedron");
        return index;
    }
    ShearcellShapeInfo shape_info(std::uint32_t shape_id) const {
        ShearcellShapeInfo info;
        check(shearcell_cell_shape_info(handle_, shape_id, &info), "shearcell_cell_shape_info");
        return info;
    }

    // ----- threads -----
    // The handle's own pool (0: the machine's parallelism, 1: serial). Same bits either way.
    void set_threads(std::size_t threads) {
        check(shearcell_cell_set_threads(handle_, threads), "shearcell_cell_set_threads");
    }
    std::size_t threads() const {
        std::size_t n = 0;
        check(shearcell_cell_threads(handle_, &n), "shearcell_cell_threads");
        return n;
    }
    // Steps on the host's threads (see ShearcellParallelFor for the contract).
    void step_parallel(std::size_t count, const ShearcellParallelFor &pool) {
        check(shearcell_cell_step_parallel(handle_, count, &pool, nullptr),
              "shearcell_cell_step_parallel");
    }
    void protocol_step_parallel(std::size_t count, const ShearcellParallelFor &pool) {
        check(shearcell_cell_protocol_step_parallel(handle_, count, &pool, nullptr),
              "shearcell_cell_protocol_step_parallel");
    }

    // The message of the last failed call on this handle ("" if none or no handle).
    std::string last_error() const {
        if (handle_ == nullptr) {
            return std::string();
        }
        std::size_t needed = 0;
        char probe[1];
        shearcell_cell_last_error(handle_, probe, sizeof probe, &needed);
        std::vector<char> text(needed > 0 ? needed : 1);
        std::size_t written = 0;
        if (shearcell_cell_last_error(handle_, text.data(), text.size(), &written) != SHEARCELL_STATUS_OK) {
            return std::string();
        }
        return std::string(text.data());
    }

private:
    explicit Cell(ShearcellCell *handle) : handle_(handle) {}

    void reset() noexcept {
        if (handle_ != nullptr) {
            shearcell_cell_destroy(handle_);
            handle_ = nullptr;
        }
    }

    void check(ShearcellStatus status, const char *what) const {
        if (status != SHEARCELL_STATUS_OK) {
            // BUSY cannot record a message and POISONED keeps the panic's: use the status.
            std::string detail;
            if (status != SHEARCELL_STATUS_BUSY && status != SHEARCELL_STATUS_POISONED) {
                detail = last_error();
            }
            if (detail.empty()) {
                detail = std::string(what) + ": " + shearcell_status_string(status);
            }
            throw Error(status, detail);
        }
    }

    ShearcellCell *handle_ = nullptr;
};

inline ShearcellCapacity capacity_mixed(std::size_t particles) {
    ShearcellCapacity capacity;
    detail::check(shearcell_capacity_mixed(particles, &capacity), "shearcell_capacity_mixed");
    return capacity;
}

inline ShearcellPolyhedronDef polyhedron_def_default() noexcept {
    return shearcell_polyhedron_def_default();
}

inline ShearcellContinuumParams continuum_params_default(ShearcellContinuumCase paper_case) {
    ShearcellContinuumParams params;
    detail::check(shearcell_continuum_params_default(paper_case, &params),
                  "shearcell_continuum_params_default");
    return params;
}

// The paper's 2D continuum model (one handle). Not copyable; movable.
class Continuum {
public:
    explicit Continuum(const ShearcellContinuumParams &params) {
        ShearcellMessage message;
        ShearcellStatus status = shearcell_continuum_create(&params, &handle_, &message);
        if (status != SHEARCELL_STATUS_OK) {
            throw Error(status, message.text);
        }
    }
    Continuum(Continuum &&other) noexcept : handle_(other.handle_) { other.handle_ = nullptr; }
    Continuum &operator=(Continuum &&other) noexcept {
        if (this != &other) {
            reset();
            handle_ = other.handle_;
            other.handle_ = nullptr;
        }
        return *this;
    }
    Continuum(const Continuum &) = delete;
    Continuum &operator=(const Continuum &) = delete;
    ~Continuum() { reset(); }

    ShearcellContinuum *get() const noexcept { return handle_; }

    void step(double dt, std::size_t count) {
        check(shearcell_continuum_step(handle_, dt, count, nullptr), "shearcell_continuum_step");
    }
    void set_external_load(double load) {
        check(shearcell_continuum_set_external_load(handle_, load),
              "shearcell_continuum_set_external_load");
    }
    ShearcellContinuumMeasurement measure() const {
        ShearcellContinuumMeasurement m;
        check(shearcell_continuum_measure(handle_, &m), "shearcell_continuum_measure");
        return m;
    }
    ShearcellContinuumInfo info() const {
        ShearcellContinuumInfo i;
        check(shearcell_continuum_info(handle_, &i), "shearcell_continuum_info");
        return i;
    }
    std::vector<ShearcellContinuumRow> profile(std::size_t column) const {
        std::vector<ShearcellContinuumRow> rows(info().params.rows);
        std::size_t count = rows.size();
        check(shearcell_continuum_profile(handle_, column, rows.data(), &count),
              "shearcell_continuum_profile");
        rows.resize(count);
        return rows;
    }
    std::uint64_t state_hash() const {
        std::uint64_t hash = 0;
        check(shearcell_continuum_state_hash(handle_, &hash), "shearcell_continuum_state_hash");
        return hash;
    }
    std::string last_error() const {
        if (handle_ == nullptr) {
            return std::string();
        }
        std::vector<char> text(512);
        std::size_t written = 0;
        if (shearcell_continuum_last_error(handle_, text.data(), text.size(), &written) !=
            SHEARCELL_STATUS_OK) {
            return std::string();
        }
        return std::string(text.data());
    }

private:
    void reset() noexcept {
        if (handle_ != nullptr) {
            shearcell_continuum_destroy(handle_);
            handle_ = nullptr;
        }
    }
    void check(ShearcellStatus status, const char *what) const {
        if (status != SHEARCELL_STATUS_OK) {
            std::string detail;
            if (status != SHEARCELL_STATUS_BUSY && status != SHEARCELL_STATUS_POISONED) {
                detail = last_error();
            }
            if (detail.empty()) {
                detail = std::string(what) + ": " + shearcell_status_string(status);
            }
            throw Error(status, detail);
        }
    }

    ShearcellContinuum *handle_ = nullptr;
};

} // namespace shearcell

#endif // SHEARCELL_HPP
