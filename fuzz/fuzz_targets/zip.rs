//! The zip reader (what the web page opens when a .zip is dropped): every entry it accepts is
//! read back.
#![no_main]

use acego_loaders::zip::read_zip;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(files) = read_zip("x.zip", data) {
        for (path, bytes) in files.files() {
            std::hint::black_box((path.len(), bytes.len()));
        }
    }
});
