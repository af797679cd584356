//! H.264 through Cisco's OpenH264, built from the sources the `openh264` crate bundles (a C++
//! compiler at build time, nothing at run time). mp4 stores length-prefixed NAL units; the
//! decoder takes Annex B, with the parameter sets in front of every keyframe so that each GOP
//! decodes on its own.
//!
//! OpenH264 hands pictures out in presentation order, without our timestamps, once its
//! reorder buffer is full (automatic flushing breaks B-frame streams). A picture comes out
//! only after every picture shown before it has been decoded, so each output is the smallest
//! pts submitted and not yet handed out.

use std::collections::BTreeSet;

use openh264::decoder::{DecodedYUV, Decoder, DecoderConfig, Flush};
use openh264::formats::YUVSource;

use super::Decode;
use super::yuv::{Matrix, Planes};

pub(super) struct H264 {
    decoder: Decoder,
    avc1: re_mp4::Avc1Box,
    pending: BTreeSet<i64>,
    annexb: Vec<u8>,
}

impl std::fmt::Debug for H264 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("H264").field("pending", &self.pending).finish_non_exhaustive()
    }
}

fn new_decoder() -> Result<Decoder, String> {
    Decoder::with_api_config(
        openh264::OpenH264API::from_source(),
        DecoderConfig::new().flush_after_decode(Flush::NoFlush),
    )
    .map_err(|e| format!("cannot start the H.264 decoder: {e}"))
}

impl H264 {
    pub(super) fn new(avc1: re_mp4::Avc1Box) -> Result<Self, String> {
        Ok(H264 { decoder: new_decoder()?, avc1, pending: BTreeSet::new(), annexb: Vec::new() })
    }
}

/// Hand one picture out under the smallest pending pts.
fn emit(
    pending: &mut BTreeSet<i64>,
    yuv: &DecodedYUV<'_>,
    out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>,
) -> Result<(), String> {
    let pts = pending.pop_first().ok_or("the H.264 decoder produced more pictures than samples")?;
    let (width, height) = yuv.dimensions();
    let (y_stride, uv_stride, _) = yuv.strides();
    // The stream's colour description is in the SPS VUI, which OpenH264 does not expose;
    // LeRobot's and ffmpeg's default for unflagged streams is BT.601 limited range.
    out(
        pts,
        &Planes {
            width,
            height,
            y: yuv.y(),
            y_stride,
            uv: Some((yuv.u(), yuv.v(), uv_stride)),
            shift: (1, 1),
            matrix: Matrix::Bt601,
            full_range: false,
        },
    )
}

impl Decode for H264 {
    fn push(
        &mut self,
        sample: Vec<u8>,
        pts: i64,
        keyframe: bool,
        out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>,
    ) -> Result<(), String> {
        let chunk = re_video::Chunk {
            data: sample,
            sample_idx: 0,
            frame_nr: 0,
            decode_timestamp: re_video::Time(0),
            presentation_timestamp: re_video::Time(pts),
            duration: None,
            is_sync: keyframe,
        };
        self.annexb.clear();
        // Parameter sets before every keyframe: a GOP decodes without the one before it.
        re_video::write_avc_chunk_to_annexb(&self.avc1, &mut self.annexb, chunk.is_sync, &chunk)
            .map_err(|e| format!("corrupt H.264 sample: {e}"))?;
        self.pending.insert(pts);
        let decoded = self.decoder.decode(&self.annexb).map_err(|e| format!("corrupt H.264 data: {e}"))?;
        match decoded {
            Some(yuv) => emit(&mut self.pending, &yuv, out),
            None => Ok(()),
        }
    }

    fn finish(&mut self, out: &mut dyn FnMut(i64, &Planes<'_>) -> Result<(), String>) -> Result<(), String> {
        let pending = &mut self.pending;
        let held = self.decoder.flush_remaining().map_err(|e| format!("corrupt H.264 data: {e}"))?;
        for yuv in &held {
            emit(pending, yuv, out)?;
        }
        drop(held);
        self.reset();
        Ok(())
    }

    fn reset(&mut self) {
        self.pending.clear();
        // A fresh decoder: OpenH264 has no call that forgets its reference pictures.
        if let Ok(d) = new_decoder() {
            self.decoder = d;
        }
    }
}
