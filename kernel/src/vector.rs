//! Which vector units the cell's loops use: the portable scalar loops, or AVX2 (four `f64`
//! lanes) on x86-64.
//!
//! The choice is made once per cell ([`crate::ShearCell::set_vector_units`]); a new cell
//! takes [`VectorUnits::best`]. Both paths give the same bits (every lane computes exactly
//! what the scalar loop computes, without fused multiply-adds, and forces reach each particle
//! in the same order), so the choice changes the speed only, never the state.
//!
//! Detection needs no `std`: on x86-64 the kernel asks the processor (`cpuid`) whether it has
//! AVX2 and the operating system (`xgetbv`) whether it saves the 256-bit registers, once per
//! process. A build for a target that has AVX2 by definition (`-C target-feature=+avx2`,
//! `-C target-cpu=native` on such a machine) needs no question at all. Elsewhere (bare-metal
//! ARM, any non-x86 target) and under Miri, which does not model these intrinsics, only the
//! scalar path exists.

/// The vector units a cell's loops use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum VectorUnits {
    /// The portable scalar loops: the reference, and what every non-x86 target runs.
    #[default]
    Scalar = 0,
    /// AVX2 on x86-64: the sphere-pair loop four pairs at a time.
    Avx2 = 1,
}

impl VectorUnits {
    /// Whether this processor can run these units ([`VectorUnits::Scalar`] always can).
    pub fn available(self) -> bool {
        match self {
            VectorUnits::Scalar => true,
            VectorUnits::Avx2 => avx2_available(),
        }
    }

    /// The fastest units this processor has.
    pub fn best() -> VectorUnits {
        if avx2_available() {
            VectorUnits::Avx2
        } else {
            VectorUnits::Scalar
        }
    }
}

/// Whether AVX2 may be used: compiled in for the target, or found at run time.
#[cfg(all(target_arch = "x86_64", not(miri)))]
fn avx2_available() -> bool {
    if cfg!(target_feature = "avx2") {
        return true;
    }
    use core::sync::atomic::{AtomicU8, Ordering};
    // 0: not yet asked, 1: no, 2: yes.
    static KNOWN: AtomicU8 = AtomicU8::new(0);
    match KNOWN.load(Ordering::Relaxed) {
        1 => false,
        2 => true,
        _ => {
            let yes = detect_avx2();
            KNOWN.store(if yes { 2 } else { 1 }, Ordering::Relaxed);
            yes
        }
    }
}

/// Only the scalar path exists here.
#[cfg(not(all(target_arch = "x86_64", not(miri))))]
fn avx2_available() -> bool {
    false
}

/// AVX and AVX2 in the processor, and the XMM and YMM state saved by the operating system
/// (OSXSAVE set, XCR0 bits 1 and 2).
#[cfg(all(target_arch = "x86_64", not(miri)))]
fn detect_avx2() -> bool {
    use core::arch::x86_64::{__cpuid, __cpuid_count};
    // Leaf 0 gives the highest standard leaf; leaf 1 exists on every x86-64 processor.
    let max_leaf = __cpuid(0).eax;
    let leaf1 = __cpuid(1);
    let osxsave = leaf1.ecx & (1 << 27) != 0;
    let avx = leaf1.ecx & (1 << 28) != 0;
    if !(osxsave && avx && max_leaf >= 7) {
        return false;
    }
    let avx2 = __cpuid_count(7, 0).ebx & (1 << 5) != 0;
    // SAFETY: OSXSAVE is set, so `xgetbv` exists and XCR0 can be read.
    let xcr0 = unsafe { xcr0() };
    avx2 && xcr0 & 0b110 == 0b110
}

/// The extended control register XCR0.
///
/// # Safety
/// The processor reports OSXSAVE.
#[cfg(all(target_arch = "x86_64", not(miri)))]
#[target_feature(enable = "xsave")]
unsafe fn xcr0() -> u64 {
    // SAFETY: the caller has seen OSXSAVE, so `xgetbv` with ECX = 0 is defined.
    unsafe { core::arch::x86_64::_xgetbv(0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_agrees_with_std() {
        assert!(VectorUnits::Scalar.available());
        #[cfg(all(target_arch = "x86_64", not(miri)))]
        assert_eq!(
            VectorUnits::Avx2.available(),
            std::is_x86_feature_detected!("avx2")
        );
        assert_eq!(
            VectorUnits::best() == VectorUnits::Avx2,
            VectorUnits::Avx2.available()
        );
    }
}
