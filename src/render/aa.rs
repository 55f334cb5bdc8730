//! Anti-aliasing of a read-back frame on the CPU: an edge blend in the manner of FXAA's
//! sub-pixel step. Each pixel on a high-contrast edge is blended towards its neighbour across
//! the edge, in proportion to how much it stands out from its four neighbours.
//!
//! Why on the CPU: on lavapipe (the software Vulkan of CI and of machines without a GPU) 4x
//! MSAA took a 1280x720 frame from 21 ms to 57 ms and an FXAA pass on the GPU to 90 ms (its
//! texture fetches are slow there); this pass costs a few milliseconds. Integer arithmetic in
//! a fixed order: the same pixels give the same bytes.

/// Rec. 601 luma of an RGBA8 pixel, 0..=255.
#[inline]
fn luma(p: &[u8]) -> u8 {
    ((77 * p[0] as u32 + 150 * p[1] as u32 + 29 * p[2] as u32) >> 8) as u8
}

/// 65536 / r for r in 0..=255 (r >= 16 is used): the division in the blend, tabulated.
const RECIP: [i32; 256] = {
    let mut t = [0i32; 256];
    let mut r = 1;
    while r < 256 {
        t[r] = 65536 / r as i32;
        r += 1;
    }
    t
};

/// A pixel rectangle, `x0..x1` by `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

/// Smooths the edges of a tightly packed RGBA8 image in place, within `region` (the whole
/// image if `None`): the renderer passes the screen box of the solids, the only aliased
/// edges (the ground's lines are anti-aliased in its shader).
pub fn smooth_edges(width: usize, height: usize, rgba: &mut [u8], region: Option<Rect>) {
    if width < 3 || height < 3 {
        return;
    }
    let r = region.unwrap_or(Rect {
        x0: 0,
        y0: 0,
        x1: width,
        y1: height,
    });
    // one pixel of margin for the neighbours, clamped to the image
    let (y0, y1) = (r.y0.saturating_sub(1), (r.y1 + 1).min(height));
    let (x0, x1) = (r.x0.max(1), r.x1.min(width - 1));
    if y1 <= y0 + 2 || x1 <= x0 {
        return;
    }
    let band = &mut rgba[y0 * width * 4..y1 * width * 4];
    let band_h = y1 - y0;
    let l: Vec<u8> = band.chunks_exact(4).map(luma).collect();
    let src = band.to_vec();
    let mut rows: Vec<&mut [u8]> = band.chunks_mut(width * 4).collect();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 8);
    let per = band_h.div_ceil(threads);
    std::thread::scope(|s| {
        let mut rest: &mut [&mut [u8]] = &mut rows;
        let mut y0 = 0;
        while !rest.is_empty() {
            let take = per.min(rest.len());
            let (mine, tail) = rest.split_at_mut(take);
            rest = tail;
            let (l, src) = (&l, &src);
            let start = y0;
            s.spawn(move || {
                for (k, row) in mine.iter_mut().enumerate() {
                    let y = start + k;
                    if y == 0 || y + 1 == band_h {
                        continue;
                    }
                    for x in x0..x1 {
                        blend_pixel(width, x, y, l, src, &mut row[x * 4..x * 4 + 4]);
                    }
                }
            });
            y0 += take;
        }
    });
}

#[inline]
fn blend_pixel(width: usize, x: usize, y: usize, l: &[u8], src: &[u8], out: &mut [u8]) {
    let i = y * width + x;
    let (lm, ln, ls, lw, le) = (
        l[i] as i32,
        l[i - width] as i32,
        l[i + width] as i32,
        l[i - 1] as i32,
        l[i + 1] as i32,
    );
    let lo = lm.min(ln).min(ls).min(lw).min(le);
    let hi = lm.max(ln).max(ls).max(lw).max(le);
    let range = hi - lo;
    // FXAA's thresholds: ignore low contrast (below 1/8 of the local maximum, or 1/16 absolute)
    if range < 16.max(hi >> 3) {
        return;
    }
    // horizontal edge (luma changes vertically): blend with north or south, else east or west
    let horizontal = (ln + ls - 2 * lm).abs() >= (lw + le - 2 * lm).abs();
    let (a, b, ia, ib) = if horizontal {
        (ln, ls, i - width, i + width)
    } else {
        (lw, le, i - 1, i + 1)
    };
    let j = if (a - lm).abs() >= (b - lm).abs() {
        ia
    } else {
        ib
    };
    // sub-pixel amount: how far the pixel is from its neighbours' mean, over the range
    let mean = (ln + ls + lw + le) >> 2;
    let f = (((mean - lm).abs() * RECIP[range as usize]) >> 8).min(256); // 0..=256
    let f = (f * f) >> 8; // ease in
    let w = (f * 3) >> 3; // at most 3/8 of the neighbour
    for c in 0..3 {
        let p = src[i * 4 + c] as i32;
        let q = src[j * 4 + c] as i32;
        out[c] = (p + (((q - p) * w) >> 8)) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hard diagonal edge gets intermediate values; flat areas stay exactly as they were.
    #[test]
    fn edges_soften_and_flat_areas_do_not_change() {
        let (w, h) = (16, 16);
        let mut img = vec![0u8; w * h * 4];
        for y in 0..h {
            for x in 0..w {
                let v = if x > y { 255 } else { 0 };
                img[(y * w + x) * 4..(y * w + x) * 4 + 4].copy_from_slice(&[v, v, v, 255]);
            }
        }
        let before = img.clone();
        smooth_edges(w, h, &mut img, None);
        let changed: Vec<usize> = (0..w * h)
            .filter(|&i| img[i * 4] != before[i * 4])
            .collect();
        assert!(!changed.is_empty(), "the edge was not touched");
        for &i in &changed {
            let (x, y) = (i % w, i / w);
            assert!(
                (x as i32 - y as i32).abs() <= 1,
                "pixel ({x},{y}) off the edge changed"
            );
            assert!(img[i * 4] > 0 && img[i * 4] < 255);
        }
        // alpha is never touched
        assert!(img.chunks(4).all(|p| p[3] == 255));
    }
}
