//! Command-line video options (`quadsim run --render`, `quadsim render`, the main job) and
//! their conversion into [`VideoOptions`], checked.

use std::path::{Path, PathBuf};

use super::{CameraConfig, VideoOptions};
use crate::scenario::{CameraKind, VideoConfig};

/// A bad video option: the command-line option (without `--`) and the reason. The CLI maps it
/// to exit 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--{key}: {reason}")]
pub struct OptionError {
    /// The option, e.g. `msaa`.
    pub key: &'static str,
    /// What is wrong.
    pub reason: String,
}

/// `--camera`: the names of [`CameraKind::NAMES`] (the canonical ones listed in `--help`).
fn camera_parser() -> impl clap::builder::TypedValueParser<Value = CameraKind> {
    use clap::builder::TypedValueParser as _;
    let names: Vec<clap::builder::PossibleValue> = CameraKind::NAMES
        .iter()
        .map(|(_, names)| clap::builder::PossibleValue::new(names[0]).aliases(names[1..].iter().copied()))
        .collect();
    clap::builder::PossibleValuesParser::new(names).map(|s| s.parse::<CameraKind>().unwrap_or_default())
}

/// Video options shared by `run --render`, `render` and the main job; each overrides the
/// scenario's `[video]` key of the same name.
#[derive(clap::Args, Debug, Clone, Default, PartialEq)]
pub struct VideoArgs {
    /// Camera: chase, fixed or top_down (also top-down) (default: the scenario's
    /// `video.camera`, chase).
    #[arg(long, value_parser = camera_parser())]
    pub camera: Option<CameraKind>,
    /// Chase distance behind the vehicle or top-down height above it, m (default: the
    /// scenario's `video.distance_m`, else 4 or 6 airframe spans).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub distance: Option<f64>,
    /// Vertical field of view, degrees (default: the scenario's `video.fov_deg`, 60).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub fov_deg: Option<f64>,
    /// The point the camera looks at, m, as X,Y,Z (default: the vehicle).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub look_at: Option<String>,
    /// Eye of the fixed camera, m, as X,Y,Z (implies --camera fixed unless given).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub eye: Option<String>,
    /// Frame width, px, even (default: the scenario's `video.width`, 1280).
    #[arg(long)]
    pub width: Option<u32>,
    /// Frame height, px, even (default: the scenario's `video.height`, 720).
    #[arg(long)]
    pub height: Option<u32>,
    /// Frames per second (default: the scenario's `video.fps`, 30).
    #[arg(long)]
    pub fps: Option<u32>,
    /// Allow a hardware GPU adapter (default: a software adapter only).
    #[arg(long)]
    pub gpu: bool,
    /// Draw without shadows (faster on a software adapter).
    #[arg(long)]
    pub no_shadows: bool,
    /// MSAA samples per pixel: 1 (default) or 4 (smoother edges, slower).
    #[arg(long)]
    pub msaa: Option<u32>,
    /// Also write every frame as PNG (into frames/ beside the video).
    #[arg(long)]
    pub png_frames: bool,
    /// Also write a short GIF beside the video.
    #[arg(long)]
    pub gif: bool,
    /// No progress display (neither the run's nor the video's).
    #[arg(long)]
    pub quiet: bool,
}

/// `X,Y,Z` in metres.
fn point(key: &'static str, v: Option<&str>) -> Result<Option<[f64; 3]>, OptionError> {
    let Some(text) = v else { return Ok(None) };
    let bad = || OptionError {
        key,
        reason: format!("needs three numbers X,Y,Z in metres, got `{text}`"),
    };
    let values: Vec<f64> = text
        .split(',')
        .map(|c| c.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    <[f64; 3]>::try_from(values).map(Some).map_err(|_| bad())
}

impl VideoArgs {
    /// The options of a video written to `mp4`: these arguments over the scenario's
    /// `[video]` table `base`, checked with [`VideoOptions::validate`]. PNG frames go into
    /// `frames/` beside `mp4`, the GIF beside it with the extension `gif`.
    pub fn options(&self, base: &VideoConfig, mp4: &Path) -> Result<VideoOptions, OptionError> {
        let eye_m = point("eye", self.eye.as_deref())?;
        let look_at_m = point("look-at", self.look_at.as_deref())?;
        let kind = match (self.camera, eye_m) {
            (Some(kind), _) => kind,
            (None, Some(_)) => CameraKind::Fixed,
            (None, None) => base.camera,
        };
        let camera = CameraConfig {
            kind,
            distance_m: self.distance.or(base.distance_m),
            fov_deg: self.fov_deg.unwrap_or(base.fov_deg),
            eye_m: eye_m.or(base.eye_m),
            look_at_m: look_at_m.or(base.look_at_m),
        };
        if kind == CameraKind::Fixed && self.distance.is_some() {
            return Err(OptionError {
                key: "distance",
                reason: "the fixed camera does not use it (give --eye X,Y,Z)".into(),
            });
        }
        if kind != CameraKind::Fixed && eye_m.is_some() {
            return Err(OptionError {
                key: "eye",
                reason: "only the fixed camera uses it (--camera fixed)".into(),
            });
        }
        let dir = mp4.parent().unwrap_or(Path::new("."));
        let opts = VideoOptions {
            width: self.width.unwrap_or(base.width),
            height: self.height.unwrap_or(base.height),
            fps: self.fps.unwrap_or(base.fps),
            camera,
            allow_gpu: self.gpu,
            shadows: !self.no_shadows,
            msaa: self.msaa.unwrap_or(1),
            png_frames: self.png_frames.then(|| dir.join("frames")),
            gif: self.gif.then(|| mp4.with_extension("gif")),
            progress: !self.quiet,
        };
        opts.validate()?;
        Ok(opts)
    }
}

/// Where `quadsim render` writes, and whether it may replace a file.
#[derive(clap::Args, Debug, Clone, Default, PartialEq)]
pub struct RenderOutArgs {
    /// The video file to write (default: video.mp4 in the run's folder; with --beside,
    /// video_beside_<other run's folder name>.mp4 there).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace the video file if it exists (without it, an existing file is an error).
    #[arg(long)]
    pub force: bool,
}

impl RenderOutArgs {
    /// The video file for rendering `run_dir` (beside `beside`, if given); an error if it
    /// exists and `--force` was not given, or if it is not an `.mp4` file name.
    pub fn target(&self, run_dir: &Path, beside: Option<&Path>) -> Result<PathBuf, OptionError> {
        let path = match (&self.out, beside) {
            (Some(p), _) => p.clone(),
            (None, None) => run_dir.join("video.mp4"),
            (None, Some(b)) => {
                let name = b
                    .canonicalize()
                    .ok()
                    .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                    .unwrap_or_else(|| "other".into());
                run_dir.join(format!("video_beside_{name}.mp4"))
            }
        };
        if path.extension().is_none_or(|e| !e.eq_ignore_ascii_case("mp4")) {
            return Err(OptionError {
                key: "out",
                reason: format!("{}: the video file name must end in .mp4", path.display()),
            });
        }
        if path.is_dir() {
            return Err(OptionError {
                key: "out",
                reason: format!("{} is a folder", path.display()),
            });
        }
        if !self.force && path.exists() {
            return Err(OptionError {
                key: "out",
                reason: format!(
                    "{} exists; pass --force to replace it or --out FILE to write another file",
                    path.display()
                ),
            });
        }
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<VideoArgs, clap::Error> {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            video: VideoArgs,
        }
        let all = std::iter::once("quadsim").chain(args.iter().copied());
        <Cli as clap::Parser>::try_parse_from(all).map(|c| c.video)
    }

    #[test]
    fn command_line_camera_keys_override_the_scenario() {
        let v = parse(&[
            "--camera",
            "top-down",
            "--distance",
            "3",
            "--fov-deg",
            "40",
            "--look-at",
            "1,2,3",
        ])
        .unwrap();
        let o = v.options(&VideoConfig::default(), Path::new("r/video.mp4")).unwrap();
        assert_eq!(o.camera.kind, CameraKind::TopDown);
        assert_eq!((o.camera.distance_m, o.camera.fov_deg), (Some(3.0), 40.0));
        assert_eq!(o.camera.look_at_m, Some([1.0, 2.0, 3.0]));
        let eye = parse(&["--eye", "1,2,3"]).unwrap();
        let o = eye.options(&VideoConfig::default(), Path::new("v.mp4")).unwrap();
        assert_eq!(
            (o.camera.kind, o.camera.eye_m),
            (CameraKind::Fixed, Some([1.0, 2.0, 3.0]))
        );
        assert!(parse(&["--camera", "sideways"]).is_err());
        let short = parse(&["--eye", "1,2"]).unwrap();
        assert_eq!(
            short
                .options(&VideoConfig::default(), Path::new("v.mp4"))
                .unwrap_err()
                .key,
            "eye"
        );
        let negative = parse(&["--eye", "-6,-8,5"]).unwrap();
        let o = negative.options(&VideoConfig::default(), Path::new("v.mp4")).unwrap();
        assert_eq!(o.camera.eye_m, Some([-6.0, -8.0, 5.0]));
    }

    #[test]
    fn bad_sizes_msaa_and_fov_are_typed_errors() {
        let base = VideoConfig::default();
        let mp4 = Path::new("v.mp4");
        for (args, key) in [
            (&["--msaa", "3"][..], "msaa"),
            (&["--msaa", "8"][..], "msaa"),
            (&["--width", "641"][..], "width"),
            (&["--height", "0"][..], "height"),
            (&["--fps", "0"][..], "fps"),
            (&["--fov-deg", "0"][..], "fov-deg"),
            (&["--distance", "-1"][..], "distance"),
            (&["--camera", "fixed", "--distance", "2"][..], "distance"),
            (&["--camera", "chase", "--eye", "1,2,3"][..], "eye"),
        ] {
            let err = parse(args).unwrap().options(&base, mp4).unwrap_err();
            assert_eq!(err.key, key, "{args:?}: {err}");
        }
        assert!(parse(&["--msaa", "4"]).unwrap().options(&base, mp4).is_ok());
    }

    #[test]
    fn render_never_replaces_a_video_without_force() {
        let dir = std::env::temp_dir().join(format!("quadsim-out-args-{}", std::process::id()));
        let (a, b) = (dir.join("a"), dir.join("b"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        let plain = RenderOutArgs::default();
        assert_eq!(plain.target(&a, None).unwrap(), a.join("video.mp4"));
        assert_eq!(plain.target(&a, Some(&b)).unwrap(), a.join("video_beside_b.mp4"));
        std::fs::write(a.join("video.mp4"), b"earlier").unwrap();
        assert_eq!(plain.target(&a, None).unwrap_err().key, "out");
        let force = RenderOutArgs {
            force: true,
            ..Default::default()
        };
        assert_eq!(force.target(&a, None).unwrap(), a.join("video.mp4"));
        let bad = RenderOutArgs {
            out: Some(dir.join("x.avi")),
            force: false,
        };
        assert!(bad.target(&a, None).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
