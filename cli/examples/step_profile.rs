//! A loaded sample saved to a file once, then stepped from it: the stepping alone, for a
//! profiler (callgrind's instruction counts do not depend on the machine's load).
//!
//! `cargo run --release -p shearcell-cli --example step_profile -- save mix-dense 2000 1 F`
//! prepares the bench's sample (`sample::loaded`: a quick protocol into shear) and writes its
//! snapshot to `F`; `… -- step mix-dense 2000 F STEPS` restores it and takes `STEPS` serial
//! steps, then prints the state hash. Instructions per particle-step are the difference of
//! two step counts divided by their difference and the particle count.
//!
//! `… -- stability mix-dense 2000 F 0` restores the sample and prints how far its time step
//! is from the stability limit of its contact network as it is: the highest angular frequency
//! of the linearised, undamped assembly (every contact point a normal spring `k_n w` and two
//! tangential springs `k_t w` on the six degrees of freedom of each body, `w` the point's
//! share of its pair's overlap), by power iteration on `M^-1/2 K M^-1/2`; velocity Verlet is
//! stable for `dt ω_max / 2 < 1`. Also the shortest per-contact oscillation time with the
//! actual lever arms (`π √(m_eff / k)`, `1/m_eff = Σ 1/m + |r × d|² / I`).

use glam::DVec3;
use shearcell_kernel::{Contact, ContactPartner, Heap, SampleDef, Scenario, ShearCell};
use std::collections::HashMap;

fn scenario(name: &str) -> Result<Scenario, String> {
    Scenario::from_name(name).ok_or_else(|| format!("unknown scenario {name}"))
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: step_profile save SCENARIO N SEED FILE | step SCENARIO N FILE STEPS \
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
            let bytes = std::fs::read(&args[4]).map_err(|e| e.to_string())?;
            let def = SampleDef::scaled(sc, n);
            let buffers = shearcell_cli::memory::buffers_for(&def.capacity(), "sample")?;
            let mut cell = ShearCell::new(&def.cell_def(), buffers).map_err(|e| e.to_string())?;
            // The sample's shapes first (the snapshot checks the shape table), then its state.
            def.populate(&mut cell).map_err(|e| e.to_string())?;
            cell.restore_snapshot(&bytes).map_err(|e| e.to_string())?;
            for _ in 0..steps {
                cell.step().map_err(|e| e.to_string())?;
            }
            println!("{} steps, hash {:016x}", steps, cell.state_hash());
        }
        "stability" => {
            let bytes = std::fs::read(&args[4]).map_err(|e| e.to_string())?;
            let def = SampleDef::scaled(sc, n);
            let buffers = shearcell_cli::memory::buffers_for(&def.capacity(), "sample")?;
            let mut cell = ShearCell::new(&def.cell_def(), buffers).map_err(|e| e.to_string())?;
            def.populate(&mut cell).map_err(|e| e.to_string())?;
            cell.restore_snapshot(&bytes).map_err(|e| e.to_string())?;
            stability(&cell);
        }
        _ => return Err(usage.into()),
    }
    Ok(())
}

/// One spring of the linearised assembly: stiffness (N/m) and its mass-scaled Jacobian rows
/// on body `a` and, for a particle pair, body `b`.
struct Spring {
    k: f64,
    a: (usize, [f64; 6]),
    b: Option<(usize, [f64; 6])>,
}

/// See the module documentation (`stability`).
fn stability(cell: &ShearCell<Heap>) {
    let law = *cell.law();
    let (kn, kt) = (law.normal_stiffness, law.tangential_stiffness());
    let (bodies, props, lx) = (cell.bodies(), cell.props(), cell.length_x());
    let mut contacts: Vec<Contact> = Vec::new();
    cell.for_each_contact(|c| contacts.push(*c));
    let key = |c: &Contact| (c.particle, format!("{:?}", c.partner));
    let mut totals: HashMap<(usize, String), f64> = HashMap::new();
    for c in &contacts {
        *totals.entry(key(c)).or_insert(0.0) += c.overlap.max(0.0);
    }
    // Lever arm from body i's centre to p (nearest periodic image).
    let arm = |i: usize, p: DVec3| {
        let mut r = p - bodies[i].position;
        r.x -= lx * (r.x / lx).round();
        r
    };
    let jacobian = |i: usize, d: DVec3, p: DVec3, sign: f64| {
        let rot = arm(i, p).cross(d);
        let sm = sign / props[i].mass.sqrt();
        let si = sign / props[i].inertia.min_element().sqrt();
        [
            d.x * sm,
            d.y * sm,
            d.z * sm,
            rot.x * si,
            rot.y * si,
            rot.z * si,
        ]
    };
    let inv_mass = |i: usize, d: DVec3, p: DVec3| {
        props[i].inv_mass + arm(i, p).cross(d).length_squared() / props[i].inertia.min_element()
    };
    let mut springs = Vec::new();
    let mut shortest = f64::INFINITY;
    for c in &contacts {
        let total = totals[&key(c)];
        let w = if total > 0.0 {
            c.overlap.max(0.0) / total
        } else {
            0.0
        };
        let t1 = c.normal.any_orthonormal_vector();
        let t2 = c.normal.cross(t1);
        for (d, k) in [(c.normal, kn), (t1, kt), (t2, kt)] {
            let partner = match c.partner {
                ContactPartner::Particle(j) => Some(j),
                ContactPartner::Wall(_) => None,
            };
            let im =
                inv_mass(c.particle, d, c.point) + partner.map_or(0.0, |j| inv_mass(j, d, c.point));
            shortest = shortest.min(std::f64::consts::PI * (1.0 / (im * k)).sqrt());
            springs.push(Spring {
                k: k * w,
                a: (c.particle, jacobian(c.particle, d, c.point, 1.0)),
                b: partner.map(|j| (j, jacobian(j, d, c.point, -1.0))),
            });
        }
    }
    let dofs = 6 * bodies.len();
    let mut y: Vec<f64> = (0..dofs)
        .map(|k| ((k * 7919) % 1013) as f64 / 1013.0 - 0.5)
        .collect();
    let mut lambda = 0.0;
    for _ in 0..2000 {
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        y.iter_mut().for_each(|v| *v /= norm);
        let mut z = vec![0.0f64; dofs];
        for s in &springs {
            let dot = |(i, j): &(usize, [f64; 6])| (0..6).map(|q| j[q] * y[6 * i + q]).sum::<f64>();
            let stretch = dot(&s.a) + s.b.as_ref().map_or(0.0, dot);
            for (i, j) in std::iter::once(&s.a).chain(s.b.as_ref()) {
                for q in 0..6 {
                    z[6 * i + q] += s.k * stretch * j[q];
                }
            }
        }
        lambda = z.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>();
        y = z;
    }
    let omega = lambda.sqrt();
    let dt = cell.time_step();
    println!(
        "{} contact points; dt {dt:.4e} s = {:.4} of the default contact time {:.4e} s",
        contacts.len(),
        dt / cell.contact_time(),
        cell.contact_time()
    );
    println!(
        "highest frequency of the contact network {omega:.4e} rad/s: stability limit 2/ω = \
         {:.4e} s, dt ω/2 = {:.4}",
        2.0 / omega,
        dt * omega / 2.0
    );
    println!(
        "shortest per-contact oscillation π √(m_eff/k) with the actual lever arms: {shortest:.4e} s \
         (dt = {:.4} of it)",
        dt / shortest
    );
}
