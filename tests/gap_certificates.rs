//! The force loop skips a polyhedron pair while its gap certificate lasts (the running motion
//! sums of its particles below the proven gap). Each skip must be exact: at every step, the
//! gap still proven for every certified pair is below the pair's true surface gap, computed
//! cold (GJK from scratch for two polyhedra, a brute-force point–polytope distance for a
//! sphere).

use shearcell_kernel::contact::Pose;
use shearcell_kernel::contact::polyhedron::core_distance;
use shearcell_kernel::particle::SPHERE;
use shearcell_kernel::{
    DQuat, DVec3, Heap, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol,
};
use shearcell_tests::certificate_checks::point_core_distance;

/// The true gap (m) between the surfaces of particles `i` and the image of `j`.
fn true_gap(cell: &ShearCell<Heap>, i: usize, j: usize, image: f64) -> f64 {
    let (b, props, q) = (cell.bodies(), cell.props(), cell.orientations());
    let xj = b[j].position + DVec3::X * (image * cell.length_x());
    let pose = |x: DVec3, r: DQuat| Pose {
        position: x,
        rotation: r,
    };
    match (props[i].shape, props[j].shape) {
        (SPHERE, s) => {
            let pj = cell.shape(s).unwrap();
            point_core_distance(b[i].position, pj, &pose(xj, q[j])) - b[i].radius - pj.rounding()
        }
        (s, SPHERE) => {
            let pi = cell.shape(s).unwrap();
            point_core_distance(xj, pi, &pose(b[i].position, q[i])) - b[j].radius - pi.rounding()
        }
        (si, sj) => {
            let (pi, pj) = (cell.shape(si).unwrap(), cell.shape(sj).unwrap());
            let d = core_distance(pi, &pose(b[i].position, q[i]), pj, &pose(xj, q[j]))
                .expect("finite poses")
                .distance;
            d - pi.rounding() - pj.rounding()
        }
    }
}

fn loaded(scenario: Scenario, n: usize) -> (ShearCell<Heap>, ProtocolRun) {
    let def = SampleDef::scaled(scenario, n);
    let mut c = shearcell_tests::cell(&def.cell_def(), def.capacity());
    def.populate(&mut c).unwrap();
    let protocol = ShearProtocol {
        approach_velocity: 0.5,
        load_change_time: 0.05,
        friction_start_time: 0.05,
        shear_start_time: 0.06,
        shear_rate: 20.0,
        ..def.protocol()
    };
    let run = ProtocolRun::start(protocol, &mut c).unwrap();
    (c, run)
}

/// Steps `steps` times, checking every certificate after every step; returns (certificates
/// checked, smallest slack between the true gap and the gap still proven).
fn check_run(cell: &mut ShearCell<Heap>, run: &mut ProtocolRun, steps: usize) -> (usize, f64) {
    let mut checked = 0;
    let mut slack = f64::INFINITY;
    for step in 0..steps {
        run.step(cell).unwrap();
        let certs: Vec<_> = cell.gap_certificates().collect();
        for (i, j, image, left) in certs {
            let gap = true_gap(cell, i, j, image);
            // Rounding of the cold distance itself: far below any certificate's margin.
            assert!(
                gap >= left - 1e-15,
                "step {step}: pair ({i}, {j}) certified {left:e} m apart, truly {gap:e} m"
            );
            checked += 1;
            slack = slack.min(gap - left);
        }
    }
    (checked, slack)
}

#[test]
fn certificates_hold_through_compression_and_fast_shear() {
    let (mut cell, mut run) = loaded(Scenario::MixLoose, 240);
    // Shake: random velocities and spins far above the shear's, so certificates expire
    // quickly and pairs close and open.
    let mut seed = 12345u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for i in 0..cell.len() {
        let v = DVec3::new(uniform(), uniform(), uniform()) * 0.3;
        let w = DVec3::new(uniform(), uniform(), uniform()) * 200.0;
        cell.set_velocity(i, v, w).unwrap();
    }
    let (checked, slack) = check_run(&mut cell, &mut run, 400);
    assert!(
        checked > 10_000,
        "only {checked} certificates were in force"
    );
    assert!(slack >= -1e-15);
    // The pairs also meet: contacts form while the certificates hold.
    assert!(cell.diagnostics().pair_contacts > 0);
}

#[test]
fn certificates_survive_a_snapshot_and_stay_exact() {
    let (mut cell, mut run) = loaded(Scenario::MixDense, 150);
    let _ = check_run(&mut cell, &mut run, 200);
    let mut bytes = vec![0u8; cell.snapshot_size_with_protocol(Some(&run))];
    cell.write_snapshot_with_protocol(Some(&run), &mut bytes)
        .unwrap();
    // Another cell with the same shape table (a fresh sample of the same definition).
    let (mut fresh, _) = loaded(Scenario::MixDense, 150);
    let mut run2 = fresh.restore_snapshot(&bytes).unwrap().unwrap();
    assert_eq!(fresh.state_hash(), cell.state_hash());
    let (a, _) = check_run(&mut cell, &mut run, 100);
    let (b, _) = check_run(&mut fresh, &mut run2, 100);
    assert_eq!(a, b);
    assert_eq!(fresh.state_hash(), cell.state_hash());
}

#[test]
#[ignore]
fn report_certificate_share() {
    // The bench's quick protocol (`shearcell bench`): compression to 0.3 s, friction from
    // 0.3 s, shear at the paper's rate from 0.35 s.
    let def = SampleDef::scaled(Scenario::MixDense, 600);
    let mut cell = shearcell_tests::cell(&def.cell_def(), def.capacity());
    def.populate(&mut cell).unwrap();
    let protocol = def.quick_protocol();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    for t_report in [0.2, 0.29, 0.4] {
        while cell.time() < t_report {
            run.step(&mut cell).unwrap();
        }
        for _ in 0..3 {
            for _ in 0..200 {
                run.step(&mut cell).unwrap();
            }
            let ((pp, ppt), (sp, spt)) = cell.shape_pair_counts();
            let live = cell.gap_certificates().filter(|c| c.3 > 0.0).count();
            let total = cell.gap_certificates().count();
            eprintln!(
                "t {:.3} pp {pp} ({ppt} touching) sp {sp} ({spt}) certificates {total}, \
                 still proven {live}",
                cell.time()
            );
        }
    }
}

/// Writes seeds for the `gap_certificate` fuzz target: inputs of the seeded stream that
/// exercise a certificate (run with `--ignored` to refresh `fuzz/seeds/gap_certificate`).
#[test]
#[ignore]
fn write_gap_certificate_seeds() {
    let dir =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fuzz/seeds/gap_certificate");
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = shearcell_kernel::math::Rng::new(0x05ee_d9a9);
    let mut written = 0;
    while written < 48 {
        let len = rng.below(160) + 40;
        let data: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        if shearcell_tests::certificate_checks::check_gap_certificate(&data) {
            std::fs::write(dir.join(format!("seed-{written:02}")), &data).unwrap();
            written += 1;
        }
    }
}
