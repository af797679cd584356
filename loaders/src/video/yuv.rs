//! Planar YUV (8 bits) to packed RGB8, the way ffmpeg's software scaler does for the streams
//! LeRobot writes: BT.601 unless the stream says BT.709, limited range unless it says full.

/// Which RGB ↔ YUV matrix a stream uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Matrix {
    Bt601,
    Bt709,
}

/// A decoded picture's planes (borrowed from the decoder).
#[derive(Debug, Clone, Copy)]
pub struct Planes<'a> {
    pub width: usize,
    pub height: usize,
    pub y: &'a [u8],
    pub y_stride: usize,
    /// `None` for monochrome pictures.
    pub uv: Option<(&'a [u8], &'a [u8], usize)>,
    /// Chroma subsampling shifts: (1, 1) for 4:2:0, (1, 0) for 4:2:2, (0, 0) for 4:4:4.
    pub shift: (u32, u32),
    pub matrix: Matrix,
    pub full_range: bool,
}

/// Fixed-point (16.16) coefficients: (luma scale, luma offset, rv, gu, gv, bu).
fn coefficients(matrix: Matrix, full_range: bool) -> (i32, i32, i32, i32, i32, i32) {
    let f = |v: f64| (v * 65536.0).round() as i32;
    let (kr, kb) = match matrix {
        Matrix::Bt601 => (0.299, 0.114),
        Matrix::Bt709 => (0.2126, 0.0722),
    };
    let kg = 1.0 - kr - kb;
    let (ys, yo, cs) = if full_range { (1.0, 0, 1.0) } else { (255.0 / 219.0, 16, 255.0 / 224.0) };
    (
        f(ys),
        yo,
        f(cs * 2.0 * (1.0 - kr)),
        f(cs * 2.0 * (1.0 - kb) * kb / kg),
        f(cs * 2.0 * (1.0 - kr) * kr / kg),
        f(cs * 2.0 * (1.0 - kb)),
    )
}

/// Packed RGB8 of the picture, `width * height * 3` bytes; `None` when a plane is too short
/// for the geometry it declares.
pub fn to_rgb(p: &Planes<'_>) -> Option<Vec<u8>> {
    let (w, h) = (p.width, p.height);
    if p.y.len() < p.y_stride.checked_mul(h.checked_sub(1)?)?.checked_add(w)? {
        return None;
    }
    let (ys, yo, rv, gu, gv, bu) = coefficients(p.matrix, p.full_range);
    let clamp = |v: i32| ((v + 32768) >> 16).clamp(0, 255) as u8;
    let mut out = vec![0u8; w.checked_mul(h)?.checked_mul(3)?];
    let (sx, sy) = p.shift;
    if let Some((u, v, stride)) = p.uv {
        let (cw, ch) = ((w + (1 << sx) - 1) >> sx, (h + (1 << sy) - 1) >> sy);
        if u.len().min(v.len()) < stride.checked_mul(ch.checked_sub(1)?)?.checked_add(cw)? {
            return None;
        }
    }
    for (yy, dst) in out.chunks_exact_mut(w * 3).enumerate() {
        let row = &p.y[yy * p.y_stride..yy * p.y_stride + w];
        match p.uv {
            Some((u, v, stride)) => {
                let (u, v) = (&u[(yy >> sy) * stride..], &v[(yy >> sy) * stride..]);
                for (xx, (&luma, px)) in row.iter().zip(dst.chunks_exact_mut(3)).enumerate() {
                    let l = (i32::from(luma) - yo) * ys;
                    let (cu, cv) = (i32::from(u[xx >> sx]) - 128, i32::from(v[xx >> sx]) - 128);
                    px[0] = clamp(l + rv * cv);
                    px[1] = clamp(l - gu * cu - gv * cv);
                    px[2] = clamp(l + bu * cu);
                }
            }
            None => {
                for (&luma, px) in row.iter().zip(dst.chunks_exact_mut(3)) {
                    px.fill(clamp((i32::from(luma) - yo) * ys));
                }
            }
        }
    }
    Some(out)
}
