//! Version and the `*_default` functions that fill definition structs (Box2D style: start
//! from the default, change what you need, pass it to a create call).

use crate::guard::{check_ptr, read, with_message, write};
use crate::status::{FfiResult, ShearcellStatus};
use crate::types::{
    ShearcellCapacity, ShearcellCellDef, ShearcellContactLaw, ShearcellPolyhedronDef,
    ShearcellProtocol, ShearcellSampleDef, ShearcellSphereDef, ShearcellVersion, scenario,
};
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::{Capacity, CellDef, ContactLaw, SampleDef, SphereDef};

/// Version of the snapshot framing of the C ABI.
pub(crate) const FFI_SNAPSHOT_FORMAT: u32 = 1;

fn number(s: &str) -> u32 {
    s.parse().unwrap_or(0)
}

/// A body with an output pointer and no handle: the failure has nowhere to go but the
/// status (these fail only on a bad pointer or argument).
fn fill<T>(
    func: &'static str,
    out: *mut T,
    value: impl FnOnce() -> FfiResult<T>,
) -> ShearcellStatus {
    with_message(func, core::ptr::null_mut(), || {
        check_ptr(out, "out")?;
        let v = value()?;
        // SAFETY: checked; writable by the caller's contract.
        unsafe { write(out, v) };
        Ok(())
    })
}

/// The library version and the snapshot format versions.
///
/// # Safety
/// `out` is NULL (refused with `SHEARCELL_STATUS_NULL_POINTER`) or points to a writable
/// `ShearcellVersion`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_version(out: *mut ShearcellVersion) -> ShearcellStatus {
    fill("shearcell_version", out, || {
        Ok(ShearcellVersion {
            major: number(env!("CARGO_PKG_VERSION_MAJOR")),
            minor: number(env!("CARGO_PKG_VERSION_MINOR")),
            patch: number(env!("CARGO_PKG_VERSION_PATCH")),
            kernel_snapshot_format: shearcell_kernel::snapshot::FORMAT_VERSION,
            snapshot_format: FFI_SNAPSHOT_FORMAT,
        })
    })
}

/// The contact law of the paper's Table 1 with the project's choices for what it leaves
/// open: k_n = 4e4 N/m, k_t = 2/7 k_n, restitution 0.5 for pairs and walls, friction 0.6
/// (particles) and 0.9 (walls), rolling friction 0.005 with damping ratio 0.3, normal force
/// floored at zero.
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellContactLaw`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_contact_law_paper(
    out: *mut ShearcellContactLaw,
) -> ShearcellStatus {
    fill("shearcell_contact_law_paper", out, || {
        Ok(ShearcellContactLaw::from_kernel(&ContactLaw::PAPER))
    })
}

/// The contact law of the `shear5000` peer benchmark (LAMMPS `gran/hooke/history`:
/// k_n = 2000 N/m, dashpot rates 1032.2695 1/s (pairs) and 729.9248 1/s (walls), friction
/// 0.6 / 0.9, no rolling resistance, normal force not floored).
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellContactLaw`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_contact_law_peer_scene(
    out: *mut ShearcellContactLaw,
) -> ShearcellStatus {
    fill("shearcell_contact_law_peer_scene", out, || {
        Ok(ShearcellContactLaw::from_kernel(&ContactLaw::PEER_SCENE))
    })
}

/// The default cell: the paper's spheres cell, 8 cm x 8 cm, walls at z = 0 and z = 0.08 m,
/// the paper's law, skin 0.6 mm, time step chosen automatically (0), no gravity, side walls.
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellCellDef`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_def_default(out: *mut ShearcellCellDef) -> ShearcellStatus {
    fill("shearcell_cell_def_default", out, || {
        Ok(ShearcellCellDef::from_kernel(&CellDef::default()))
    })
}

/// The default sphere: at the origin, radius 2.415 mm, density 2600 kg/m^3, at rest.
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellSphereDef`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_sphere_def_default(
    out: *mut ShearcellSphereDef,
) -> ShearcellStatus {
    fill("shearcell_sphere_def_default", out, || {
        Ok(ShearcellSphereDef::from_kernel(&SphereDef::default()))
    })
}

/// A capacity sized for `particles` spheres in a dense packing with the default skin
/// (8 neighbour pairs and 2 wall candidates per particle, at least 64 of each).
///
/// `particles` must be in 1 ..= SHEARCELL_MAX_PARTICLES (else
/// `SHEARCELL_STATUS_OUT_OF_RANGE`).
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellCapacity`.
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

/// A capacity sized for `particles` of any shape (spheres and rounded polyhedra whose
/// bounding sphere is up to about twice the volume-equivalent sphere): 8 sphere pairs, 16
/// polyhedron pairs and 3 wall candidates per particle (at least 64 of each), 16 shapes.
///
/// `particles` must be in 1 ..= SHEARCELL_MAX_PARTICLES (else
/// `SHEARCELL_STATUS_OUT_OF_RANGE`).
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellCapacity`.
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

/// The default polyhedron: shape id 1 (the first registered shape), at the origin, identity
/// orientation `{0, 0, 0, 1}`, density 2600 kg/m^3, at rest.
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellPolyhedronDef`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_polyhedron_def_default(
    out: *mut ShearcellPolyhedronDef,
) -> ShearcellStatus {
    fill("shearcell_polyhedron_def_default", out, || {
        Ok(ShearcellPolyhedronDef::from_kernel(
            &PolyhedronDef::default(),
        ))
    })
}

/// The paper's sample for `scenario` (a `ShearcellScenario` value): 5000 particles, cell
/// side 0.08 m (spheres) or 0.085 m (mixture), seed 1, diameter spread +-5 %, initial solid
/// fraction 0.3, density 2600 kg/m^3, skin 0.125 diameters, time step 1/25 of the contact
/// duration, the paper's law.
///
/// # Safety
/// `out` is NULL (refused) or points to a writable `ShearcellSampleDef`.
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

/// The protocol of a sample's scenario with the sample's law: dense (15 kPa without friction
/// until 2.5 s, then 5 kPa with friction) or loose (5 kPa with friction throughout); shear
/// from 3.0 s at 0.1 1/s; approach velocity 0.1 m/s; wall mass 0.2 x the particle mass.
///
/// # Safety
/// `sample` is NULL (refused) or points to a readable `ShearcellSampleDef`; `out` is NULL
/// (refused) or points to a writable `ShearcellProtocol`.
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
