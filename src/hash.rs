//! FNV-1a, 64 bit: fingerprints of meshes and checksums of files (not cryptographic; it
//! tells files and meshes apart, which is all it is used for).

#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    pub fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self
    }

    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.u64(v.to_bits())
    }

    pub fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn matches_the_reference_vectors() {
        assert_eq!(super::Fnv1a::default().finish(), 0xcbf29ce484222325);
        assert_eq!(
            super::Fnv1a::default().bytes(b"a").finish(),
            0xaf63dc4c8601ec8c
        );
        assert_eq!(
            super::Fnv1a::default().bytes(b"foobar").finish(),
            0x85944171f73967e8
        );
    }
}
