//! The simplified 2D Eulerian continuum model of the paper's Section 3.
//!
//! A fixed grid of square sub-cells, `columns × rows`, periodic in `x`, with all stresses and
//! the solid volume fraction `η` at cell centres and both velocity components on the
//! horizontal faces (the direction in which the pseudo-1D state varies). Mass and momentum
//! balances (eq. 4) for one solid phase with bulk stresses; the end-of-step velocities are
//! solved implicitly, iterating velocities → strain rate → stress → momentum to convergence
//! (a column Newton step with the consistent tangent); non-linear plane-strain elasticity
//! (eqs. 7–8), the extra strain increment of eq. 6, Mohr–Coulomb (eq. 9) and a viscous
//! damping stress. Shear is imposed by driving the boundary rows in `x`; the external load by
//! letting mass flow through the open top face. The scheme, equation by equation, is in
//! `docs/continuum.md`.
//!
//! Storage is one flat `f64` buffer of [`buffer_len`]`(columns, rows)` values owned by the
//! cell through any `S: AsRef<[f64]> + AsMut<[f64]>`:
//! - caller memory: `ContinuumCell<&mut [f64]>` (sizes chosen at run time, no allocation —
//!   what a C host or an embedded user passes in);
//! - a fixed array: `ContinuumCell<[f64; buffer_len(4, 11)]>` ([`ContinuumCellArray`]);
//! - the heap, allocated once: `ContinuumCell::new_heap` (feature `alloc`).
//!
//! Stepping never allocates.
//!
//! ```
//! use shearcell_kernel::continuum::{buffer_len, ContinuumCell, ContinuumParams};
//! let params = ContinuumParams::paper_dense();
//! let mut buf = [0.0; buffer_len(4, 11)];
//! let mut cell = ContinuumCell::new(params, &mut buf[..]).unwrap();
//! while cell.time() < 4.0 - 1e-9 {
//!     cell.step(0.01).unwrap();
//! }
//! let m = cell.measure();
//! assert!(m.sigma_xz > 0.0);
//! ```

mod grid;
mod measure;
mod params;
pub mod plasticity;
mod step;

pub use grid::{buffer_len, state_len};
pub use measure::{ContinuumMeasurement, RowProfile};
pub use params::{ContinuumParams, PaperCase};
pub use step::StepReport;

use crate::error::{Error, Result, non_negative, positive};
use crate::math::major_principal_angle_deg;
use grid::Layout;
use step::{Ctx, Failure};

/// A continuum cell whose storage is a fixed-size array of `N` values
/// (`N = buffer_len(columns, rows)`).
pub type ContinuumCellArray<const N: usize> = ContinuumCell<[f64; N]>;

/// Steps taken with backward Euler (θ = 1) after a jump in the boundary conditions (shear
/// start, load change), before returning to `ContinuumParams::theta`: damps the grid-scale
/// modes the jump excites, which the trapezoidal rule (θ = ½) would leave ringing.
const STARTUP_STEPS: u8 = 2;

/// The continuum model's state and its storage.
#[derive(Clone, Debug)]
pub struct ContinuumCell<S> {
    params: ContinuumParams,
    layout: Layout,
    storage: S,
    time: f64,
    /// Kahan compensation of `time` (steps of any size add up without drift).
    time_comp: f64,
    steps: u64,
    /// Speed currently applied to the driven rows.
    driven_speed: f64,
    /// Remaining backward-Euler start-up steps.
    startup: u8,
    sigma_ref: f64,
}

#[cfg(feature = "alloc")]
impl ContinuumCell<alloc::vec::Vec<f64>> {
    /// A cell on the heap: one allocation of `buffer_len(columns, rows)` values, now.
    ///
    /// # Errors
    /// As [`ContinuumCell::new`].
    pub fn new_heap(params: ContinuumParams) -> Result<Self> {
        params.validate()?;
        let n = buffer_len(params.columns, params.rows);
        if n == usize::MAX {
            return Err(Error::OutOfRange("rows"));
        }
        let mut v = alloc::vec::Vec::new();
        v.try_reserve_exact(n)
            .map_err(|_| Error::CapacityExceeded("continuum buffer"))?;
        v.resize(n, 0.0);
        ContinuumCell::new(params, v)
    }
}

impl<S: AsRef<[f64]> + AsMut<[f64]>> ContinuumCell<S> {
    /// A cell in the initial state of the paper: zero velocity and shear stress,
    /// `σzz = initial_sigma_zz`, `σxx = K0 σzz`, `η = η0`, strains estimated from the stresses
    /// with `E*(η0)`, at `t = 0`. `storage` must hold at least
    /// [`buffer_len`]`(columns, rows)` values (its contents are overwritten).
    ///
    /// # Errors
    /// A parameter error from [`ContinuumParams::validate`]; [`Error::BufferSize`] if
    /// `storage` is too short.
    pub fn new(params: ContinuumParams, mut storage: S) -> Result<Self> {
        params.validate()?;
        let needed = buffer_len(params.columns, params.rows);
        if needed == usize::MAX {
            return Err(Error::OutOfRange("rows"));
        }
        let given = storage.as_ref().len();
        if given < needed {
            return Err(Error::BufferSize {
                what: "continuum buffer",
                needed,
                given,
            });
        }
        let layout = Layout {
            nx: params.columns,
            nz: params.rows,
        };
        {
            let buf = &mut storage.as_mut()[..needed];
            buf.fill(0.0);
            let f = layout.split(buf);
            let s0 = [
                params.k0 * params.initial_sigma_zz,
                params.initial_sigma_zz,
                0.0,
            ];
            let e0 = plasticity::elastic_strain(
                plasticity::effective_modulus(&params, params.eta0),
                params.poisson_ratio,
                s0,
            );
            f.eta.fill(params.eta0);
            f.sxx.fill(s0[0]);
            f.szz.fill(s0[1]);
            f.sxz.fill(s0[2]);
            f.exx.fill(e0[0]);
            f.ezz.fill(e0[1]);
            f.exz.fill(e0[2]);
        }
        let sigma_ref = params
            .external_load
            .max(params.initial_sigma_zz)
            .max(params.k0 * params.initial_sigma_zz)
            .max(params.cohesion)
            .max(1e-6 * params.youngs_modulus);
        Ok(ContinuumCell {
            params,
            layout,
            storage,
            time: 0.0,
            time_comp: 0.0,
            steps: 0,
            driven_speed: 0.0,
            startup: 0,
            sigma_ref,
        })
    }

    /// The parameters (the external load as last set).
    pub fn params(&self) -> &ContinuumParams {
        &self.params
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Speed of the driven bottom rows now (top rows: the opposite), m/s.
    pub fn driven_speed(&self) -> f64 {
        self.driven_speed
    }

    /// The state values (solid fraction, stresses, strains, face velocities) as stored, for
    /// bitwise comparisons and snapshots. Excludes the scratch space.
    pub fn state(&self) -> &[f64] {
        &self.storage.as_ref()[..state_len(self.params.columns, self.params.rows)]
    }

    /// A 64-bit hash of the state ([`ContinuumCell::state`], then time, steps, driven speed
    /// and external load) with the kernel's [`Hasher`](crate::hash::Hasher): equal states
    /// give equal hashes, so runs can be compared bit for bit without copying the state.
    pub fn state_hash(&self) -> u64 {
        let mut h = crate::hash::Hasher::new();
        for v in self.state() {
            h.write_f64(*v);
        }
        h.write_f64(self.time);
        h.write_u64(self.steps);
        h.write_f64(self.driven_speed);
        h.write_f64(self.params.external_load);
        h.finish()
    }

    /// Give the storage back.
    pub fn into_storage(self) -> S {
        self.storage
    }

    /// The explicit (wave-speed) stability limit `h / c_p` with `c_p² = M*(η) / (ρs η)` the
    /// largest over the cells, s. For reference only: the implicit step does not need it.
    pub fn explicit_time_step_limit(&self) -> f64 {
        let st = self.layout.state(self.storage.as_ref());
        let p = &self.params;
        let nu = p.poisson_ratio;
        let mut c2 = 0.0f64;
        for &eta in st.eta {
            let (lambda, g) = plasticity::lame(plasticity::effective_modulus(p, eta), nu);
            c2 = c2.max((lambda + 2.0 * g) / (p.solid_density * eta));
        }
        p.cell_size / libm::sqrt(c2)
    }

    /// Change the external load on the top face, Pa (≥ 0). Takes effect from the next step
    /// (which, with the one after, is taken with backward Euler).
    ///
    /// # Errors
    /// [`Error::NotFinite`] / [`Error::OutOfRange`]`("external_load")`; nothing changes.
    pub fn set_external_load(&mut self, load: f64) -> Result<()> {
        non_negative(load, "external_load")?;
        if load != self.params.external_load {
            self.params.external_load = load;
            self.sigma_ref = self.sigma_ref.max(load);
            self.startup = STARTUP_STEPS;
        }
        Ok(())
    }

    /// Advance by `dt` seconds (any `dt > 0`: the step is implicit).
    ///
    /// The driven rows move during every step that starts at or after `shear_start` (within
    /// half a step): choose `dt` dividing `shear_start` for a clean start. The first such step
    /// and the next are taken with backward Euler (θ = 1), as after a load change.
    ///
    /// # Errors
    /// [`Error::NotFinite`]`("dt")` / [`Error::OutOfRange`]`("dt")` for a bad `dt`;
    /// [`Error::NumericalInstability`] if the iteration does not converge within
    /// `max_iterations`, a value goes non-finite or `η` leaves (0, 1). On any error the state
    /// is unchanged (only scratch space was written).
    pub fn step(&mut self, dt: f64) -> Result<StepReport> {
        positive(dt, "dt")?;
        let y = dt - self.time_comp;
        let t_new = self.time + y;
        if !t_new.is_finite() {
            return Err(Error::OutOfRange("dt"));
        }
        let comp_new = (t_new - self.time) - y;
        let p = self.params;
        // The boundary rows move during every step that starts at or after `shear_start`
        // (to within half a step, so that rounding of the time cannot shift the start).
        let vb = if self.time >= p.shear_start - 0.5 * dt {
            p.boundary_speed()
        } else {
            0.0
        };
        let mut startup = self.startup;
        if vb != self.driven_speed {
            startup = STARTUP_STEPS;
        }
        let theta = if startup > 0 { 1.0 } else { p.theta };
        let ctx = Ctx {
            p: &p,
            l: self.layout,
            b: p.boundary_rows,
            h: p.cell_size,
            dt,
            theta,
            vb,
            flux: p.mass_flux,
            load: p.external_load,
            mu_d: p.damping_viscosity(),
            sigma_ref: self.sigma_ref,
        };
        let needed = buffer_len(p.columns, p.rows);
        let mut f = self.layout.split(&mut self.storage.as_mut()[..needed]);
        step::init_iterate(&ctx, &mut f, vb - self.driven_speed);
        let fail = |e: Failure| match e {
            Failure::NotFinite => Error::NumericalInstability("continuum state went non-finite"),
            Failure::Fraction => {
                Error::NumericalInstability("continuum solid fraction left (0, 1)")
            }
            Failure::NoUsableStep => {
                Error::NumericalInstability("continuum implicit iteration did not converge")
            }
        };
        let mut iterations = 0u32;
        let mut residual = step::evaluate(&ctx, &mut f).map_err(fail)?;
        loop {
            if residual.max <= p.tolerance {
                step::commit(&mut f);
                self.time = t_new;
                self.time_comp = comp_new;
                self.steps += 1;
                self.driven_speed = vb;
                self.startup = startup.saturating_sub(1);
                return Ok(StepReport {
                    iterations,
                    residual: residual.max,
                    theta,
                });
            }
            if iterations >= p.max_iterations {
                return Err(Error::NumericalInstability(
                    "continuum implicit iteration did not converge",
                ));
            }
            residual = step::newton_iteration(&ctx, &mut f, residual).map_err(fail)?;
            iterations += 1;
        }
    }

    /// Sample-region averages and totals at the current state.
    pub fn measure(&self) -> ContinuumMeasurement {
        let p = &self.params;
        let l = self.layout;
        let st = l.state(self.storage.as_ref());
        let h = p.cell_size;
        let b = p.boundary_rows;
        let mu_d = p.damping_viscosity();
        let mut sum = [0.0f64; 7];
        let mut n = 0usize;
        let mut mass = 0.0;
        let mut sample_mass = 0.0;
        for j in 0..l.nz {
            let sample = j >= b && j < l.nz - b;
            for i in 0..l.nx {
                let c = l.c(i, j);
                let m = p.solid_density * st.eta[c] * h * h;
                mass += m;
                if !sample {
                    continue;
                }
                sample_mass += m;
                let r = step::strain_rate(&l, h, st.ux, st.ux, st.uz, st.uz, 1.0, i, j);
                sum[0] += st.sxx[c];
                sum[1] += st.szz[c];
                sum[2] += st.sxz[c];
                sum[3] += r[0];
                sum[4] += r[1];
                sum[5] += r[2];
                sum[6] += st.eta[c];
                n += 1;
            }
        }
        let inv = 1.0 / n as f64;
        let s = [sum[0] * inv, sum[1] * inv, sum[2] * inv];
        let r = [sum[3] * inv, sum[4] * inv, sum[5] * inv];
        let v = step::viscous_stress(mu_d, r);
        let total = [s[0] + v[0], s[1] + v[1], s[2] + v[2]];
        let ratio = |a: f64| {
            if total[1] != 0.0 {
                Some(a / total[1])
            } else {
                None
            }
        };
        let shear_time = self.time - p.shear_start;
        ContinuumMeasurement {
            time: self.time,
            nominal_shear_strain: if self.driven_speed != 0.0 {
                p.shear_rate * shear_time.max(0.0)
            } else {
                0.0
            },
            sigma_xx: total[0],
            sigma_zz: total[1],
            sigma_xz: total[2],
            static_sigma_xx: s[0],
            static_sigma_zz: s[1],
            static_sigma_xz: s[2],
            strain_rate_xx: r[0],
            strain_rate_zz: r[1],
            strain_rate_xz: r[2],
            stress_ratio: ratio(total[2]),
            lateral_ratio: ratio(total[0]),
            principal_stress_angle_deg: major_principal_angle_deg(total[0], total[1], total[2]),
            principal_strain_rate_angle_deg: major_principal_angle_deg(r[0], r[1], r[2]),
            eta: sum[6] * inv,
            mass,
            sample_mass,
        }
    }

    /// Row profile of column `column` into `out[..rows]`, bottom row first.
    ///
    /// # Errors
    /// [`Error::NoSuchObject`]`("column")` for a column out of range; [`Error::BufferSize`]
    /// if `out` is shorter than `rows`.
    pub fn profile(&self, column: usize, out: &mut [RowProfile]) -> Result<()> {
        let l = self.layout;
        if column >= l.nx {
            return Err(Error::NoSuchObject("column"));
        }
        if out.len() < l.nz {
            return Err(Error::BufferSize {
                what: "row profile",
                needed: l.nz,
                given: out.len(),
            });
        }
        let st = l.state(self.storage.as_ref());
        let h = self.params.cell_size;
        for (j, row) in out.iter_mut().take(l.nz).enumerate() {
            let c = l.c(column, j);
            let (f0, f1) = (l.f(column, j), l.f(column, j + 1));
            *row = RowProfile {
                z: (j as f64 + 0.5) * h,
                eta: st.eta[c],
                u_x: 0.5 * (st.ux[f0] + st.ux[f1]),
                u_z: 0.5 * (st.uz[f0] + st.uz[f1]),
                sigma_xx: st.sxx[c],
                sigma_zz: st.szz[c],
                sigma_xz: st.sxz[c],
                strain_xx: st.exx[c],
                strain_zz: st.ezz[c],
                strain_xz: st.exz[c],
            };
        }
        Ok(())
    }

    /// Face velocities of column `column`: `u_x` and `u_z` on the `rows + 1` horizontal faces,
    /// bottom face first.
    ///
    /// # Errors
    /// [`Error::NoSuchObject`]`("column")`; [`Error::BufferSize`] if a buffer is shorter than
    /// `rows + 1`.
    pub fn face_velocities(&self, column: usize, u_x: &mut [f64], u_z: &mut [f64]) -> Result<()> {
        let l = self.layout;
        if column >= l.nx {
            return Err(Error::NoSuchObject("column"));
        }
        let needed = l.nz + 1;
        for (what, given) in [("face u_x", u_x.len()), ("face u_z", u_z.len())] {
            if given < needed {
                return Err(Error::BufferSize {
                    what,
                    needed,
                    given,
                });
            }
        }
        let st = l.state(self.storage.as_ref());
        for k in 0..needed {
            u_x[k] = st.ux[l.f(column, k)];
            u_z[k] = st.uz[l.f(column, k)];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
