//! The documented recipe for a smaller sample (`SampleDef::scaled`: the cell side scaled by
//! the cube root of n / 5000) at the default creation solid fraction places every count on
//! every seed: random addition first, a lattice when it jams in a small cell. The placed
//! sample has no contact and every particle lies between the walls.

use shearcell_kernel::{Error, SampleDef, Scenario};
use shearcell_tests::cell;

fn placed(scenario: Scenario, particles: usize, seed: u64) -> Result<(), Error> {
    let mut def = SampleDef::scaled(scenario, particles);
    def.seed = seed;
    let mut c = cell(&def.cell_def(), def.capacity());
    def.populate(&mut c)?;
    assert_eq!(c.len(), particles);
    c.rebuild().unwrap();
    assert_eq!(
        c.contacts(&mut []),
        0,
        "{scenario:?} {particles} seed {seed}: placed without contact"
    );
    for b in c.bodies() {
        assert!(b.position.y >= 0.0 && b.position.y <= c.length_y());
        assert!(b.position.z >= c.bottom_z() && b.position.z <= c.top_z());
    }
    // It steps.
    c.step().unwrap();
    Ok(())
}

#[test]
fn small_sphere_samples_place_on_every_seed() {
    for scenario in [Scenario::SpheresDense, Scenario::SpheresLoose] {
        for n in [50, 60, 100, 150] {
            for seed in 1..=6 {
                placed(scenario, n, seed)
                    .unwrap_or_else(|e| panic!("{scenario:?} {n} seed {seed}: {e}"));
            }
        }
    }
}

#[test]
fn small_mixture_samples_place_on_every_seed() {
    for scenario in [Scenario::MixDense, Scenario::MixLoose] {
        // The smallest mixture cell that holds three neighbour cut-offs across.
        for n in [150, 300] {
            for seed in 1..=3 {
                placed(scenario, n, seed)
                    .unwrap_or_else(|e| panic!("{scenario:?} {n} seed {seed}: {e}"));
            }
        }
    }
}

#[test]
fn a_fraction_the_lattice_cannot_hold_is_refused_naming_the_remedy() {
    // 30 spheres at the largest fraction the definition accepts: fewer lattice sites than
    // particles (from 35 spheres on every admissible fraction places, but a cell steps
    // from about 50: three neighbour cut-offs across).
    let mut def = SampleDef::scaled(Scenario::SpheresDense, 30);
    def.initial_solid_fraction = 0.35;
    let mut c = cell(&def.cell_def(), def.capacity());
    let e = def.populate(&mut c).unwrap_err();
    assert!(matches!(e, Error::InvalidState(_)), "{e}");
    assert!(
        e.to_string().contains("lower the initial solid fraction"),
        "{e}"
    );
    assert!(c.is_empty());
}
