//! Sphere pairs four at a time on AVX2 (x86-64), with the scalar loop's bits.
//!
//! Four consecutive entries of a block's pair list fill the four `f64` lanes. Their fields
//! and both particles' kinematics are read straight from the records as rows of four (or
//! two) `f64` and transposed into lane vectors (no copy of the particles is built; the
//! hardware gathers were tried and are slower on AMD Zen 3 for the same instruction count,
//! see `docs/performance.md`), the contact
//! is evaluated with the operations of [`super::sphere_pair`] in the same order (glam's `dot`
//! and `cross` as glam writes them, no fused multiply-add, the Coulomb cap as a blend), and
//! each lane's force and torques are transposed into rows that are added to the particles'
//! accumulators in lane order, which is the pair order of the scalar loop. Every particle
//! thus receives the same additions in the same sequence as on the scalar path, and the
//! state is bit for bit the same.
//!
//! Only steady contacts are finished in the lanes: a lane whose pair touches down this step,
//! has just opened, has a normal force at its floor, or holds a non-finite state is evaluated
//! by the scalar routine instead, in its place in the sequence; a lane whose pair is apart
//! and was apart is skipped, as the scalar routine would return at once.
//!
//! Used for scenes with friction and without a tangential dashpot, with or without rolling
//! resistance (the peer scene's law, [`crate::law::ContactLaw::PEER_SCENE`], and the paper's,
//! [`crate::law::ContactLaw::PAPER`]); a frictionless scene or one with a tangential dashpot
//! runs the scalar loop, whatever the cell's [`VectorUnits`].

use super::{LoopParams, LoopStats, WrenchSink};
#[cfg(all(target_arch = "x86_64", not(miri)))]
use super::{add_sphere_contact, sphere_pair};
use crate::neighbour::{RollingState, SpherePair};
use crate::particle::Body;
use crate::vector::VectorUnits;

/// Whether the lanes evaluate the sphere pairs of a scene with these units, particle
/// `friction` and loop parameters.
#[inline]
pub(crate) fn applicable(units: VectorUnits, friction: bool, p: &LoopParams) -> bool {
    units == VectorUnits::Avx2 && friction && p.gamma_t == 0.0 && p.kt > 0.0
}

/// The sphere pairs of one block through the lanes: what `sphere_pairs::<true, ROLLING>`
/// computes, bit for bit (`rolling` is read only with `ROLLING`). The caller has checked
/// [`applicable`].
pub(crate) fn sphere_pairs<const ROLLING: bool>(
    pairs: &mut [SpherePair],
    rolling: &mut [RollingState],
    bodies: &[Body],
    sink: &mut (impl WrenchSink + ?Sized),
    p: &LoopParams,
) -> LoopStats {
    // The cell accepts `VectorUnits::Avx2` only where it is available; checked again here
    // (a relaxed atomic load per block) so that this safe function is sound on its own.
    assert!(VectorUnits::Avx2.available(), "AVX2 is not available");
    #[cfg(all(target_arch = "x86_64", not(miri)))]
    {
        // SAFETY: AVX2 is available (asserted above).
        unsafe { avx2::sphere_pairs::<ROLLING>(pairs, rolling, bodies, sink, p) }
    }
    #[cfg(not(all(target_arch = "x86_64", not(miri))))]
    {
        let _ = (pairs, rolling, bodies, sink, p);
        unreachable!("AVX2 is never available here")
    }
}

#[cfg(all(target_arch = "x86_64", not(miri)))]
mod avx2 {
    use super::*;
    use core::arch::x86_64::*;
    use core::mem::{offset_of, size_of};

    // The row reads address fields as `f64` offsets from a record's start.
    const BODY_F64S: usize = 16;
    const _: () = {
        assert!(size_of::<Body>() == 8 * BODY_F64S);
        assert!(offset_of!(Body, position) == 0);
        assert!(offset_of!(Body, radius) == 8 * RADIUS);
        assert!(offset_of!(Body, velocity) == 8 * VELOCITY);
        assert!(offset_of!(Body, half_velocity) == 8 * HALF_VELOCITY);
        assert!(offset_of!(Body, half_angular_velocity) == 8 * HALF_ANGULAR);
        assert!(size_of::<SpherePair>() == 64);
        assert!(offset_of!(SpherePair, i) == 0);
        assert!(offset_of!(SpherePair, j) == 4);
        assert!(offset_of!(SpherePair, image) == 8 * IMAGE);
        assert!(offset_of!(SpherePair, damping) == 8 * DAMPING);
        assert!(offset_of!(SpherePair, effective_mass) == 8 * EFFECTIVE_MASS);
        assert!(offset_of!(SpherePair, tangential) == 8 * TANGENTIAL);
        // The history row [ξx, ξy, ξz, touching + padding] is stored as four f64.
        assert!(offset_of!(SpherePair, touching) == 8 * TANGENTIAL + 24);
        assert!(size_of::<crate::particle::Wrench>() == 48);
        assert!(offset_of!(Body, angular_velocity) == 8 * ANGULAR);
        assert!(VELOCITY + 3 == ANGULAR);
        assert!(size_of::<RollingState>() == 48);
        assert!(offset_of!(RollingState, torque) == 0);
        assert!(offset_of!(RollingState, stiffness) == 24);
        assert!(offset_of!(RollingState, dashpot) == 8 * ROLLING_DASHPOT);
        assert!(offset_of!(RollingState, radius) == 8 * ROLLING_DASHPOT + 8);
        // Rows read several fields at once: [v½, ω½x], [image, damping, m_eff, ξx].
        assert!(HALF_ANGULAR == HALF_VELOCITY + 3);
        assert!(DAMPING == IMAGE + 1 && EFFECTIVE_MASS == IMAGE + 2 && TANGENTIAL == IMAGE + 3);
    };
    const RADIUS: usize = 3;
    const ANGULAR: usize = 7;
    /// f64 offset of the dashpot (then the radius) in a [`RollingState`].
    const ROLLING_DASHPOT: usize = 4;
    const VELOCITY: usize = 4;
    const HALF_VELOCITY: usize = 10;
    const HALF_ANGULAR: usize = 13;
    const IMAGE: usize = 1;
    const DAMPING: usize = 2;
    const EFFECTIVE_MASS: usize = 3;
    const TANGENTIAL: usize = 4;

    /// Rows of four lane vectors: row `l` is `[a_l, b_l, c_l, d_l]`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn transpose(a: __m256d, b: __m256d, c: __m256d, d: __m256d) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(a, b);
        let t1 = _mm256_unpackhi_pd(a, b);
        let t2 = _mm256_unpacklo_pd(c, d);
        let t3 = _mm256_unpackhi_pd(c, d);
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }

    /// The four columns of four rows of four f64, row `l` read at `rows[l] + offset`.
    ///
    /// # Safety
    /// Each row's four f64 from `offset` on are readable and initialised.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn columns4(rows: [*const f64; 4], offset: usize) -> [__m256d; 4] {
        // SAFETY: by the caller.
        let r = rows.map(|p| unsafe { _mm256_loadu_pd(p.add(offset)) });
        transpose(r[0], r[1], r[2], r[3])
    }

    /// The two columns of four rows of two f64, row `l` read at `rows[l] + offset`.
    ///
    /// # Safety
    /// Each row's two f64 from `offset` on are readable and initialised.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn columns2(rows: [*const f64; 4], offset: usize) -> [__m256d; 2] {
        // SAFETY: by the caller.
        let r = rows.map(|p| unsafe { _mm_loadu_pd(p.add(offset)) });
        // [r0, r2] and [r1, r3] as halves, then the columns.
        let a = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(r[0]), r[2]);
        let b = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(r[1]), r[3]);
        [_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b)]
    }

    /// glam's `dot`: `(a.x b.x + a.y b.y) + a.z b.z`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn dot(a: [__m256d; 3], b: [__m256d; 3]) -> __m256d {
        _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
            _mm256_mul_pd(a[2], b[2]),
        )
    }

    /// glam's `cross`: `(a.y b.z − b.y a.z, a.z b.x − b.z a.x, a.x b.y − b.x a.y)`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn cross(a: [__m256d; 3], b: [__m256d; 3]) -> [__m256d; 3] {
        let m = _mm256_mul_pd;
        [
            _mm256_sub_pd(m(a[1], b[2]), m(b[1], a[2])),
            _mm256_sub_pd(m(a[2], b[0]), m(b[2], a[0])),
            _mm256_sub_pd(m(a[0], b[1]), m(b[0], a[1])),
        ]
    }

    /// `a − b`, component-wise.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sub3(a: [__m256d; 3], b: [__m256d; 3]) -> [__m256d; 3] {
        [0, 1, 2].map(|c| _mm256_sub_pd(a[c], b[c]))
    }

    /// `a × s`, component-wise.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn scale3(a: [__m256d; 3], s: __m256d) -> [__m256d; 3] {
        [0, 1, 2].map(|c| _mm256_mul_pd(a[c], s))
    }

    /// See [`super::sphere_pairs`].
    ///
    /// # Safety
    /// AVX2 is available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sphere_pairs<const ROLLING: bool>(
        pairs: &mut [SpherePair],
        rolling: &mut [RollingState],
        bodies: &[Body],
        sink: &mut (impl WrenchSink + ?Sized),
        p: &LoopParams,
    ) -> LoopStats {
        let mut stats = LoopStats::default();
        let mut dummy = RollingState::default();
        if ROLLING {
            assert_eq!(rolling.len(), pairs.len(), "one rolling state per pair");
        }
        let mu_r = _mm256_set1_pd(p.rolling_friction);
        let splat = _mm256_set1_pd;
        let zero = _mm256_setzero_pd();
        let (one, sign) = (splat(1.0), splat(-0.0));
        let (lx, kn, floor, dt) = (splat(p.lx), splat(p.kn), splat(p.force_floor), splat(p.dt));
        let (kt, neg_kt, gamma_t, mu) = (
            splat(p.kt),
            splat(-p.kt),
            splat(p.gamma_t),
            splat(p.friction),
        );
        // The last f64 of a history row: `touching = 1` and zero padding.
        let touching_row = _mm256_castsi256_pd(_mm256_set1_epi64x(1));
        let mut max_overlap = zero;
        let full = pairs.len() & !3;
        let mut k = 0;
        while k < full {
            let e: &[SpherePair; 4] = pairs[k..k + 4].try_into().expect("four entries");
            let ij: [usize; 8] = core::array::from_fn(|l| {
                let e = &e[l % 4];
                (if l < 4 { e.i } else { e.j }) as usize
            });
            // Each lane's records as rows of f64 (bounds-checked).
            let row = |b: &Body| core::ptr::from_ref(b).cast::<f64>();
            let ri4: [*const f64; 4] = core::array::from_fn(|l| row(&bodies[ij[l]]));
            let rj4: [*const f64; 4] = core::array::from_fn(|l| row(&bodies[ij[4 + l]]));
            let er4: [*const f64; 4] = e.each_ref().map(|e| core::ptr::from_ref(e).cast::<f64>());
            // SAFETY (all row reads): every offset reads whole f64 fields inside the record
            // (layouts asserted above), never its padding.
            let [xi, yi, zi, ri] = unsafe { columns4(ri4, 0) };
            let [xj, yj, zj, rj] = unsafe { columns4(rj4, 0) };
            let touch = _mm_setr_epi32(
                e[0].touching as i32,
                e[1].touching as i32,
                e[2].touching as i32,
                e[3].touching as i32,
            );
            let [image, damping, effective_mass, h_x] = unsafe { columns4(er4, IMAGE) };

            // The distance test of `sphere_pair`.
            let d = [
                _mm256_sub_pd(xi, _mm256_add_pd(xj, _mm256_mul_pd(image, lx))),
                _mm256_sub_pd(yi, yj),
                _mm256_sub_pd(zi, zj),
            ];
            let reach = _mm256_add_pd(ri, rj);
            let dist2 = dot(d, d);
            let reach2 = _mm256_mul_pd(reach, reach);
            let apart = _mm256_or_pd(
                _mm256_cmp_pd::<_CMP_GE_OQ>(dist2, reach2),
                _mm256_cmp_pd::<_CMP_EQ_OQ>(dist2, zero),
            );
            let inside = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_LT_OQ>(dist2, reach2),
                _mm256_cmp_pd::<_CMP_GT_OQ>(dist2, zero),
            );
            let not_touching = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_cmpeq_epi32(
                touch,
                _mm_setzero_si128(),
            )));
            let skip = _mm256_movemask_pd(_mm256_and_pd(apart, not_touching));
            if skip == 0b1111 {
                k += 4;
                continue;
            }

            // The normal force.
            let dist = _mm256_sqrt_pd(dist2);
            let inv = _mm256_div_pd(one, dist);
            let n = scale3(d, inv);
            let overlap = _mm256_sub_pd(reach, dist);
            let [vxi, vyi, vzi, axi] = unsafe { columns4(ri4, VELOCITY) };
            let [vxj, vyj, vzj, axj] = unsafe { columns4(rj4, VELOCITY) };
            let dv = [
                _mm256_sub_pd(vxi, vxj),
                _mm256_sub_pd(vyi, vyj),
                _mm256_sub_pd(vzi, vzj),
            ];
            let vn = dot(dv, n);
            let raw = _mm256_sub_pd(_mm256_mul_pd(kn, overlap), _mm256_mul_pd(damping, vn));
            // `max(floor)` is the identity above the floor; at it, below it or NaN the lane
            // is left to the scalar routine.
            let steady = _mm256_andnot_pd(
                not_touching,
                _mm256_and_pd(inside, _mm256_cmp_pd::<_CMP_GT_OQ>(raw, floor)),
            );
            let fn_mag = raw;

            // The tangential spring (`law::tangential_force` with no dashpot velocity).
            let dashpot = _mm256_mul_pd(effective_mass, gamma_t);
            let vt_dashpot = _mm256_mul_pd(zero, dashpot);
            // [v½x, v½y, v½z, ω½x] and [ω½y, ω½z] of each side.
            let [hxi, hyi, hzi, wxi] = unsafe { columns4(ri4, HALF_VELOCITY) };
            let [hxj, hyj, hzj, wxj] = unsafe { columns4(rj4, HALF_VELOCITY) };
            let [wyi, wzi] = unsafe { columns2(ri4, HALF_ANGULAR + 1) };
            let [wyj, wzj] = unsafe { columns2(rj4, HALF_ANGULAR + 1) };
            let dv_half = [
                _mm256_sub_pd(hxi, hxj),
                _mm256_sub_pd(hyi, hyj),
                _mm256_sub_pd(hzi, hzj),
            ];
            let arm = [(wxi, wxj), (wyi, wyj), (wzi, wzj)]
                .map(|(wi, wj)| _mm256_add_pd(_mm256_mul_pd(wi, ri), _mm256_mul_pd(wj, rj)));
            let slip = sub3(dv_half, cross(arm, n));
            let slip_t = sub3(slip, scale3(n, dot(slip, n)));
            let [h_y, h_z] = unsafe { columns2(er4, TANGENTIAL + 1) };
            let history = [h_x, h_y, h_z];
            let projected = sub3(history, scale3(n, dot(n, history)));
            let xi = [0, 1, 2].map(|c| _mm256_add_pd(projected[c], _mm256_mul_pd(slip_t[c], dt)));
            let spring = [0, 1, 2].map(|c| _mm256_sub_pd(_mm256_mul_pd(xi[c], neg_kt), vt_dashpot));
            let limit = _mm256_mul_pd(mu, _mm256_andnot_pd(sign, fn_mag));
            let f2 = dot(spring, spring);
            let sliding = _mm256_cmp_pd::<_CMP_GT_OQ>(f2, _mm256_mul_pd(limit, limit));
            let cap = _mm256_div_pd(limit, _mm256_sqrt_pd(f2));
            let mut ft = spring;
            let mut xi_new = xi;
            for c in 0..3 {
                let capped = _mm256_mul_pd(spring[c], cap);
                let reset =
                    _mm256_div_pd(_mm256_xor_pd(_mm256_add_pd(capped, vt_dashpot), sign), kt);
                ft[c] = _mm256_blendv_pd(spring[c], capped, sliding);
                xi_new[c] = _mm256_blendv_pd(xi[c], reset, sliding);
            }
            let force = [0, 1, 2].map(|c| _mm256_add_pd(_mm256_mul_pd(n[c], fn_mag), ft[c]));
            let nxf = cross(n, ft);
            let mut torque_i = scale3(nxf, _mm256_xor_pd(ri, sign));
            let mut torque_j = scale3(nxf, _mm256_xor_pd(rj, sign));

            // Rolling resistance (`law::rolling_torque`): the new spring torque rows.
            let mut rolling_rows = [zero; 4];
            if ROLLING {
                let rr4: [*const f64; 4] =
                    core::array::from_fn(|l| core::ptr::from_ref(&rolling[k + l]).cast::<f64>());
                // SAFETY: whole f64 fields of the rolling states (layout asserted above).
                let [mx, my, mz, k_r] = unsafe { columns4(rr4, 0) };
                let [c_r, r_r] = unsafe { columns2(rr4, ROLLING_DASHPOT) };
                // SAFETY: whole f64 fields of the records, as above.
                let [ayi, azi] = unsafe { columns2(ri4, ANGULAR + 1) };
                let [ayj, azj] = unsafe { columns2(rj4, ANGULAR + 1) };
                let w_half = sub3([wxi, wyi, wzi], [wxj, wyj, wzj]);
                let w_end = sub3([axi, ayi, azi], [axj, ayj, azj]);
                let w_roll = sub3(w_half, scale3(n, dot(n, w_half)));
                let m_old = [mx, my, mz];
                let m_projected = sub3(m_old, scale3(n, dot(n, m_old)));
                let m_spring = sub3(m_projected, scale3(w_roll, _mm256_mul_pd(k_r, dt)));
                let w_dashpot = sub3(w_end, scale3(n, dot(n, w_end)));
                let limit = _mm256_mul_pd(_mm256_mul_pd(mu_r, r_r), _mm256_andnot_pd(sign, fn_mag));
                let m2 = dot(m_spring, m_spring);
                let saturated = _mm256_cmp_pd::<_CMP_GT_OQ>(m2, _mm256_mul_pd(limit, limit));
                let cap = _mm256_div_pd(limit, _mm256_sqrt_pd(m2));
                let m_new = [0, 1, 2].map(|c| {
                    _mm256_blendv_pd(m_spring[c], _mm256_mul_pd(m_spring[c], cap), saturated)
                });
                let m = [0, 1, 2].map(|c| {
                    let damped = _mm256_sub_pd(m_spring[c], _mm256_mul_pd(w_dashpot[c], c_r));
                    _mm256_blendv_pd(damped, m_new[c], saturated)
                });
                torque_i = [0, 1, 2].map(|c| _mm256_add_pd(torque_i[c], m[c]));
                torque_j = [0, 1, 2].map(|c| _mm256_sub_pd(torque_j[c], m[c]));
                rolling_rows = transpose(m_new[0], m_new[1], m_new[2], k_r);
            }

            // Statistics of the steady lanes (the others are counted by the scalar routine).
            let positive = _mm256_and_pd(steady, _mm256_cmp_pd::<_CMP_GT_OQ>(overlap, zero));
            stats.contacts += (_mm256_movemask_pd(positive) as u32).count_ones() as usize;
            max_overlap = _mm256_max_pd(max_overlap, _mm256_and_pd(steady, overlap));

            // Rows per lane: the history, [force, torque_i.x] for i, [force, −torque_j.x]
            // (subtracted) for j, and [torque_i.yz, torque_j.yz].
            let xi_rows = transpose(xi_new[0], xi_new[1], xi_new[2], touching_row);
            let i_rows = transpose(force[0], force[1], force[2], torque_i[0]);
            let j_rows = transpose(
                force[0],
                force[1],
                force[2],
                _mm256_xor_pd(torque_j[0], sign),
            );
            let yz_rows = transpose(torque_i[1], torque_i[2], torque_j[1], torque_j[2]);
            let steady = _mm256_movemask_pd(steady);
            for l in 0..4 {
                let pair = &mut pairs[k + l];
                if steady & (1 << l) != 0 {
                    let (i, j) = (ij[l], ij[4 + l]);
                    let row = core::ptr::from_mut(pair).cast::<f64>();
                    // SAFETY: the row is the entry's `tangential` and `touching` with its
                    // padding (layout asserted above), inside the exclusively borrowed entry.
                    unsafe { _mm256_storeu_pd(row.add(TANGENTIAL), xi_rows[l]) };
                    if ROLLING {
                        let row = core::ptr::from_mut(&mut rolling[k + l]).cast::<f64>();
                        // SAFETY: the row is the state's torque and stiffness (rewritten
                        // unchanged), inside the exclusively borrowed state.
                        unsafe { _mm256_storeu_pd(row, rolling_rows[l]) };
                    }
                    let w = core::ptr::from_mut(sink.wrench(i)).cast::<f64>();
                    // SAFETY: a `Wrench` is six f64 (force, torque); exclusively borrowed.
                    unsafe {
                        _mm256_storeu_pd(w, _mm256_add_pd(_mm256_loadu_pd(w), i_rows[l]));
                        let t = _mm256_castpd256_pd128(yz_rows[l]);
                        _mm_storeu_pd(w.add(4), _mm_add_pd(_mm_loadu_pd(w.add(4)), t));
                    }
                    let w = core::ptr::from_mut(sink.wrench(j)).cast::<f64>();
                    // SAFETY: as above.
                    unsafe {
                        _mm256_storeu_pd(w, _mm256_sub_pd(_mm256_loadu_pd(w), j_rows[l]));
                        let t = _mm256_extractf128_pd::<1>(yz_rows[l]);
                        _mm_storeu_pd(w.add(4), _mm_add_pd(_mm_loadu_pd(w.add(4)), t));
                    }
                } else if skip & (1 << l) == 0 {
                    let roll = if ROLLING {
                        &mut rolling[k + l]
                    } else {
                        &mut dummy
                    };
                    scalar::<ROLLING>(pair, roll, bodies, sink, p, &mut stats);
                }
            }
            k += 4;
        }
        for (k, pair) in pairs.iter_mut().enumerate().skip(full) {
            let roll = if ROLLING { &mut rolling[k] } else { &mut dummy };
            scalar::<ROLLING>(pair, roll, bodies, sink, p, &mut stats);
        }
        let mut lanes = [0.0f64; 4];
        // SAFETY: four f64 into an array of four (unaligned store).
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), max_overlap) };
        // Non-negative, non-NaN lane maxima: the order of the maxima does not matter.
        for m in lanes {
            stats.max_overlap = stats.max_overlap.max(m);
        }
        stats
    }

    /// One pair through the scalar routine, in its place in the sequence.
    #[inline]
    fn scalar<const ROLLING: bool>(
        pair: &mut SpherePair,
        rolling: &mut RollingState,
        bodies: &[Body],
        sink: &mut (impl WrenchSink + ?Sized),
        p: &LoopParams,
        stats: &mut LoopStats,
    ) {
        let (i, j) = (pair.i as usize, pair.j as usize);
        let (bi, bj) = (&bodies[i], &bodies[j]);
        if let Some(c) = sphere_pair::<true, ROLLING, true>(pair, rolling, bi, bj, p) {
            add_sphere_contact(sink, (i, j), &c, true, stats);
        }
    }
}
