//! The one 64-bit digest the loaders use for fingerprints (episode content, file stamps,
//! source configs): FNV-style multiply and rotate, stable across runs, platforms and
//! versions of Rust, so fingerprints kept in files stay comparable.

#[derive(Debug, Clone, Copy)]
pub struct Digest(u64);

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

impl Digest {
    pub fn new() -> Self {
        Self::with_seed(0)
    }

    pub fn with_seed(seed: u64) -> Self {
        Self(0xCBF2_9CE4_8422_2325 ^ seed)
    }

    pub fn u64(&mut self, w: u64) {
        self.0 = (self.0 ^ w).wrapping_mul(0x0000_0100_0000_01B3).rotate_left(29) ^ (w >> 17);
    }

    /// Each byte as one word, then the length (so "ab"+"c" and "a"+"bc" differ).
    pub fn text(&mut self, s: &str) {
        s.bytes().for_each(|b| self.u64(u64::from(b)));
        self.u64(s.len() as u64);
    }

    pub fn finish(self) -> u64 {
        self.0
    }
}
