use shearcell_kernel::contacts::ContactPartner;
use shearcell_kernel::{SampleDef, Scenario, ShearCell};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bytes = std::fs::read(&args[1]).unwrap();
    let def = SampleDef::scaled(Scenario::MixDense, 5000);
    let buffers = shearcell_cli::memory::buffers_for(&def.capacity(), "sample").unwrap();
    let mut cell = ShearCell::new(&def.cell_def(), buffers).unwrap();
    def.populate(&mut cell).unwrap();
    let mut run = cell.restore_snapshot(&bytes).unwrap().unwrap();
    println!(
        "restored t {} hash {:016x} dt {:e}",
        cell.time(),
        cell.state_hash(),
        cell.time_step()
    );
    let mut prev: Option<(f64, usize, f64, f64)> = None;
    let mut hist: Vec<(f64, usize, f64, f64)> = Vec::new();
    loop {
        // fastest particle now
        let b = cell.bodies();
        let (mut vi, mut vm) = (0, 0.0f64);
        for (i, x) in b.iter().enumerate() {
            let s = x.velocity.length() + x.angular_velocity.length() * x.radius;
            if s > vm {
                vm = s;
                vi = i;
            }
        }
        let ov = cell.diagnostics().max_overlap_ratio;
        hist.push((cell.time(), vi, vm, ov));
        if hist.len() > 40 {
            hist.remove(0);
        }
        match run.step(&mut cell) {
            Ok(_) => {}
            Err(e) => {
                println!("failed at t {}: {e}", cell.time());
                for h in &hist {
                    println!(
                        "  t {:.7} fastest {} speed {:.4e} maxov {:.4e}",
                        h.0, h.1, h.2, h.3
                    );
                }
                let i = vi;
                let bi = &cell.bodies()[i];
                println!(
                    "particle {i} shape {} pos {} v {} w {} r {}",
                    cell.props()[i].shape,
                    bi.position,
                    bi.velocity,
                    bi.angular_velocity,
                    bi.radius
                );
                cell.for_each_contact(|c| {
                    let other = match c.partner {
                        ContactPartner::Particle(j) => j as i64,
                        ContactPartner::Wall(_) => -1,
                    };
                    if c.particle == i || other == i as i64 {
                        println!(
                            "  contact {} - {:?}: overlap {:.4e} fn {:.4e} ft {:.4e} n {}",
                            c.particle,
                            c.partner,
                            c.overlap,
                            c.normal_force,
                            c.tangential_force.length(),
                            c.normal
                        );
                    }
                });
                std::fs::write("/tmp/fail_state.snap", {
                    let mut v = vec![0u8; cell.snapshot_size()];
                    cell.write_snapshot(&mut v).unwrap();
                    v
                })
                .unwrap();
                break;
            }
        }
        let _ = prev;
        prev = None;
        if cell.time() > 5.9 {
            println!("no failure up to 5.9");
            break;
        }
        if cell.time() > 5.82315 {
            for &i in &[4854usize, 4997] {
                let bi = &cell.bodies()[i];
                println!(
                    "t {:.8} p {i} shape {} v {:.4e} |w| {:.4e} pos {}",
                    cell.time(),
                    cell.props()[i].shape,
                    bi.velocity.length(),
                    bi.angular_velocity.length(),
                    bi.position
                );
                cell.for_each_contact(|c| {
                    let other = match c.partner { ContactPartner::Particle(j) => j as i64, ContactPartner::Wall(_) => -1 };
                    if c.particle == i || other == i as i64 {
                        println!("    {} - {:?}: ov {:.4e} fn {:.4e} ft {:.4e} n [{:.4},{:.4},{:.4}] pt [{:.6},{:.6},{:.6}]", c.particle, c.partner, c.overlap, c.normal_force, c.tangential_force.length(), c.normal.x, c.normal.y, c.normal.z, c.point.x, c.point.y, c.point.z);
                    }
                });
            }
        }
    }
}
