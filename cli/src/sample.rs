//! The loaded sample the benchmarks time: a paper scenario scaled to a particle count,
//! compressed under load with friction on and shear started (a quick protocol).

use shearcell_kernel::{Heap, ProtocolRun, SampleDef, Scenario, ShearCell, Stage};

/// `particles` of `scenario` (seed `seed`) in a cell scaled from the paper's by the cube root
/// of the count ([`SampleDef::scaled`]), run through a short protocol into shear (simulated
/// time 0.4 s).
pub fn loaded(scenario: Scenario, particles: usize, seed: u64) -> Result<ShearCell<Heap>, String> {
    let mut def = SampleDef::scaled(scenario, particles);
    def.seed = seed;
    let buffers = crate::memory::buffers_for(&def.capacity(), &format!("{particles} particles"))?;
    let mut cell = ShearCell::new(&def.cell_def(), buffers).map_err(|e| e.to_string())?;
    def.populate(&mut cell).map_err(|e| e.to_string())?;
    let protocol = def.quick_protocol();
    let mut run = ProtocolRun::start(protocol, &mut cell).map_err(|e| e.to_string())?;
    while cell.time() < 0.4 || run.stage() != Stage::Shear {
        run.step(&mut cell).map_err(|e| e.to_string())?;
    }
    Ok(cell)
}
