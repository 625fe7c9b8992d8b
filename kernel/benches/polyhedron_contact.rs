//! Microbenchmarks of the rounded-polyhedron contact geometry (the paper's particles).
//! `cargo bench -p shearcell-kernel --bench polyhedron_contact`

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DQuat, DVec3};
use shearcell_kernel::contact::polyhedron::{
    PairCache, polyhedron_plane, polyhedron_polyhedron, sphere_polyhedron,
};
use shearcell_kernel::contact::sphere::sphere_sphere;
use shearcell_kernel::contact::{Manifold, ManifoldMode, Plane, Pose};
use shearcell_kernel::math::Rng;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use std::hint::black_box;

/// Poses of B around A along a slow trajectory at a fixed centre distance `dist`.
fn trajectory(rng: &mut Rng, dist: f64, n: usize) -> Vec<(Pose, Pose)> {
    let axis_a = rng.unit_vector();
    let axis_b = rng.unit_vector();
    let qa0 = rng.rotation();
    let qb0 = rng.rotation();
    let dir0 = rng.unit_vector();
    (0..n)
        .map(|i| {
            let t = i as f64 * 1e-3;
            let qa = DQuat::from_axis_angle(axis_a, t) * qa0;
            let qb = DQuat::from_axis_angle(axis_b, -t) * qb0;
            let dir = (DQuat::from_axis_angle(axis_a.cross(dir0).normalize(), 0.5 * t) * dir0)
                .normalize();
            (
                Pose {
                    position: DVec3::ZERO,
                    rotation: qa,
                },
                Pose {
                    position: dir * dist,
                    rotation: qb,
                },
            )
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let tet = ConvexPolyhedron::paper_tetrahedron();
    let oct = ConvexPolyhedron::paper_octahedron();
    let reach = tet.rounding() + oct.rounding();
    let mut rng = Rng::new(2013);

    // Non-touching: bounding spheres overlap but the rounded cores are apart.
    let mut apart = Vec::new();
    while apart.len() < 256 {
        let traj = trajectory(
            &mut rng,
            0.8 * (tet.bounding_radius() + oct.bounding_radius()),
            64,
        );
        for (pa, pb) in traj {
            let d = shearcell_kernel::contact::polyhedron::core_distance(&tet, &pa, &oct, &pb)
                .unwrap()
                .distance;
            if d > reach * 1.2 {
                apart.push((pa, pb));
            }
        }
    }
    // Touching: DEM-like overlaps (pair overlap below 5 % of r_A + r_B, i.e. about 1 % of the
    // particle size), and deep ones (10–100 % of r_A + r_B) for comparison.
    let collect = |rng: &mut Rng, lo: f64, hi: f64| {
        let mut v = Vec::new();
        while v.len() < 256 {
            let dist = rng.range(0.6, 0.95) * (tet.bounding_radius() + oct.bounding_radius());
            for (pa, pb) in trajectory(rng, dist, 32) {
                let d = shearcell_kernel::contact::polyhedron::core_distance(&tet, &pa, &oct, &pb)
                    .unwrap()
                    .distance;
                if d > lo * reach && d < hi * reach {
                    v.push((pa, pb));
                }
            }
        }
        v.truncate(256);
        v
    };
    let touching = collect(&mut rng, 0.95, 1.0);
    let deep = collect(&mut rng, 0.0, 0.9);
    let mut g = c.benchmark_group("polyhedron");
    // Each iteration runs the whole trajectory with one persistent cache per pair, as a DEM step
    // loop would; the reported time is per call.
    g.bench_function("reject_warm_tetra_octa", |bch| {
        let mut cache = PairCache::default();
        let mut m = Manifold::new();
        let mut i = 0;
        bch.iter(|| {
            let (pa, pb) = &apart[i & 255];
            i += 1;
            polyhedron_polyhedron(
                &tet,
                pa,
                &oct,
                pb,
                ManifoldMode::MultiPoint,
                &mut cache,
                &mut m,
            );
            black_box(m.len())
        })
    });
    for (name, set) in [("touching", &touching), ("deep", &deep)] {
        for mode in [ManifoldMode::MultiPoint, ManifoldMode::SinglePoint] {
            g.bench_function(format!("{name}_tetra_octa_{mode:?}"), |bch| {
                let mut caches = vec![PairCache::default(); 8];
                let mut m = Manifold::new();
                let mut i = 0;
                bch.iter(|| {
                    let (pa, pb) = &set[i & 255];
                    let cache = &mut caches[(i >> 5) & 7];
                    i += 1;
                    polyhedron_polyhedron(&tet, pa, &oct, pb, mode, cache, &mut m);
                    black_box(m.len())
                })
            });
        }
    }
    // Face on face: a tetrahedron resting on an octahedron face, sliding slowly.
    let qo = DQuat::from_rotation_arc(oct.face_normal(0), DVec3::Z);
    let qt = DQuat::from_rotation_arc(tet.face_normal(0), -DVec3::Z);
    let h = oct.face_offset(0) + tet.face_offset(0) + reach - 1e-5;
    let faces: Vec<(Pose, Pose)> = (0..256)
        .map(|i| {
            let t = i as f64 / 256.0;
            (
                Pose {
                    position: DVec3::new(4e-4 * t, 2e-4 * t, h),
                    rotation: DQuat::from_rotation_z(0.3 * t) * qt,
                },
                Pose {
                    position: DVec3::ZERO,
                    rotation: qo,
                },
            )
        })
        .collect();
    g.bench_function("face_face_tetra_octa_MultiPoint", |bch| {
        let mut cache = PairCache::default();
        let mut m = Manifold::new();
        let mut i = 0;
        bch.iter(|| {
            let (pa, pb) = &faces[i & 255];
            i += 1;
            polyhedron_polyhedron(
                &tet,
                pa,
                &oct,
                pb,
                ManifoldMode::MultiPoint,
                &mut cache,
                &mut m,
            );
            black_box(m.len())
        })
    });
    // Sphere of the same volume touching a polyhedron.
    let rs = tet.equivalent_sphere_diameter() / 2.0;
    let spheres: Vec<(DVec3, Pose)> = (0..256)
        .filter_map(|_| {
            let pose = Pose {
                position: DVec3::ZERO,
                rotation: rng.rotation(),
            };
            let c = rng.unit_vector() * rng.range(0.5, 1.0) * (rs + oct.bounding_radius());
            sphere_polyhedron(c, rs, &oct, &pose).map(|_| (c, pose))
        })
        .collect();
    g.bench_function("sphere_octa_touching", |bch| {
        let mut i = 0;
        bch.iter(|| {
            let (c, pose) = &spheres[i % spheres.len()];
            i += 1;
            black_box(sphere_polyhedron(*c, rs, &oct, pose))
        })
    });
    let floor = Plane {
        normal: DVec3::Z,
        offset: 0.0,
    };
    let resting: Vec<Pose> = (0..256)
        .map(|i| Pose {
            position: DVec3::new(0.0, 0.0, tet.face_offset(0) + tet.rounding() - 1e-5),
            rotation: DQuat::from_rotation_x(1e-3 * (i as f64 / 256.0))
                * DQuat::from_rotation_z(i as f64 * 0.01)
                * qt,
        })
        .collect();
    for mode in [ManifoldMode::MultiPoint, ManifoldMode::SinglePoint] {
        g.bench_function(format!("tetra_plane_resting_{mode:?}"), |bch| {
            let mut m = Manifold::new();
            let mut i = 0;
            bch.iter(|| {
                polyhedron_plane(&tet, &resting[i & 255], &floor, mode, &mut m);
                i += 1;
                black_box(m.len())
            })
        });
    }
    let random: Vec<Pose> = (0..256)
        .map(|_| Pose {
            position: DVec3::new(0.0, 0.0, 0.0038),
            rotation: rng.rotation(),
        })
        .collect();
    g.bench_function("tetra_plane_random_MultiPoint", |bch| {
        let mut m = Manifold::new();
        let mut i = 0;
        bch.iter(|| {
            polyhedron_plane(
                &tet,
                &random[i & 255],
                &floor,
                ManifoldMode::MultiPoint,
                &mut m,
            );
            i += 1;
            black_box(m.len())
        })
    });
    // Baseline: a touching sphere pair.
    g.bench_function("sphere_sphere_touching", |bch| {
        let mut i = 0;
        bch.iter(|| {
            let (c, _) = &spheres[i % spheres.len()];
            i += 1;
            black_box(sphere_sphere(*c, rs, DVec3::ZERO, rs))
        })
    });
    g.finish();
}

criterion_group!(name = group; config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2)); targets = benches);
criterion_main!(group);
