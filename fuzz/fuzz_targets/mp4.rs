//! The mp4 demuxer and the AV1 / H.264 decoders behind it: open, then decode the first frame, a
//! middle one and one past the end.
#![no_main]

use acego_loaders::video::VideoStream;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let files = acego_fuzz::tree(&[("v.mp4", data)]);
    let Ok(mut stream) = VideoStream::open(files, "v.mp4") else { return };
    let times = stream.presentation_times_s().to_vec();
    for t in [times.first(), times.get(times.len() / 2), times.last()].into_iter().flatten() {
        let _ = stream.frame_at(*t);
    }
    let _ = stream.frame_at(f64::MAX);
});
