//! Version and the `*_default` functions that give definition structs (Box2D style: start
//! from the default, change what you need, pass it to a create call).
//!
//! The getters that cannot fail (the version, the two contact laws, the cell, sphere and
//! polyhedron defaults) return their struct by value, as Box2D's `b2DefaultWorldDef` does:
//! no argument, no status, nothing to check. Their bodies copy constants and plain fields
//! (no allocation, no indexing, no arithmetic that can overflow), so they cannot panic and
//! need no guard. The calls with an argument that can be bad (a scenario id, a particle
//! count, a sample) keep a status and an output pointer.

use crate::defs::{
    ShearcellCapacity, ShearcellCellDef, ShearcellContactLaw, ShearcellPolyhedronDef,
    ShearcellProtocol, ShearcellSampleDef, ShearcellSphereDef,
};
use crate::guard::{fill, read, set_quiet_panics, with_message};
use crate::status::{Failure, ShearcellStatus};
use crate::types::{SHEARCELL_MAX_PARTICLES, ShearcellVersion, flag, scenario};
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::{Capacity, CellDef, ContactLaw, SampleDef, SphereDef};

/// Version of the snapshot framing of the C ABI.
pub(crate) const FFI_SNAPSHOT_FORMAT: u32 = shearcell_kernel::snapshot::FORMAT_VERSION;

/// A decimal version component, at compile time (a non-digit fails the build).
const fn number(s: &str) -> u32 {
    let bytes = s.as_bytes();
    let mut value: u32 = 0;
    let mut i = 0;
    while i < bytes.len() {
        let digit = bytes[i].wrapping_sub(b'0');
        assert!(digit < 10, "a version component is a decimal number");
        value = value * 10 + digit as u32;
        i += 1;
    }
    value
}

// Evaluated by the compiler: `shearcell_version` only copies them.
const VERSION_MAJOR: u32 = number(env!("CARGO_PKG_VERSION_MAJOR"));
const VERSION_MINOR: u32 = number(env!("CARGO_PKG_VERSION_MINOR"));
const VERSION_PATCH: u32 = number(env!("CARGO_PKG_VERSION_PATCH"));

/// The library version and the snapshot format versions.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_version() -> ShearcellVersion {
    ShearcellVersion {
        major: VERSION_MAJOR,
        minor: VERSION_MINOR,
        patch: VERSION_PATCH,
        kernel_snapshot_format: shearcell_kernel::snapshot::FORMAT_VERSION,
        snapshot_format: FFI_SNAPSHOT_FORMAT,
    }
}

/// Print nothing on a panic inside the library (`quiet` = 1) or print as usual (0, default).
///
/// A process-wide switch over the panic hook (the only global state of the library): a
/// caught panic still returns `PANIC` with its message in the handle's last error, but
/// nothing reaches the host's stderr. `quiet` other than 0 or 1 is `OUT_OF_RANGE`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_set_quiet_panics(quiet: u32) -> ShearcellStatus {
    with_message("shearcell_set_quiet_panics", core::ptr::null_mut(), || {
        set_quiet_panics(flag(quiet, "quiet")?);
        Ok(())
    })
}

/// The contact law of the paper's Table 1: k_n = 4e4 N/m, restitution 0.5, friction 0.6 / 0.9.
///
/// With the project's choices for what the paper leaves open: k_t = 2/7 k_n, restitution
/// 0.5 for pairs and walls, friction 0.6 (particles) and 0.9 (walls), rolling friction
/// 0.005 with damping ratio 0.3, normal force floored at zero.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_contact_law_paper() -> ShearcellContactLaw {
    ShearcellContactLaw::from_kernel(&ContactLaw::PAPER)
}

/// The contact law of the shear5000 peer benchmark (LAMMPS gran/hooke/history, k_n = 2000 N/m).
///
/// Dashpot rates 1032.2695 1/s (pairs) and 729.9248 1/s (walls), friction 0.6 / 0.9, no
/// rolling resistance, normal force not floored.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_contact_law_peer_scene() -> ShearcellContactLaw {
    ShearcellContactLaw::from_kernel(&ContactLaw::PEER_SCENE)
}

/// The default cell: the paper's spheres cell, 0.08 m x 0.08 m, walls at z = 0 and 0.08 m.
///
/// The paper's law, skin 0.6 mm, time step chosen automatically (0), no gravity, side walls.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_cell_def_default() -> ShearcellCellDef {
    ShearcellCellDef::from_kernel(&CellDef::default())
}

/// The default sphere: at the origin, radius 2.415 mm, density 2600 kg/m^3, at rest.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_sphere_def_default() -> ShearcellSphereDef {
    ShearcellSphereDef::from_kernel(&SphereDef::default())
}

/// A capacity for `particles` spheres (8 pairs and 2 wall contacts per particle, at least 64).
///
/// Sized for a dense packing with the default skin. `particles` must be in
/// 1 ..= SHEARCELL_MAX_PARTICLES (else `OUT_OF_RANGE`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_capacity_spheres(
    particles: usize,
    out: *mut ShearcellCapacity,
) -> ShearcellStatus {
    fill("shearcell_capacity_spheres", out, || {
        let c = ShearcellCapacity::from_kernel(&Capacity::spheres(particles));
        c.to_kernel()?;
        Ok(c)
    })
}

/// A capacity for `particles` of any shape (8 sphere and 16 polyhedron pairs each, 16 shapes).
///
/// Spheres and rounded polyhedra whose bounding sphere is up to about twice the
/// volume-equivalent sphere: 3 wall candidates per particle, at least 64 of each store.
/// `particles` must be in 1 ..= SHEARCELL_MAX_PARTICLES (else `OUT_OF_RANGE`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_capacity_mixed(
    particles: usize,
    out: *mut ShearcellCapacity,
) -> ShearcellStatus {
    fill("shearcell_capacity_mixed", out, || {
        let c = ShearcellCapacity::from_kernel(&Capacity::mixed(particles));
        c.to_kernel()?;
        Ok(c)
    })
}

/// The default polyhedron: shape id 1, at the origin, orientation {0, 0, 0, 1}, 2600 kg/m^3.
///
/// Shape 1 is the first registered shape; the particle is at rest.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_polyhedron_def_default() -> ShearcellPolyhedronDef {
    ShearcellPolyhedronDef::from_kernel(&PolyhedronDef::default())
}

/// The paper's sample of `scenario_id` (a ShearcellScenario): 5000 particles, side 0.08/0.085 m.
///
/// Cell side 0.08 m (spheres) or 0.085 m (mixture), seed 1, diameter spread +-5 %, initial
/// solid fraction 0.3 (spheres) or 0.25 (mixture), density 2600 kg/m^3, skin 0.125
/// diameters, the paper's law. Other particle counts: `shearcell_sample_scaled`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_sample_def_default(
    scenario_id: u32,
    out: *mut ShearcellSampleDef,
) -> ShearcellStatus {
    fill("shearcell_sample_def_default", out, || {
        Ok(ShearcellSampleDef::from_kernel(&SampleDef::paper(
            scenario(scenario_id)?,
        )))
    })
}

/// The paper's sample of `scenario_id` with `particles` particles, side scaled by (n / 5000)^(1/3).
///
/// The kernel's `SampleDef::scaled`: `cell_length = L_paper (particles / 5000)^(1/3)`, m,
/// so that the creation column and the compressed sample keep the paper's proportions; the
/// rest as `shearcell_sample_def_default`. An unknown scenario (not a `ShearcellScenario`)
/// or `particles` outside 1 ..= SHEARCELL_MAX_PARTICLES is refused with `OUT_OF_RANGE`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_sample_scaled(
    scenario_id: u32,
    particles: usize,
    out: *mut ShearcellSampleDef,
) -> ShearcellStatus {
    fill("shearcell_sample_scaled", out, || {
        let scenario = scenario(scenario_id)?;
        if particles == 0 || particles > SHEARCELL_MAX_PARTICLES {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                format!("particles = {particles} is outside 1 ..= {SHEARCELL_MAX_PARTICLES}"),
            ));
        }
        Ok(ShearcellSampleDef::from_kernel(&SampleDef::scaled(
            scenario, particles,
        )))
    })
}

/// The protocol of a sample's scenario: dense or loose preparation, then shear from 3 s at 0.1 1/s.
///
/// With the sample's law: dense (15 kPa without friction until 2.5 s, then 5 kPa with
/// friction) or loose (5 kPa with friction throughout); approach velocity 0.1 m/s; wall
/// mass 0.2 x the particle mass.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_protocol_default(
    sample: *const ShearcellSampleDef,
    out: *mut ShearcellProtocol,
) -> ShearcellStatus {
    fill("shearcell_protocol_default", out, || {
        // SAFETY: the caller's contract.
        let def = unsafe { read(sample, "sample") }?.to_kernel()?;
        Ok(ShearcellProtocol::from_kernel(&def.protocol()))
    })
}
