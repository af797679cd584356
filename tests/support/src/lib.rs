//! Test support shared by every crate of the workspace, so that "skip here, fail in CI" is one
//! rule in one place: a test that needs something absent (the `../shared` data, a wgpu adapter,
//! the LeRobot library, the Rerun CLI, Python) skips with a message, unless `ACEGO_STRICT=1`
//! (set by `.ci/run`), where the skip is a failure.

use std::path::{Path, PathBuf};

/// Whether skips are failures (`ACEGO_STRICT=1`).
pub fn strict() -> bool {
    std::env::var("ACEGO_STRICT").is_ok_and(|v| v == "1")
}

/// Records that a test cannot run here: a message, or a panic under `ACEGO_STRICT=1`.
/// Returns `true` so callers can write `if absent && skip(..) { return; }`.
pub fn skip(what: &str) -> bool {
    assert!(!strict(), "ACEGO_STRICT=1 and {what}");
    eprintln!("skipping: {what}");
    true
}

/// The repository's root folder: the nearest folder with the workspace's `Cargo.lock` above
/// the package under test, as cargo names it when the test runs. Not this crate's own
/// compile-time folder: cargo reuses a built test kit for a checkout moved or cloned
/// elsewhere with the same target folder, and that path then pointed at another machine's
/// tree, so every data test skipped.
pub fn repo_root() -> PathBuf {
    let package = std::env::var_os("CARGO_MANIFEST_DIR").map_or_else(|| PathBuf::from("."), PathBuf::from);
    package
        .ancestors()
        .find(|dir| dir.join("Cargo.lock").is_file())
        .map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."), Path::to_path_buf)
}

/// `../shared/<rel>` beside the repository, or `None` after [`skip`] when it is absent.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = repo_root().join("../shared").join(rel);
    if p.exists() {
        return Some(p);
    }
    skip(&format!("../shared/{rel} is absent"));
    None
}

/// A LeRobot-written dataset of `../shared/data/lerobot`.
pub fn shared_dataset(name: &str) -> Option<PathBuf> {
    shared(&format!("data/lerobot/{name}"))
}

/// A program on PATH that runs (`PROGRAM --version` succeeds), or `None` after [`skip`].
pub fn program(name: &str, why: &str) -> Option<PathBuf> {
    let runs = std::process::Command::new(name).arg("--version").output().is_ok_and(|o| o.status.success());
    if runs {
        return Some(PathBuf::from(name));
    }
    skip(&format!("`{name}` is not on PATH ({why})"));
    None
}

/// A parquet file that is a footer alone, whose Thrift is `footer`.
pub fn footer_only(footer: &[u8]) -> Vec<u8> {
    let len = u32::try_from(footer.len()).unwrap().to_le_bytes();
    [b"PAR1", footer, &len, b"PAR1"].concat()
}

/// Footers claiming 2³¹−1 items in a few bytes: schema elements (the parquet crate sized a
/// vector from the claim, 25 GB, and aborted), booleans of an unknown field (it skipped
/// them without reading a byte each, 2³¹ turns of a loop), and key-value metadata declared
/// an i64 (the crate reads a known field by its id, so the varint became a list header).
pub const CLAIMING_FOOTERS: [(&str, &[u8]); 3] = [
    ("2^31 schema elements", &[0x15, 0x02, 0x19, 0xfc, 0xff, 0xff, 0xff, 0xff, 0x07, 0x00]),
    ("2^31 unknown booleans", &[0x09, 0xc8, 0x01, 0xf1, 0xff, 0xff, 0xff, 0xff, 0x07, 0x00]),
    ("a list declared an i64", &[0x56, 0xfb, 0xff, 0xff, 0xff, 0xff, 0x05, 0x00]),
];

/// A small deterministic generator (SplitMix64), so the tests' "random" cases are
/// reproducible; one here instead of one per test file.
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}
