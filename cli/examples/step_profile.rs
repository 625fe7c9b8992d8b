//! A loaded sample saved to a file once, then stepped from it: the stepping alone, for a
//! profiler (callgrind's instruction counts do not depend on the machine's load).
//!
//! `cargo run --release -p shearcell-cli --example step_profile -- save mix-dense 2000 1 F`
//! prepares the bench's sample (`sample::loaded`: a quick protocol into shear) and writes its
//! snapshot to `F`; `… -- step mix-dense 2000 F STEPS` restores it and takes `STEPS` serial
//! steps, then prints the state hash (`… STEPS single`: with the single-point manifold). Instructions per particle-step are the difference of
//! two step counts divided by their difference and the particle count.
//!
//! `… -- stability mix-dense 2000 F 0` restores the sample and prints how far its time step
//! is from the stability limit of its contact network as it is
//! ([`shearcell_cli::stability`]).

use shearcell_kernel::contact::ManifoldMode;
use shearcell_kernel::{Heap, SampleDef, Scenario, ShearCell};

fn scenario(name: &str) -> Result<Scenario, String> {
    Scenario::from_name(name).ok_or_else(|| format!("unknown scenario {name}"))
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: step_profile save SCENARIO N SEED FILE | step SCENARIO N FILE STEPS [single] \
                 | stability SCENARIO N FILE 0";
    if args.len() < 6 {
        return Err(usage.into());
    }
    let sc = scenario(&args[2])?;
    let n: usize = args[3].parse().map_err(|_| usage)?;
    match args[1].as_str() {
        "save" => {
            let seed: u64 = args[4].parse().map_err(|_| usage)?;
            let cell = shearcell_cli::sample::loaded(sc, n, seed)?;
            let mut bytes = vec![0u8; cell.snapshot_size()];
            cell.write_snapshot(&mut bytes).map_err(|e| e.to_string())?;
            std::fs::write(&args[5], &bytes).map_err(|e| e.to_string())?;
            println!("{} particles, hash {:016x}", cell.len(), cell.state_hash());
        }
        "step" => {
            let steps: usize = args[5].parse().map_err(|_| usage)?;
            let mut cell = restored(sc, n, &args[4])?;
            if args.get(6).map(String::as_str) == Some("single") {
                cell.set_manifold_mode(ManifoldMode::SinglePoint);
            }
            for _ in 0..steps {
                cell.step().map_err(|e| e.to_string())?;
            }
            println!("{} steps, hash {:016x}", steps, cell.state_hash());
        }
        "stability" => stability(&restored(sc, n, &args[4])?),
        _ => return Err(usage.into()),
    }
    Ok(())
}

/// The sample of `scenario` with `n` particles, restored from the snapshot in `path`.
fn restored(scenario: Scenario, n: usize, path: &str) -> Result<ShearCell<Heap>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let def = SampleDef::scaled(scenario, n);
    let buffers = shearcell_cli::memory::buffers_for(&def.capacity(), "sample")?;
    let mut cell = ShearCell::new(&def.cell_def(), buffers).map_err(|e| e.to_string())?;
    // The sample's shapes first (the snapshot checks the shape table), then its state.
    def.populate(&mut cell).map_err(|e| e.to_string())?;
    cell.restore_snapshot(&bytes).map_err(|e| e.to_string())?;
    Ok(cell)
}

/// See the module documentation (`stability`).
fn stability(cell: &ShearCell<Heap>) {
    let s = shearcell_cli::stability::network_stability(cell, 2000);
    let dt = cell.time_step();
    println!(
        "{} contact points; dt {dt:.4e} s = {:.4} of the default contact time {:.4e} s",
        s.contact_points,
        dt / cell.contact_time(),
        cell.contact_time()
    );
    println!(
        "highest frequency of the contact network {:.4e} rad/s: stability limit 2/ω = \
         {:.4e} s, dt ω/2 = {:.4}",
        s.omega_max,
        2.0 / s.omega_max,
        s.limit_fraction
    );
    println!(
        "shortest per-contact oscillation π √(m_eff/k) with the actual lever arms: {:.4e} s \
         (dt = {:.4} of it)",
        s.shortest_contact_time,
        dt / s.shortest_contact_time
    );
}
