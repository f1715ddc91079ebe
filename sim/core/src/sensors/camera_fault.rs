//! Faults of the onboard cameras (`[[faults.camera]]`, [`crate::faults::CameraFault`]) as
//! pure functions on one frame's images, applied after rendering (the quadsim crate's camera
//! rig calls [`CameraFaults::apply`] on each frame):
//!
//! - [`blackout`]: colour all 0, depth `+inf` (no return), segmentation 0 (sky / unknown);
//! - frozen ([`Held`]): the last frame delivered before the onset, repeated exactly (all
//!   outputs); when the window opens before the camera's first frame, its first frame;
//! - [`noise`]: additive Gaussian noise on every colour channel (rounded, clamped to 0..255)
//!   and on every finite depth (clamped at 0), drawn from the camera's own ChaCha8 stream;
//!   segmentation unchanged;
//! - [`smudge`]: inside a disc, colour blended towards [`SMUDGE_RGB`] (grey-brown) by
//!   `strength * (1 - (d / r)^2)^2` (smooth, 0 at the rim); pixels outside the disc, depth and
//!   segmentation unchanged (a smudge blurs the colour; a depth sensor behind the same lens is
//!   not modelled).
//!
//! **Random stream.** A camera's noise is drawn from a `ChaCha8Rng` seeded from the run seed
//! and [`name_stream`] of `"camera/<name>"` (a 64-bit FNV-1a hash, the same on every platform),
//! so adding or renaming a camera changes no other random stream, and the stream draws only
//! in noise frames (`3 * width * height` normals when `sigma_rgb > 0`, then one per finite depth
//! when `sigma_depth_m > 0`): a run is bit-for-bit reproducible from its seed.
//!
//! One fault at a time a camera: windows on the same camera may not overlap (checked by
//! [`validate`]).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::camera::CameraConfig;
use crate::check::{self, Checked, Invalid};
use crate::faults::{CameraEffect, CameraFault};

/// The colour a smudge blends towards (grey-brown), RGB.
pub const SMUDGE_RGB: [u8; 3] = [110, 96, 78];

/// One frame's images, row-major, top row first: `rgb` 3 bytes a pixel, `depth_m` along the
/// optical axis (`+inf` where nothing is hit), `segmentation` labels (0 sky).
#[derive(Debug)]
pub struct ImagesMut<'a> {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Colour, R, G, B bytes.
    pub rgb: &'a mut [u8],
    /// Depth, m.
    pub depth_m: &'a mut [f32],
    /// Labels.
    pub segmentation: &'a mut [u16],
}

/// No image: colour 0, depth `+inf`, segmentation 0.
pub fn blackout(img: &mut ImagesMut<'_>) {
    img.rgb.fill(0);
    img.depth_m.fill(f32::INFINITY);
    img.segmentation.fill(0);
}

/// Adds Gaussian noise of `sigma_rgb` levels to every colour channel (rounded, clamped to
/// 0..=255) and of `sigma_depth_m` to every finite depth (clamped at 0), drawing from `rng`
/// (nothing is drawn for a zero sigma).
pub fn noise(img: &mut ImagesMut<'_>, sigma_rgb: f64, sigma_depth_m: f64, rng: &mut ChaCha8Rng) {
    if sigma_rgb > 0.0 {
        for c in img.rgb.iter_mut() {
            let n: f64 = rng.sample(StandardNormal);
            *c = (f64::from(*c) + sigma_rgb * n).round().clamp(0.0, 255.0) as u8;
        }
    }
    if sigma_depth_m > 0.0 {
        for d in img.depth_m.iter_mut().filter(|d| d.is_finite()) {
            let n: f64 = rng.sample(StandardNormal);
            *d = (f64::from(*d) + sigma_depth_m * n).max(0.0) as f32;
        }
    }
}

/// Blends the colour inside the disc of radius `radius_px` about `center_px` (u column, v row;
/// pixel centres at integers) towards [`SMUDGE_RGB`] by `strength * (1 - (d / r)^2)^2`;
/// everything else is unchanged.
pub fn smudge(img: &mut ImagesMut<'_>, center_px: [f64; 2], radius_px: f64, strength: f64) {
    let w = img.width as usize;
    let r2 = radius_px * radius_px;
    for (i, px) in img.rgb.chunks_exact_mut(3).enumerate() {
        let (du, dv) = ((i % w) as f64 - center_px[0], (i / w) as f64 - center_px[1]);
        let q = (du * du + dv * dv) / r2;
        if q >= 1.0 {
            continue;
        }
        let a = strength * (1.0 - q) * (1.0 - q);
        for (c, target) in px.iter_mut().zip(SMUDGE_RGB) {
            let v = f64::from(*c);
            *c = (v + a * (f64::from(target) - v)).round().clamp(0.0, 255.0) as u8;
        }
    }
}

/// A copy of one frame's images (what a frozen camera repeats).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Held {
    rgb: Vec<u8>,
    depth_m: Vec<f32>,
    segmentation: Vec<u16>,
}

impl Held {
    /// Copies `img` (reusing the buffers).
    pub fn store(&mut self, img: &ImagesMut<'_>) {
        copy_into(&mut self.rgb, img.rgb);
        copy_into(&mut self.depth_m, img.depth_m);
        copy_into(&mut self.segmentation, img.segmentation);
    }

    /// Writes the held images over `img` (nothing when the sizes differ).
    pub fn restore(&self, img: &mut ImagesMut<'_>) {
        if self.rgb.len() != img.rgb.len()
            || self.depth_m.len() != img.depth_m.len()
            || self.segmentation.len() != img.segmentation.len()
        {
            return;
        }
        img.rgb.copy_from_slice(&self.rgb);
        img.depth_m.copy_from_slice(&self.depth_m);
        img.segmentation.copy_from_slice(&self.segmentation);
    }
}

/// `to` becomes a copy of `from`, reusing its allocation.
fn copy_into<T: Copy>(to: &mut Vec<T>, from: &[T]) {
    to.clear();
    to.extend_from_slice(from);
}

/// 64-bit FNV-1a of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The random stream id of camera `name`: [`fnv1a64`] of `"camera/<name>"`.
pub fn name_stream(name: &str) -> u64 {
    fnv1a64(format!("camera/{name}").as_bytes())
}

/// The faults of one camera and what they keep between frames (the held frame, the noise
/// stream).
#[derive(Debug, Clone)]
pub struct CameraFaults {
    faults: Vec<CameraFault>,
    rng: ChaCha8Rng,
    held: Option<Held>,
}

impl CameraFaults {
    /// The faults of `faults` on camera `name`, their noise drawn from the stream of `name`
    /// in a run seeded `seed`.
    pub fn new(faults: &[CameraFault], name: &str, seed: u64) -> Self {
        Self {
            faults: faults.iter().filter(|f| f.camera == name).cloned().collect(),
            rng: super::stream_rng(seed, name_stream(name)),
            held: None,
        }
    }

    /// Whether the camera has no fault.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// Applies the fault active at `t_s` (if any) to the frame `img` in place and returns its
    /// code ([`CameraEffect::code`]; 0 none). Call it on every frame of the camera, in order.
    pub fn apply(&mut self, t_s: f64, img: &mut ImagesMut<'_>) -> u8 {
        let active = self.faults.iter().find(|f| f.window().contains(t_s));
        let code = active.map_or(0, |f| f.effect.code());
        match active.map(|f| &f.effect) {
            None => {}
            Some(CameraEffect::Blackout) => blackout(img),
            Some(CameraEffect::Frozen) => match &self.held {
                Some(h) => h.restore(img),
                // The window opened before the camera's first frame: hold that frame.
                None => self.held.get_or_insert_with(Held::default).store(img),
            },
            Some(&CameraEffect::Noise {
                sigma_rgb,
                sigma_depth_m,
            }) => noise(img, sigma_rgb, sigma_depth_m, &mut self.rng),
            Some(&CameraEffect::Smudge {
                center_px,
                radius_px,
                strength,
            }) => smudge(img, center_px.unwrap_or_else(|| centre(img)), radius_px, strength),
        }
        // A frozen fault still to come repeats the last frame delivered before it.
        let frozen_ahead = self.faults.iter().any(|f| {
            matches!(f.effect, CameraEffect::Frozen) && f.end_s.is_none_or(|e| e > t_s) && !f.window().contains(t_s)
        });
        if frozen_ahead {
            self.held.get_or_insert_with(Held::default).store(img);
        } else if code != 2 {
            self.held = None;
        }
        code
    }
}

/// The centre of the image, pixels (u, v).
fn centre(img: &ImagesMut<'_>) -> [f64; 2] {
    [(f64::from(img.width) - 1.0) / 2.0, (f64::from(img.height) - 1.0) / 2.0]
}

/// Checks `[[faults.camera]]` against the vehicle's cameras: each names one of them, a smudge's
/// centre lies in the image and its radius is at most the image's larger side, and the windows
/// on one camera do not overlap. Keys are `faults.camera[i].<field>`. The values themselves are
/// checked by [`crate::faults::FaultsConfig::validate_for`].
pub fn validate(faults: &[CameraFault], cameras: &[CameraConfig]) -> Checked {
    for (i, f) in faults.iter().enumerate() {
        let key = format!("faults.camera[{i}]");
        let Some(c) = cameras.iter().find(|c| c.name == f.camera) else {
            let names: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
            let have = if names.is_empty() {
                "the vehicle has no [[sensors.camera]]".to_string()
            } else {
                format!("the vehicle's cameras are {}", names.join(", "))
            };
            return Err(Invalid::new(
                format!("{key}.camera"),
                format!("no camera `{}`: {have}", f.camera.escape_debug()),
            ));
        };
        if let CameraEffect::Smudge {
            center_px, radius_px, ..
        } = f.effect
        {
            let (w, h) = (f64::from(c.width), f64::from(c.height));
            if let Some([u, v]) = center_px {
                check::in_range(format!("{key}.effect.center_px[0]"), u, 0.0, w - 1.0)?;
                check::in_range(format!("{key}.effect.center_px[1]"), v, 0.0, h - 1.0)?;
            }
            let side = w.max(h);
            if radius_px > side {
                return Err(Invalid::new(
                    format!("{key}.effect.radius_px"),
                    format!(
                        "must be at most {side} px, the larger side of camera `{}` ({}x{}), got {radius_px}",
                        c.name, c.width, c.height
                    ),
                ));
            }
        }
        let end = f.end_s.unwrap_or(f64::INFINITY);
        if let Some(j) = faults[..i]
            .iter()
            .position(|o| o.camera == f.camera && o.start_s < end && f.start_s < o.end_s.unwrap_or(f64::INFINITY))
        {
            return Err(Invalid::new(
                format!("{key}.start_s"),
                format!(
                    "the window overlaps faults.camera[{j}] on camera `{}`: one fault at a time a camera",
                    f.camera
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    const W: u32 = 64;
    const H: u32 = 48;
    const N: usize = (W * H) as usize;

    /// A frame's owned buffers.
    #[derive(Debug, Clone, PartialEq)]
    struct Frame {
        rgb: Vec<u8>,
        depth: Vec<f32>,
        seg: Vec<u16>,
    }

    impl Frame {
        /// A flat frame: colour `rgb` everywhere, depth `depth` m, label 2; the top-left
        /// quarter sky (infinite depth, label 0) when `sky`.
        fn flat(rgb: u8, depth: f32, sky: bool) -> Self {
            let mut f = Frame {
                rgb: vec![rgb; 3 * N],
                depth: vec![depth; N],
                seg: vec![2; N],
            };
            if sky {
                for i in (0..N).filter(|i| i % W as usize <= 31 && i / (W as usize) <= 23) {
                    f.depth[i] = f32::INFINITY;
                    f.seg[i] = 0;
                }
            }
            f
        }

        /// A frame that varies with `k` (every pixel different).
        fn varying(k: usize) -> Self {
            Frame {
                rgb: (0..3 * N).map(|i| ((i * 7 + k * 13) % 256) as u8).collect(),
                depth: (0..N).map(|i| 1.0 + (i + k) as f32 * 0.01).collect(),
                seg: (0..N).map(|i| ((i + k) % 5) as u16).collect(),
            }
        }

        fn images(&mut self) -> ImagesMut<'_> {
            ImagesMut {
                width: W,
                height: H,
                rgb: &mut self.rgb,
                depth_m: &mut self.depth,
                segmentation: &mut self.seg,
            }
        }
    }

    fn fault(camera: &str, start_s: f64, end_s: f64, effect: CameraEffect) -> CameraFault {
        CameraFault {
            camera: camera.into(),
            start_s,
            end_s: Some(end_s),
            effect,
        }
    }

    #[test]
    fn a_blackout_is_black_with_no_return_and_no_label() {
        let mut f = Frame::varying(3);
        blackout(&mut f.images());
        assert!(f.rgb.iter().all(|&c| c == 0));
        assert!(f.depth.iter().all(|&d| d == f32::INFINITY));
        assert!(f.seg.iter().all(|&l| l == 0));
    }

    #[test]
    fn a_frozen_camera_repeats_the_last_frame_before_the_onset_exactly() {
        let faults = [fault("front", 0.25, 0.55, CameraEffect::Frozen)];
        let mut state = CameraFaults::new(&faults, "front", 7);
        let mut out = Vec::new();
        for k in 0..10 {
            let mut f = Frame::varying(k);
            let code = state.apply(k as f64 * 0.1, &mut f.images());
            out.push((code, f));
        }
        // Frames at 0.3, 0.4, 0.5 s are in (0.25, 0.55]: they repeat frame 2 (0.2 s).
        for (k, (code, f)) in out.iter().enumerate() {
            if (3..=5).contains(&k) {
                assert_eq!(*code, 2, "frame {k}");
                assert_eq!(*f, Frame::varying(2), "frame {k}");
            } else {
                assert_eq!(*code, 0, "frame {k}");
                assert_eq!(*f, Frame::varying(k), "frame {k}");
            }
        }
        // A window open from the start holds the first frame.
        let faults = [fault("front", -1.0, 0.35, CameraEffect::Frozen)];
        let mut state = CameraFaults::new(&faults, "front", 7);
        for k in 0..5 {
            let mut f = Frame::varying(k);
            state.apply(k as f64 * 0.1, &mut f.images());
            assert_eq!(f, Frame::varying(if k <= 3 { 0 } else { k }), "frame {k}");
        }
    }

    /// Sample mean and standard deviation.
    fn mean_std(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
        let n = v.clone().count() as f64;
        let mean = v.clone().sum::<f64>() / n;
        let var = v.map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    #[test]
    fn noise_has_the_configured_standard_deviation_on_colour_and_finite_depth() {
        let (sigma_rgb, sigma_depth) = (12.0, 0.05);
        let mut f = Frame::flat(128, 3.0, true);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        noise(&mut f.images(), sigma_rgb, sigma_depth, &mut rng);
        // Mid-grey: 128 +- 10 sigma never clamps. Rounding adds 1/12 level^2 of variance.
        let n = f.rgb.len() as f64;
        let (mean, std) = mean_std(f.rgb.iter().map(|&c| f64::from(c)));
        let expected = (sigma_rgb * sigma_rgb + 1.0 / 12.0).sqrt();
        // Standard error of a sample std: sigma / sqrt(2 N); 4 standard errors.
        assert!(
            (std - expected).abs() < 4.0 * expected / (2.0 * n).sqrt(),
            "rgb std {std}"
        );
        assert!((mean - 128.0).abs() < 4.0 * sigma_rgb / n.sqrt(), "rgb mean {mean}");
        let finite: Vec<f64> = f
            .depth
            .iter()
            .filter(|d| d.is_finite())
            .map(|&d| f64::from(d))
            .collect();
        assert_eq!(finite.len(), N - 32 * 24, "the sky stays without return");
        let (mean, std) = mean_std(finite.iter().copied());
        let m = finite.len() as f64;
        assert!(
            (std - sigma_depth).abs() < 4.0 * sigma_depth / (2.0 * m).sqrt(),
            "depth std {std}"
        );
        assert!((mean - 3.0).abs() < 4.0 * sigma_depth / m.sqrt(), "depth mean {mean}");
        assert_eq!(f.seg, Frame::flat(128, 3.0, true).seg, "labels unchanged");
        // Clamped at the ends of the range.
        let mut white = Frame::flat(255, 3.0, false);
        noise(&mut white.images(), 50.0, 0.0, &mut rng);
        assert!(white.rgb.contains(&255) && white.rgb.iter().any(|&c| c < 200));
        assert_eq!(white.depth, Frame::flat(255, 3.0, false).depth, "no depth noise at 0");
    }

    /// The bytes of noisy frames 0..4 of camera `name` in a run seeded `seed`.
    fn noisy(name: &str, seed: u64) -> Vec<u8> {
        let faults = [fault(
            name,
            0.0,
            10.0,
            CameraEffect::Noise {
                sigma_rgb: 5.0,
                sigma_depth_m: 0.1,
            },
        )];
        let mut state = CameraFaults::new(&faults, name, seed);
        let mut bytes = Vec::new();
        for k in 1..5 {
            let mut f = Frame::flat(100, 2.0, true);
            assert_eq!(state.apply(k as f64 * 0.1, &mut f.images()), 3);
            bytes.extend(&f.rgb);
            bytes.extend(f.depth.iter().flat_map(|d| d.to_le_bytes()));
        }
        bytes
    }

    #[test]
    fn noise_is_the_same_bytes_for_the_same_seed_and_camera_and_differs_otherwise() {
        assert_eq!(noisy("front", 3), noisy("front", 3));
        assert_ne!(noisy("front", 3), noisy("down", 3));
        assert_ne!(noisy("front", 3), noisy("front", 4));
        // The stream ids are fixed (FNV-1a 64 of "camera/<name>"), platform-independent.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(name_stream("front"), fnv1a64(b"camera/front"));
    }

    #[test]
    fn a_smudge_changes_only_colour_inside_its_disc() {
        let (centre, radius) = ([20.0, 30.0], 10.0);
        let clean = Frame::varying(1);
        let mut f = clean.clone();
        smudge(&mut f.images(), centre, radius, 0.8);
        assert_eq!(f.depth, clean.depth);
        assert_eq!(f.seg, clean.seg);
        let mut changed = 0;
        for i in 0..N {
            let (u, v) = ((i % W as usize) as f64, (i / W as usize) as f64);
            let inside = (u - centre[0]).powi(2) + (v - centre[1]).powi(2) < radius * radius;
            let (a, b) = (&f.rgb[3 * i..3 * i + 3], &clean.rgb[3 * i..3 * i + 3]);
            if !inside {
                assert_eq!(a, b, "pixel ({u}, {v}) outside the disc changed");
            } else if a != b {
                changed += 1;
            }
        }
        assert!(changed > 250, "only {changed} pixels inside changed");
        // At the centre the blend is `strength`.
        let i = 3 * (30 * W as usize + 20);
        for (c, target) in SMUDGE_RGB.into_iter().enumerate() {
            let v = f64::from(clean.rgb[i + c]);
            assert_eq!(f.rgb[i + c], (v + 0.8 * (f64::from(target) - v)).round() as u8);
        }
        // Strength 0 changes nothing.
        let mut g = clean.clone();
        smudge(&mut g.images(), centre, radius, 0.0);
        assert_eq!(g, clean);
    }

    fn camera(name: &str) -> CameraConfig {
        toml::from_str(&format!(
            "name = \"{name}\"\nwidth = 64\nheight = 48\nfov_deg = 60.0\nrate_hz = 10.0\n"
        ))
        .unwrap()
    }

    #[test]
    fn faults_naming_no_camera_off_the_image_or_overlapping_are_refused_by_key() {
        let cams = [camera("front")];
        let smudge = |center_px, radius_px| CameraEffect::Smudge {
            center_px,
            radius_px,
            strength: 0.5,
        };
        assert!(validate(&[fault("front", 1.0, 2.0, smudge(Some([63.0, 47.0]), 64.0))], &cams).is_ok());
        let cases = [
            (
                vec![fault("back", 1.0, 2.0, CameraEffect::Blackout)],
                "faults.camera[0].camera",
                "no camera `back`",
            ),
            (
                vec![fault("front", 1.0, 2.0, smudge(Some([64.0, 0.0]), 5.0))],
                "faults.camera[0].effect.center_px[0]",
                "63",
            ),
            (
                vec![fault("front", 1.0, 2.0, smudge(None, 65.0))],
                "faults.camera[0].effect.radius_px",
                "larger side",
            ),
            (
                vec![
                    fault("front", 1.0, 2.0, CameraEffect::Blackout),
                    fault("front", 1.5, 3.0, CameraEffect::Frozen),
                ],
                "faults.camera[1].start_s",
                "overlaps faults.camera[0]",
            ),
        ];
        for (faults, key, reason) in cases {
            let e = validate(&faults, &cams).unwrap_err();
            assert_eq!(e.key, key, "{e}");
            assert!(e.reason.contains(reason), "{e}");
        }
        // Back to back is no overlap.
        let seq = [
            fault("front", 1.0, 2.0, CameraEffect::Blackout),
            fault("front", 2.0, 3.0, CameraEffect::Frozen),
        ];
        assert!(validate(&seq, &cams).is_ok());
        assert!(
            validate(&seq, &[])
                .unwrap_err()
                .reason
                .contains("no [[sensors.camera]]")
        );
    }
}
