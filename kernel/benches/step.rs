//! One step of a loaded shear cell (spheres, and the polyhedra mixture), and the
//! measurement of a cell. `cargo bench -p shearcell-kernel --features alloc --bench step`.

use criterion::{Criterion, criterion_group, criterion_main};
use shearcell_kernel::{Buffers, Heap, ProtocolRun, SampleDef, Scenario, ShearCell, Stage};
use std::hint::black_box;

/// A sample compressed under load with friction on and shear started.
fn loaded(scenario: Scenario, n: usize) -> ShearCell<Heap> {
    let def = SampleDef::scaled(scenario, n);
    let mut cell = ShearCell::new(&def.cell_def(), Buffers::allocate(&def.capacity())).unwrap();
    def.populate(&mut cell).unwrap();
    let protocol = def.quick_protocol();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    while cell.time() < 0.37 || run.stage() != Stage::Shear {
        run.step(&mut cell).unwrap();
    }
    cell
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    let mut spheres = loaded(Scenario::SpheresDense, 2000);
    group.bench_function("spheres_2000", |b| b.iter(|| spheres.step().unwrap()));
    let region = spheres.central_region(0.8).unwrap();
    group.bench_function("measure_spheres_2000", |b| {
        b.iter(|| black_box(spheres.measure(&region).unwrap()))
    });
    let mut mix = loaded(Scenario::MixDense, 600);
    group.bench_function("mix_600", |b| b.iter(|| mix.step().unwrap()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
