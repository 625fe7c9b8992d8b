//! The one hash function of the kernel: FNV-1a over 64-bit words with a final avalanche.
//! State hashes, snapshot checksums and fingerprints all use it, so equal states give equal
//! hashes everywhere.

/// FNV-1a over the little-endian bytes of 64-bit words, finished with a 64-bit avalanche
/// (the `fmix64` of MurmurHash3) so that every input bit reaches every output bit.
#[derive(Clone, Copy, Debug)]
pub struct Hasher(u64);

impl Default for Hasher {
    fn default() -> Self {
        Self::new()
    }
}

impl Hasher {
    /// A hasher in the FNV-1a initial state.
    pub const fn new() -> Self {
        Hasher(0xcbf2_9ce4_8422_2325)
    }

    /// Feed one 64-bit word (its little-endian bytes).
    #[inline]
    pub fn write_u64(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feed the bits of an `f64`.
    #[inline]
    pub fn write_f64(&mut self, x: f64) {
        self.write_u64(x.to_bits());
    }

    /// Feed bytes, eight at a time (a short tail is zero-padded, and the length is fed last
    /// so that trailing zeros count).
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            self.write_u64(u64::from_le_bytes(b));
        }
        let tail = chunks.remainder();
        if !tail.is_empty() {
            let mut b = [0u8; 8];
            b[..tail.len()].copy_from_slice(tail);
            self.write_u64(u64::from_le_bytes(b));
        }
        self.write_u64(bytes.len() as u64);
    }

    /// The hash of everything fed so far.
    pub fn finish(&self) -> u64 {
        let mut x = self.0;
        x ^= x >> 33;
        x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
        x ^= x >> 33;
        x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        x ^ (x >> 33)
    }
}

#[cfg(test)]
mod tests {
    use super::Hasher;

    #[test]
    fn equal_input_equal_hash_and_bits_matter() {
        let mut a = Hasher::new();
        let mut b = Hasher::new();
        a.write_f64(1.0);
        b.write_f64(1.0);
        assert_eq!(a.finish(), b.finish());
        b.write_u64(0);
        assert_ne!(a.finish(), b.finish());
        let (mut c, mut d) = (Hasher::new(), Hasher::new());
        c.write_bytes(&[1, 2, 3]);
        d.write_bytes(&[1, 2, 3, 0]);
        assert_ne!(c.finish(), d.finish(), "the length counts");
    }
}
