//! AV1 through rav1d, the pure-Rust port of dav1d (what Rerun decodes AV1 with): no system
//! library, no assembler. Pictures carry the pts we submitted, so order never matters.

use re_rav1d::dav1d::{self, Decoder, PixelLayout, PlanarImageComponent as C, Settings, pixel};

use super::Decode;
use super::yuv::{Matrix, Planes};

/// Larger pictures are refused (8K UHD and a margin): a hostile header cannot make us
/// allocate gigabytes.
const MAX_PIXELS: u32 = 8192 * 8192;
/// More threads than this gain little for one frame in flight.
const MAX_THREADS: usize = 4;

pub(super) struct Av1 {
    decoder: Decoder,
}

impl std::fmt::Debug for Av1 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Av1")
    }
}

impl Av1 {
    pub(super) fn new() -> Result<Self, String> {
        let mut s = Settings::new();
        // One frame in flight (a GOP is decoded to be looked at, not streamed), its
        // reconstruction and loop filters pipelined over the cores.
        s.set_max_frame_delay(1);
        s.set_n_threads(std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_THREADS)) as u32);
        s.set_frame_size_limit(MAX_PIXELS);
        let decoder = Decoder::with_settings(&s).map_err(|e| format!("cannot start the AV1 decoder: {e}"))?;
        Ok(Av1 { decoder })
    }

    fn drain(&mut self, out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>) -> Result<(), String> {
        loop {
            match self.decoder.get_picture() {
                Ok(p) => emit(&p, out)?,
                Err(dav1d::Error::Again) => return Ok(()),
                Err(e) => return Err(format!("corrupt AV1 data: {e}")),
            }
        }
    }
}

impl Decode for Av1 {
    fn push(
        &mut self,
        sample: Vec<u8>,
        pts: i64,
        _keyframe: bool,
        out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>,
    ) -> Result<(), String> {
        let mut sent = self.decoder.send_data(sample, None, Some(pts), None);
        loop {
            match sent {
                Ok(()) => break,
                Err(dav1d::Error::Again) => {
                    self.drain(out)?;
                    sent = self.decoder.send_pending_data();
                }
                Err(e) => return Err(format!("corrupt AV1 data: {e}")),
            }
        }
        self.drain(out)
    }

    fn finish(&mut self, out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>) -> Result<(), String> {
        let drained = self.drain(out);
        self.decoder.flush();
        drained
    }

    fn reset(&mut self) {
        self.decoder.flush();
    }
}

fn emit(
    p: &dav1d::Picture,
    out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>,
) -> Result<(), String> {
    if p.bit_depth() != 8 {
        return Err(format!("{}-bit AV1 is not supported (8-bit only)", p.bit_depth()));
    }
    let pts = p.timestamp().ok_or("an AV1 picture came out without its timestamp")?;
    let shift = match p.pixel_layout() {
        PixelLayout::I400 => None,
        PixelLayout::I420 => Some((1, 1)),
        PixelLayout::I422 => Some((1, 0)),
        PixelLayout::I444 => Some((0, 0)),
    };
    let (y, u, v) = (p.plane(C::Y), p.plane(C::U), p.plane(C::V));
    let planes = Planes {
        width: p.width() as usize,
        height: p.height() as usize,
        y: &y,
        y_stride: p.stride(C::Y) as usize,
        uv: shift.map(|_| (&*u, &*v, p.stride(C::U) as usize)),
        shift: shift.unwrap_or((0, 0)),
        // Unspecified (the common case) reads as BT.601, as ffmpeg's scaler and LeRobot's
        // decoders do.
        matrix: if p.matrix_coefficients() == pixel::MatrixCoefficients::BT709 {
            Matrix::Bt709
        } else {
            Matrix::Bt601
        },
        full_range: p.color_range() == pixel::YUVRange::Full,
    };
    out(pts, &planes)
}
