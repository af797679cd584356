//! A mixture TOML, parsed, validated and opened (its sources point at nothing, which must be an
//! error per source, never a crash).
#![no_main]

use acego_loaders::mixture::Mixture;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let files = acego_fuzz::tree(&[("m/mixture.toml", data), ("m/robots/r.urdf", b"<robot name=\"r\"><link name=\"a\"/></robot>")]);
    let _ = Mixture::open_config(files, "m/mixture.toml");
});
