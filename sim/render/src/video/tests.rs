//! Round-trip tests: write with [`VideoWriter`] / [`GifWriter`], read back with the `mp4`,
//! `openh264` and `gif` crates (and `ffprobe` if installed).

use std::path::{Path, PathBuf};
use std::process::Command;

use openh264::decoder::Decoder;
use openh264::formats::YUVSource;

use super::bench::synthetic_frame;
use super::mp4_file::open_mp4;
use super::nal::{push_annex_b, split_avcc};
use super::*;

/// Frame rate of the test clips.
const FPS: u32 = 30;
/// Frames of a 2 s clip.
const N: u64 = 2 * FPS as u64;

/// A fresh path in the system's temporary directory.
fn temp_path(name: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("quadsim_video_{}_{name}", std::process::id()));
    let _ = std::fs::remove_file(&path);
    path
}

/// Writes `n` synthetic frames and returns them.
fn write_clip(path: &Path, width: u32, height: u32, n: u64) -> Vec<image::RgbaImage> {
    let frames: Vec<_> = (0..n).map(|k| synthetic_frame(width, height, k, n)).collect();
    let mut writer = VideoWriter::create_mp4(path, width, height, FPS).unwrap();
    for frame in &frames {
        writer.push(frame).unwrap();
    }
    assert_eq!(writer.frames(), n);
    assert_eq!(writer.finish().unwrap(), n);
    frames
}

/// Luma of the frame as the encoder sees it: openh264's BT.601 limited-range conversion,
/// which truncates to an integer.
fn source_luma(frame: &image::RgbaImage) -> Vec<f64> {
    frame
        .pixels()
        .map(|p| {
            (16.0 + 0.2578125 * f64::from(p[0]) + 0.50390625 * f64::from(p[1]) + 0.09765625 * f64::from(p[2])).floor()
        })
        .collect()
}

/// Decoded luma plane without stride padding.
fn decoded_luma(yuv: &impl YUVSource) -> Vec<f64> {
    let (w, h) = yuv.dimensions();
    let stride = yuv.strides().0;
    let y = yuv.y();
    (0..h)
        .flat_map(|row| y[row * stride..row * stride + w].iter().map(|&v| f64::from(v)))
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Peak signal-to-noise ratio of `b` against `a` (peak 255), in dB.
fn psnr(a: &[f64], b: &[f64]) -> f64 {
    let mse = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64;
    10.0 * (255.0f64.powi(2) / mse.max(1e-12)).log10()
}

/// Checks the file's index, then decodes every sample with OpenH264 and compares each decoded
/// picture with its source frame.
fn check_mp4(path: &Path, frames: &[image::RgbaImage]) {
    let (width, height) = frames[0].dimensions();
    let n = frames.len() as u64;

    let info = probe_mp4(path).unwrap();
    assert_eq!((info.width, info.height), (width, height));
    assert_eq!(info.frames, n);
    assert!(
        (info.duration_s - n as f64 / f64::from(FPS)).abs() < 1e-3,
        "duration {} s for {n} frames at {FPS} fps",
        info.duration_s
    );
    assert_eq!(info.codec, "avc1");
    assert!((info.fps() - f64::from(FPS)).abs() < 0.05, "fps {}", info.fps());
    // A key frame every 2 s: frames 0, 60, 120, ...
    assert_eq!(info.keyframes, n.div_ceil(2 * u64::from(FPS)));

    let mut reader = open_mp4(path).unwrap();
    let track = reader.tracks().get(&1).expect("track 1");
    let mut params = Vec::new();
    push_annex_b(&mut params, track.sequence_parameter_set().unwrap());
    push_annex_b(&mut params, track.picture_parameter_set().unwrap());
    let sample_count = track.sample_count();
    assert_eq!(u64::from(sample_count), n);

    let mut decoder = Decoder::new().unwrap();
    let mut decoded = 0u64;
    let mut worst_mean_error = 0.0f64;
    let mut worst_psnr = f64::INFINITY;
    for id in 1..=sample_count {
        let sample = reader.read_sample(1, id).unwrap().expect("sample exists");
        assert_eq!(
            sample.is_sync,
            id == 1 || (id - 1) % (2 * FPS) == 0,
            "sample {id} sync flag"
        );
        assert_eq!(sample.start_time, u64::from(id - 1) * 1000);
        assert_eq!(sample.duration, 1000);
        let nals = split_avcc(&sample.bytes).expect("well-formed AVCC sample");
        assert!(!nals.is_empty());
        // Parameter sets live in avcC only.
        assert!(nals.iter().all(|nal| !matches!(nal[0] & 0x1f, 7 | 8)));
        let mut annex_b = if sample.is_sync { params.clone() } else { Vec::new() };
        for nal in nals {
            push_annex_b(&mut annex_b, nal);
        }
        let Some(yuv) = decoder.decode(&annex_b).unwrap() else {
            continue;
        };
        assert_eq!(yuv.dimensions(), (width as usize, height as usize));
        let k = decoded as usize;
        let source = source_luma(&frames[k]);
        let luma = decoded_luma(&yuv);
        worst_mean_error = worst_mean_error.max((mean(&source) - mean(&luma)).abs());
        let quality = psnr(&source, &luma);
        worst_psnr = worst_psnr.min(quality);
        // The picture is this frame, not a neighbour (catches dropped, doubled or reordered
        // frames).
        for j in [k.wrapping_sub(1), k + 1] {
            if let Some(other) = frames.get(j) {
                let other_quality = psnr(&source_luma(other), &luma);
                assert!(
                    quality > other_quality + 3.0,
                    "picture {k}: {quality:.1} dB vs frame {j}: {other_quality:.1} dB"
                );
            }
        }
        decoded += 1;
    }
    decoded += decoder.flush_remaining().unwrap().len() as u64;
    assert_eq!(decoded, n, "decoded pictures");
    // Tolerance of the frame mean: H.264 errors are quantisation noise of roughly zero mean,
    // so the mean (the DC of every block averaged over the picture) survives far better than
    // single pixels. Measured worst errors: 0.26 levels at 64x48 (200 kbit/s), 0.11 at
    // 1280x720 (0.76 and 0.59 when the reference rounded instead of truncating, so the bound
    // is not loose by orders of magnitude). A wrong matrix, range or plane is off by several
    // levels. 1.0 level (0.5 % of the 219-level range) leaves margin for other encoder builds.
    assert!(
        worst_mean_error < 1.0,
        "worst mean-luma error {worst_mean_error:.3} levels"
    );
    // A broken picture (wrong stride, wrong frame, garbage) is far below 30 dB.
    assert!(worst_psnr > 30.0, "worst luma PSNR {worst_psnr:.1} dB");
    eprintln!("{width}x{height}: worst mean-luma error {worst_mean_error:.3}, worst PSNR {worst_psnr:.1} dB");

    if let Some(count) = ffprobe_frames(path) {
        assert_eq!(count, n, "ffprobe frame count");
    }
}

/// The frame count `ffprobe` decodes, or `None` if `ffprobe` is not installed.
fn ffprobe_frames(path: &Path) -> Option<u64> {
    let output = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
        .arg(path)
        .output();
    match output {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            eprintln!("ffprobe not installed: skipping its check");
            None
        }
        Err(e) => panic!("ffprobe: {e}"),
        Ok(out) => {
            assert!(
                out.status.success(),
                "ffprobe failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            Some(
                String::from_utf8_lossy(&out.stdout)
                    .trim()
                    .parse()
                    .expect("ffprobe frame count"),
            )
        }
    }
}

#[test]
fn mp4_64x48_two_seconds_round_trips() {
    let path = temp_path("small.mp4");
    let frames = write_clip(&path, 64, 48, N);
    check_mp4(&path, &frames);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn mp4_1280x720_round_trips() {
    let path = temp_path("hd.mp4");
    let frames = write_clip(&path, 1280, 720, 8);
    check_mp4(&path, &frames);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn mp4_rejects_bad_sizes_and_rates() {
    let path = temp_path("bad.mp4");
    for (w, h, fps) in [
        (63, 48, 30),
        (64, 47, 30),
        (0, 48, 30),
        (64, 48, 0),
        (4096, 2160, 30),
        (64, 48, 5000),
    ] {
        let err = VideoWriter::create_mp4(&path, w, h, fps).unwrap_err();
        assert!(matches!(err, VideoError::Invalid { .. }), "{w}x{h}@{fps}: {err}");
        assert!(err.to_string().contains("bad.mp4"), "{err}");
    }
    assert!(!path.exists(), "nothing is created for invalid arguments");
}

#[test]
fn mp4_rejects_a_wrong_size_frame_and_stays_usable() {
    let path = temp_path("wrong_frame.mp4");
    let mut writer = VideoWriter::create_mp4(&path, 64, 48, FPS).unwrap();
    writer.push(&synthetic_frame(64, 48, 0, 3)).unwrap();
    let err = writer.push(&synthetic_frame(48, 64, 1, 3)).unwrap_err();
    assert!(matches!(err, VideoError::Invalid { .. }), "{err}");
    assert!(err.to_string().contains("48x64"), "{err}");
    writer.push(&synthetic_frame(64, 48, 2, 3)).unwrap();
    assert_eq!(writer.finish().unwrap(), 2);
    assert_eq!(probe_mp4(&path).unwrap().frames, 2);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn io_errors_and_bad_files_are_errors_not_panics() {
    let missing_dir = temp_path("no_such_dir").join("x.mp4");
    let err = VideoWriter::create_mp4(&missing_dir, 64, 48, FPS).unwrap_err();
    assert!(matches!(err, VideoError::Io { .. }), "{err}");
    assert!(err.to_string().contains("x.mp4"), "{err}");
    assert!(matches!(
        GifWriter::create(&missing_dir, 8, 8, 10),
        Err(VideoError::Io { .. })
    ));
    assert!(matches!(probe_mp4(&missing_dir), Err(VideoError::Io { .. })));

    let garbage = temp_path("garbage.mp4");
    std::fs::write(&garbage, b"\0\0\0\x10ftypisom\0\0\0\0 this is not an mp4 file").unwrap();
    assert!(probe_mp4(&garbage).is_err());
    std::fs::remove_file(&garbage).unwrap();

    let empty = temp_path("empty.mp4");
    let writer = VideoWriter::create_mp4(&empty, 64, 48, FPS).unwrap();
    assert!(matches!(writer.finish(), Err(VideoError::Invalid { .. })));
    std::fs::remove_file(&empty).unwrap();
}

#[test]
fn gif_keeps_every_nth_frame_downscaled_and_decodes() {
    let path = temp_path("clip.gif");
    let mut writer = GifWriter::create(&path, 32, 24, FPS).unwrap().every(3);
    for k in 0..10 {
        writer.push(&synthetic_frame(64, 48, k, 10)).unwrap();
    }
    assert_eq!(writer.finish().unwrap(), 4); // frames 0, 3, 6, 9

    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(&path).unwrap()).unwrap();
    assert_eq!((decoder.width(), decoder.height()), (32, 24));
    let mut count = 0;
    let mut delay_cs = 0u32;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height), (32, 24));
        delay_cs += u32::from(frame.delay);
        count += 1;
    }
    assert_eq!(count, 4);
    // 4 frames of 3/30 s each.
    assert_eq!(delay_cs, 40);
    std::fs::remove_file(&path).unwrap();

    assert!(matches!(
        GifWriter::create(&path, 0, 24, FPS),
        Err(VideoError::Invalid { .. })
    ));
    assert!(matches!(
        GifWriter::create(&path, 70_000, 24, FPS),
        Err(VideoError::Invalid { .. })
    ));
    assert!(matches!(
        GifWriter::create(&path, 32, 24, 0),
        Err(VideoError::Invalid { .. })
    ));
}

/// Encode speed at 1280x720 and 1920x1080; run with
/// `cargo test --release --features render --lib video::tests::encode_speed -- --ignored --nocapture`.
#[test]
#[ignore = "benchmark; prints encode speed"]
fn encode_speed() {
    for (w, h) in [(1280, 720), (1920, 1080)] {
        let path = temp_path(&format!("bench_{w}x{h}.mp4"));
        let speed = bench_encode(&path, w, h, 90).unwrap();
        eprintln!(
            "{w}x{h}: {} frames in {:.2} s = {:.1} fps, {:.2} Mbit/s at 30 fps",
            speed.frames,
            speed.elapsed.as_secs_f64(),
            speed.fps(),
            speed.bitrate_bps(30) / 1e6
        );
        std::fs::remove_file(&path).unwrap();
    }
}
