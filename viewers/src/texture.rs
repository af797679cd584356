//! Images as textures whatever their size: egui refuses (panics on) a texture wider or taller
//! than the renderer's limit (2048 on the CPU rasteriser, 8192 on many GPUs), and ordinary
//! 1440p or 4K camera frames, or a heatmap of a long episode, are larger.

use egui::{Color32, ColorImage, Context, TextureHandle, TextureOptions};

/// Upload `image` as a texture, averaged down by a whole factor first when a side is over
/// the renderer's limit. It is drawn into a rect of the picture's own size, so only its
/// resolution changes.
pub fn load(
    ctx: &Context,
    name: impl Into<String>,
    image: ColorImage,
    options: TextureOptions,
) -> TextureHandle {
    let max_side = ctx.input(|i| i.max_texture_side).max(1);
    ctx.load_texture(name, fit(image, max_side), options)
}

/// `image` with no side over `max_side`: each pixel the mean of a `k`×`k` block (`k` the
/// smallest whole factor that fits), the last blocks cut at the edges.
pub fn fit(image: ColorImage, max_side: usize) -> ColorImage {
    let [w, h] = image.size;
    let k = w.max(h).div_ceil(max_side.max(1));
    if k <= 1 {
        return image;
    }
    let (out_w, out_h) = (w.div_ceil(k), h.div_ceil(k));
    let mut pixels = Vec::with_capacity(out_w * out_h);
    for by in 0..out_h {
        for bx in 0..out_w {
            let (mut sum, mut n) = ([0u64; 4], 0u64);
            for y in by * k..((by + 1) * k).min(h) {
                for p in &image.pixels[y * w + bx * k..y * w + ((bx + 1) * k).min(w)] {
                    for (s, c) in sum.iter_mut().zip(p.to_array()) {
                        *s += u64::from(c);
                    }
                    n += 1;
                }
            }
            let [r, g, b, a] = sum.map(|s| (s / n.max(1)) as u8);
            pixels.push(Color32::from_rgba_premultiplied(r, g, b, a));
        }
    }
    ColorImage { size: [out_w, out_h], pixels, source_size: image.source_size }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_over_the_limit_is_averaged_down_to_it() {
        // 5x2 pixels, the left 4 columns white and the last black, fitted into 2 pixels a side:
        // blocks of 3x3, cut at the edges.
        let mut image = ColorImage::filled([5, 2], Color32::BLACK);
        for y in 0..2 {
            for x in 0..4 {
                image[(x, y)] = Color32::WHITE;
            }
        }
        let small = fit(image.clone(), 2);
        assert_eq!(small.size, [2, 1]);
        assert_eq!(small.pixels[0], Color32::WHITE);
        // The second block is cut to 2 columns: one white, one black.
        assert_eq!(small.pixels[1], Color32::from_rgba_premultiplied(127, 127, 127, 255));
        assert_eq!(fit(image.clone(), 5), image, "a picture within the limit is kept as it is");
        let big = fit(ColorImage::filled([2560, 1440], Color32::RED), 2048);
        assert_eq!(big.size, [1280, 720]);
        assert!(big.pixels.iter().all(|p| *p == Color32::RED));
    }
}
