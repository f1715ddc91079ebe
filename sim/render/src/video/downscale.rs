//! Area-average resizing of RGBA frames (for GIFs: a 1280x720 frame to 480x270 in about a
//! millisecond, where a triangle filter takes tens).

/// The source span `[start, end)` of each of `dst` destination pixels along a side of `src`
/// pixels: its footprint rounded to whole pixels, at least one pixel (the nearest when
/// enlarging).
fn spans(src: u32, dst: u32) -> Vec<(usize, usize)> {
    let (src, dst) = (u64::from(src), u64::from(dst));
    (0..dst)
        .map(|i| {
            let start = (i * src / dst) as usize;
            let end = (((i + 1) * src / dst) as usize).max(start + 1);
            (start, end)
        })
        .collect()
}

/// `src`, an RGBA image of `src_w` x `src_h` (row-major, 4 bytes a pixel), resized to `dst_w`
/// x `dst_h`: each destination pixel is the mean of the source pixels of its footprint.
/// Returns `None` if `src` is not `src_w * src_h * 4` bytes or a side is zero.
pub(crate) fn resize_area(src: &[u8], (src_w, src_h): (u32, u32), (dst_w, dst_h): (u32, u32)) -> Option<Vec<u8>> {
    let row_bytes = 4 * src_w as usize;
    if src_w == 0 || src_h == 0 || dst_w == 0 || dst_h == 0 || src.len() != row_bytes * src_h as usize {
        return None;
    }
    let (xs, ys) = (spans(src_w, dst_w), spans(src_h, dst_h));
    let mut out = vec![0u8; 4 * dst_w as usize * dst_h as usize];
    let mut sums = vec![0u64; 4 * dst_w as usize];
    for (out_row, &(y0, y1)) in out.chunks_exact_mut(4 * dst_w as usize).zip(&ys) {
        sums.fill(0);
        for row in src[y0 * row_bytes..y1 * row_bytes].chunks_exact(row_bytes) {
            for (sum, &(x0, x1)) in sums.chunks_exact_mut(4).zip(&xs) {
                for pixel in row[4 * x0..4 * x1].chunks_exact(4) {
                    for (s, &v) in sum.iter_mut().zip(pixel) {
                        *s += u64::from(v);
                    }
                }
            }
        }
        for ((pixel, sum), &(x0, x1)) in out_row.chunks_exact_mut(4).zip(sums.chunks_exact(4)).zip(&xs) {
            let n = ((x1 - x0) * (y1 - y0)) as u64;
            for (p, &s) in pixel.iter_mut().zip(sum) {
                *p = ((s + n / 2) / n) as u8;
            }
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_are_averaged_and_every_source_pixel_counts_once_when_shrinking() {
        // 4x2 -> 2x1: each output pixel is the mean of a 2x2 box.
        #[rustfmt::skip]
        let src = [
            0, 0, 0, 255,   100, 0, 0, 255,   10, 20, 30, 255,   10, 20, 30, 255,
            0, 0, 0, 255,   100, 0, 0, 255,   10, 20, 30, 255,   10, 20, 30, 0,
        ];
        let out = resize_area(&src, (4, 2), (2, 1)).unwrap();
        assert_eq!(out, [50, 0, 0, 255, 10, 20, 30, 191]);
        // A non-integer ratio: spans cover the source exactly once, without gaps.
        let s = spans(1280, 480);
        assert_eq!((s[0].0, s[479].1), (0, 1280));
        assert!(s.windows(2).all(|w| w[0].1 == w[1].0 && w[0].0 < w[0].1));
        assert!(s.iter().all(|&(a, b)| (2..=3).contains(&(b - a))));
    }

    #[test]
    fn a_flat_image_stays_flat_and_enlarging_repeats_pixels() {
        let flat = [7u8, 8, 9, 255].repeat(1280 * 720);
        let out = resize_area(&flat, (1280, 720), (480, 270)).unwrap();
        assert_eq!(out.len(), 480 * 270 * 4);
        assert!(out.chunks_exact(4).all(|p| p == [7, 8, 9, 255]));
        let two = [1u8, 1, 1, 1, 9, 9, 9, 9];
        assert_eq!(
            resize_area(&two, (2, 1), (4, 1)).unwrap(),
            [1, 1, 1, 1, 1, 1, 1, 1, 9, 9, 9, 9, 9, 9, 9, 9]
        );
    }

    #[test]
    fn bad_sizes_are_refused() {
        assert!(resize_area(&[0; 16], (2, 2), (0, 1)).is_none());
        assert!(resize_area(&[0; 15], (2, 2), (1, 1)).is_none());
        assert!(resize_area(&[], (0, 0), (1, 1)).is_none());
    }
}
