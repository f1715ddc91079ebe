//! Text labels attached to points of the 3D view ([`Label`]): where each is drawn
//! ([`DrawnLabel`]), beside its projected point and kept inside the image.

use crate::font::Overlay;

/// A line of text beside a world point, e.g. a vehicle's name (drawn after readback with the
/// overlay's font, in `rgba`'s colour on a darkened box; alpha is ignored).
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The point labelled, m (world frame).
    pub position_m: [f64; 3],
    /// The text (one line).
    pub text: String,
    /// Text colour (0..1).
    pub rgba: [f32; 4],
}

/// Where a [`Label`] was drawn, from [`crate::Renderer::last_labels`].
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnLabel {
    /// The label's text.
    pub text: String,
    /// The text colour as drawn, 8-bit RGB.
    pub rgb: [u8; 3],
    /// The labelled point in pixels (x right, y down; as [`crate::Renderer::project`]), or
    /// `None` when it is behind the camera.
    pub anchor_px: Option<[f64; 2]>,
    /// The box drawn, `(x0, y0, x1, y1)` in pixels (exclusive ends, inside the image), or
    /// `None` when nothing was drawn (point behind the camera).
    pub rect: Option<(u32, u32, u32, u32)>,
    /// Whether the box had to be moved to stay inside the image (its point near or beyond an
    /// edge).
    pub clamped: bool,
    /// Whether the label is not entirely shown: its point is behind the camera, or the box is
    /// larger than the image and was cut.
    pub clipped: bool,
}

/// Lays out `labels` in a `width` x `height` image: each box beside its projected point
/// (`project`), to the right of it or, when that would leave the image, to its left,
/// vertically centred on it, then moved inside the image.
pub(crate) fn layout(
    labels: &[Label],
    overlay: &Overlay,
    (width, height): (u32, u32),
    project: impl Fn([f64; 3]) -> Option<[f64; 2]>,
) -> Vec<DrawnLabel> {
    labels
        .iter()
        .map(|l| {
            let rgb = l.rgba.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
            let rgb = [rgb[0], rgb[1], rgb[2]];
            let anchor = project(l.position_m).filter(|p| p.iter().all(|v| v.is_finite()));
            let Some(p) = anchor else {
                return DrawnLabel {
                    text: l.text.clone(),
                    rgb,
                    anchor_px: None,
                    rect: None,
                    clamped: false,
                    clipped: true,
                };
            };
            let (w, h) = overlay.box_size(&l.text);
            let gap = f64::from(h) / 3.0;
            let (fw, fh) = (f64::from(width), f64::from(height));
            let mut x = p[0] + gap;
            if x + f64::from(w) > fw {
                x = p[0] - gap - f64::from(w);
            }
            let y = p[1] - f64::from(h) / 2.0;
            let cx = x.clamp(0.0, (fw - f64::from(w)).max(0.0)).round();
            let cy = y.clamp(0.0, (fh - f64::from(h)).max(0.0)).round();
            let clamped = (cx - x.round()).abs() > 0.0 || (cy - y.round()).abs() > 0.0;
            let (x0, y0) = (cx as u32, cy as u32);
            let rect = (x0, y0, (x0 + w).min(width), (y0 + h).min(height));
            DrawnLabel {
                text: l.text.clone(),
                rgb,
                anchor_px: Some(p),
                rect: Some(rect),
                clamped,
                clipped: w > width || h > height,
            }
        })
        .collect()
}
