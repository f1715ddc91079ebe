//! How the panes of several runs tile one video frame ([`Grid`]), and the assembly of the
//! panes the renderer reads back into frames ([`Composer`]), in reused frame buffers.

use std::sync::mpsc::Receiver;

use image::RgbaImage;

/// How the panes of several runs tile one frame: `cols` x `rows`, filled row by row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grid {
    /// Panes across.
    pub cols: u32,
    /// Panes down.
    pub rows: u32,
}

impl Grid {
    /// The grid for `n` panes in a `width` x `height` frame: up to three in one line (side by
    /// side in a landscape frame, stacked in a portrait one), so that no pane is left empty;
    /// more in `ceil(sqrt(n))` columns and as many rows as needed (4: 2 x 2; 5 and 6: 3 x 2;
    /// 7 to 9: 3 x 3), transposed in a portrait frame.
    pub fn for_panes(n: usize, width: u32, height: u32) -> Self {
        let n = n.max(1) as u32;
        let (long, short) = if n <= 3 {
            (n, 1)
        } else {
            let long = n.isqrt() + u32::from(n.isqrt().pow(2) < n);
            (long, n.div_ceil(long))
        };
        if width >= height {
            Self {
                cols: long,
                rows: short,
            }
        } else {
            Self {
                cols: short,
                rows: long,
            }
        }
    }

    /// Each pane's size in a `width` x `height` frame, px, even (the encoder needs even
    /// sides), at least 2.
    pub fn pane_size(&self, width: u32, height: u32) -> (u32, u32) {
        (((width / self.cols) & !1).max(2), ((height / self.rows) & !1).max(2))
    }

    /// Top-left corner of pane `i`, px.
    pub fn origin(&self, i: usize, pane: (u32, u32)) -> (u32, u32) {
        let i = i as u32;
        (pane.0 * (i % self.cols), pane.1 * (i / self.cols))
    }
}

/// Assembles panes, written in order (pane 0 of frame 0, pane 1 of frame 0, ...), into frames
/// of `cols * pane` x `rows * pane` laid out on a [`Grid`]. Frames come from `spare` (frames
/// the encoder is done with) when it has one, else are allocated black; each pane of a frame
/// is overwritten, so panes of the grid without a run stay black.
pub struct Composer {
    grid: Grid,
    pane: (u32, u32),
    panels: usize,
    next: usize,
    frame: Option<RgbaImage>,
    spare: Receiver<RgbaImage>,
}

impl Composer {
    /// A composer of `panels` panes of `pane` pixels on `grid`, reusing the frames `spare`
    /// sends back.
    pub fn new(grid: Grid, pane: (u32, u32), panels: usize, spare: Receiver<RgbaImage>) -> Self {
        Self {
            grid,
            pane,
            panels: panels.max(1),
            next: 0,
            frame: None,
            spare,
        }
    }

    /// The frame's size, px.
    pub fn size(&self) -> (u32, u32) {
        (self.pane.0 * self.grid.cols, self.pane.1 * self.grid.rows)
    }

    /// The frame being assembled and the top-left corner of the next pane in it.
    pub fn slot(&mut self) -> (&mut RgbaImage, (u32, u32)) {
        let size = self.size();
        let origin = self.grid.origin(self.next, self.pane);
        let spare = &self.spare;
        let frame = self.frame.get_or_insert_with(|| {
            spare
                .try_iter()
                .find(|f| f.dimensions() == size)
                .unwrap_or_else(|| RgbaImage::from_pixel(size.0, size.1, image::Rgba([0, 0, 0, 255])))
        });
        (frame, origin)
    }

    /// Marks the next pane written; returns the frame once its last pane is.
    pub fn advance(&mut self) -> Option<RgbaImage> {
        self.next += 1;
        if self.next < self.panels {
            return None;
        }
        self.next = 0;
        self.frame.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panes_tile_the_frame_without_overlap_and_with_room_for_every_run() {
        let expected = [
            (1, (1, 1)),
            (2, (2, 1)),
            (3, (3, 1)),
            (4, (2, 2)),
            (5, (3, 2)),
            (6, (3, 2)),
            (7, (3, 3)),
            (9, (3, 3)),
            (10, (4, 3)),
        ];
        for (frame_w, frame_h, transposed) in [(1280, 720, false), (720, 1280, true), (640, 640, false)] {
            for (n, (cols, rows)) in expected {
                let g = Grid::for_panes(n, frame_w, frame_h);
                let want = if transposed { (rows, cols) } else { (cols, rows) };
                assert_eq!((g.cols, g.rows), want, "{n} panes in {frame_w}x{frame_h}");
                let pane = g.pane_size(frame_w, frame_h);
                assert!(pane.0.is_multiple_of(2) && pane.1.is_multiple_of(2), "{pane:?}");
                // Every pane inside the frame, none overlapping the next.
                let (w, h) = (pane.0 * g.cols, pane.1 * g.rows);
                assert!(w <= frame_w && h <= frame_h);
                let mut corners: Vec<(u32, u32)> = (0..n).map(|i| g.origin(i, pane)).collect();
                for &(x, y) in &corners {
                    assert!(x + pane.0 <= w && y + pane.1 <= h);
                }
                corners.sort_unstable();
                corners.dedup();
                assert_eq!(corners.len(), n, "{n} panes share a corner");
                // Up to four runs, and six, fill the grid: no black pane.
                if n <= 4 || n == 6 {
                    assert_eq!((g.cols * g.rows) as usize, n, "{n} panes leave an empty one");
                }
            }
        }
    }

    #[test]
    fn three_runs_in_a_720p_frame_sit_side_by_side_in_their_order() {
        let g = Grid::for_panes(3, 1280, 720);
        let pane = g.pane_size(1280, 720);
        assert_eq!(pane, (426, 720));
        let corners: Vec<_> = (0..3).map(|i| g.origin(i, pane)).collect();
        assert_eq!(corners, [(0, 0), (426, 0), (852, 0)]);
    }

    /// Writes the next pane of `c`'s current frame in grey `v`.
    fn fill(c: &mut Composer, v: u8) {
        let pane = c.pane;
        let (frame, (x0, y0)) = c.slot();
        for y in y0..y0 + pane.1 {
            for x in x0..x0 + pane.0 {
                frame.put_pixel(x, y, image::Rgba([v, v, v, 255]));
            }
        }
    }

    #[test]
    fn the_composer_puts_each_run_in_its_pane_in_order_and_reuses_frames() {
        let grid = Grid::for_panes(3, 12, 4);
        let pane = grid.pane_size(12, 4);
        assert_eq!(pane, (4, 4));
        let (give_back, spare) = std::sync::mpsc::channel();
        let mut c = Composer::new(grid, pane, 3, spare);
        assert_eq!(c.size(), (12, 4));
        for (k, v) in [10, 20, 30].into_iter().enumerate() {
            fill(&mut c, v);
            assert_eq!(c.advance().is_some(), k == 2);
        }
        fill(&mut c, 40);
        assert!(c.advance().is_none());
        // The frame in progress stays the same until it is complete.
        fill(&mut c, 50);
        assert!(c.advance().is_none());
        fill(&mut c, 60);
        let frame = c.advance().expect("the third pane completes the frame");
        let at = |x, y| frame.get_pixel(x, y)[0];
        assert_eq!((at(0, 0), at(4, 3), at(11, 0)), (40, 50, 60));
        let raw = frame.as_raw().as_ptr();
        give_back.send(frame).unwrap();
        fill(&mut c, 70);
        let (reused, _) = c.slot();
        assert_eq!(reused.as_raw().as_ptr(), raw, "the returned frame is reused");
    }

    #[test]
    fn a_grid_pane_without_a_run_stays_black() {
        let grid = Grid::for_panes(5, 12, 8);
        assert_eq!((grid.cols, grid.rows), (3, 2));
        let pane = grid.pane_size(12, 8);
        let (_give_back, spare) = std::sync::mpsc::channel();
        let mut c = Composer::new(grid, pane, 5, spare);
        let mut frame = None;
        for v in 1..=5 {
            fill(&mut c, 200);
            frame = c.advance();
            assert_eq!(frame.is_some(), v == 5);
        }
        let frame = frame.unwrap();
        assert_eq!(frame.get_pixel(7, 7).0, [200, 200, 200, 255]);
        assert_eq!(frame.get_pixel(11, 7).0, [0, 0, 0, 255]);
    }
}
