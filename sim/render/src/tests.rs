//! Renderer tests. They need a software adapter (lavapipe or llvmpipe); without one they print
//! why and pass, except with `CI=true`, where they fail; any other failure fails them. `QUADSIM_BLESS=1` rewrites the golden image.

use std::path::PathBuf;

use image::RgbaImage;

use super::bench::{bench_frames_with, bench_scene};
use super::frame::AMBIENT;
use super::shadow::LIGHT_DIR;
use super::*;

/// A software renderer, or `None` (with a message) when this machine has no software adapter.
fn renderer(width: u32, height: u32) -> Option<Renderer> {
    let mut r = or_skip(Renderer::new(width, height, false))?;
    eprintln!("render test on {}", r.adapter_info());
    r.set_shadows(true);
    Some(r)
}

/// What made a renderer, or `None` (with a message) when this machine has no software
/// adapter; fails under `CI=true` then, and on any other error.
pub(crate) fn or_skip<T>(made: Result<T, RenderError>) -> Option<T> {
    match made {
        Ok(r) => Some(r),
        Err(e @ RenderError::NoAdapter { .. }) => {
            // In CI a missing adapter is a failure, not a green skip.
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "CI=true and no software adapter: {e}"
            );
            eprintln!("SKIPPED: {e}");
            None
        }
        Err(e) => panic!("renderer failed: {e}"),
    }
}

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src/golden").join(name)
}

const RED: [f32; 4] = [0.9, 0.1, 0.1, 1.0];
const BOX_CENTRE: [f64; 3] = [0.0, 0.0, 0.5];

/// Ground, a red box and a blue sphere.
fn golden_scene(r: &mut Renderer) -> Scene {
    let cube = r.add_mesh(MeshSource::UnitBox);
    let sphere = r.add_mesh(MeshSource::UnitSphere);
    let mut ball = Object::new(sphere, [1.5, 1.0, 0.6], [0.1, 0.2, 0.9, 1.0]);
    ball.scale = [0.6; 3];
    let mut block = Object::new(cube, BOX_CENTRE, RED);
    // 20 degrees about z.
    let a = 20f64.to_radians() / 2.0;
    block.rotation_wxyz = [a.cos(), 0.0, 0.0, a.sin()];
    Scene {
        camera: Camera::looking_at([4.0, -5.0, 3.0], [0.5, 0.3, 0.5]),
        objects: vec![block, ball],
        lines: vec![],
        overlay: vec![],
        labels: vec![],
        sky_rgb: [0.45, 0.65, 0.9],
    }
}

fn pixel_f(image: &RgbaImage, x: u32, y: u32) -> [f64; 3] {
    let p = image.get_pixel(x, y).0;
    [p[0], p[1], p[2]].map(|c| f64::from(c) / 255.0)
}

#[test]
fn golden_image_matches_and_the_box_is_red() {
    let Some(mut r) = renderer(160, 90) else { return };
    let scene = golden_scene(&mut r);
    let image = r.render(&scene).expect("render");
    assert_eq!(image.dimensions(), (160, 90));

    // Not blank: the box is red where its centre projects, the sky is the sky.
    let [px, py] = r.project(&scene.camera, BOX_CENTRE).expect("box in front");
    let (cx, cy) = (px as u32, py as u32);
    for y in cy - 1..=cy + 1 {
        for x in cx - 1..=cx + 1 {
            let [red, green, blue] = pixel_f(&image, x, y);
            assert!(
                red > 0.3 && red > 2.5 * green && red > 2.5 * blue,
                "pixel ({x}, {y}) is not red: {:?}",
                image.get_pixel(x, y)
            );
        }
    }
    let [red, green, blue] = pixel_f(&image, 80, 1);
    assert!(
        blue > red && blue > 0.6 && green > red,
        "top of the image is not sky: {red} {green} {blue}"
    );

    let path = golden_path("scene_160x90.png");
    if std::env::var_os("QUADSIM_BLESS").is_some() {
        image.save(&path).expect("write golden");
        eprintln!("blessed {}", path.display());
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (QUADSIM_BLESS=1 writes it)", path.display()))
        .to_rgba8();
    assert_eq!(golden.dimensions(), image.dimensions());
    let mut sum = 0u64;
    let mut far_off = 0usize;
    for (a, b) in image.pixels().zip(golden.pixels()) {
        let mut worst = 0;
        for c in 0..3 {
            let d = a[c].abs_diff(b[c]);
            sum += u64::from(d);
            worst = worst.max(d);
        }
        far_off += usize::from(worst > 16);
    }
    let n = (160 * 90) as f64;
    let mean = sum as f64 / (3.0 * n);
    let share = far_off as f64 / n;
    if mean >= 2.0 || share >= 0.01 {
        let out = std::env::temp_dir().join("quadsim_render_scene_160x90.png");
        let _ = image.save(&out);
        panic!(
            "differs from the golden image: mean |diff| {mean:.2}/255, {:.2} % pixels > 16/255 (this render: {})",
            100.0 * share,
            out.display()
        );
    }
}

/// A small white sphere at an arbitrary point on a dark background appears where `project`
/// says.
#[test]
fn project_agrees_with_the_rendered_sphere() {
    let Some(mut r) = renderer(200, 150) else { return };
    let sphere = r.add_mesh(MeshSource::UnitSphere);
    let camera = Camera {
        eye_m: [3.0, -7.0, 4.5],
        target_m: [0.0, 0.5, 20.0],
        up: [0.1, 0.0, 1.0],
        fov_y_rad: 50f64.to_radians(),
        near_m: 0.1,
        far_m: 100.0,
    };
    for point in [[1.3, 4.0, 16.7], [-2.0, 6.0, 17.5], [4.0, 2.5, 14.0]] {
        let mut ball = Object::new(sphere, point, [1.0, 1.0, 1.0, 1.0]);
        ball.scale = [0.25; 3];
        let scene = Scene {
            camera,
            objects: vec![ball],
            lines: vec![],
            overlay: vec![],
            labels: vec![],
            sky_rgb: [0.0, 0.0, 0.02],
        };
        let image = r.render(&scene).expect("render");
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for (x, y, p) in image.enumerate_pixels() {
            // The horizon is far below: the background is all dark sky.
            if p[0] > 60 {
                sx += f64::from(x) + 0.5;
                sy += f64::from(y) + 0.5;
                n += 1.0;
            }
        }
        assert!(n > 10.0, "sphere at {point:?} not visible ({n} bright pixels)");
        let centroid = [sx / n, sy / n];
        let projected = r.project(&camera, point).expect("in front");
        let d = ((centroid[0] - projected[0]).powi(2) + (centroid[1] - projected[1]).powi(2)).sqrt();
        assert!(
            d < 1.5,
            "sphere at {point:?}: centroid {centroid:?}, project {projected:?}, {d:.2} px apart"
        );
    }
    assert!(
        r.project(&camera, [3.0, -9.0, 4.5]).is_none(),
        "point behind the camera projected"
    );
}

/// 100 px rows (400 bytes) are not a multiple of 256: the padding must be stripped.
#[test]
fn readback_strips_row_padding() {
    let Some(mut r) = renderer(100, 60) else { return };
    let cube = r.add_mesh(MeshSource::UnitBox);
    // High above the ground, looking horizontally: a black sky with a grey horizon band.
    let camera = Camera::looking_at([0.0, -6.0, 50.0], [0.0, 0.0, 50.0]);
    // A tall thin green box: one vertical stripe. With a wrong row stride it would shear.
    let mut pole = Object::new(cube, [0.0, 0.0, 50.0], [0.0, 1.0, 0.0, 1.0]);
    pole.scale = [0.3, 0.3, 20.0];
    let scene = Scene {
        camera,
        objects: vec![pole],
        lines: vec![],
        overlay: vec![],
        labels: vec![],
        sky_rgb: [0.0, 0.0, 0.0],
    };
    let image = r.render(&scene).expect("render");
    assert_eq!(image.dimensions(), (100, 60));
    let centre = r.project(&camera, [0.0, 0.0, 50.0]).unwrap()[0];
    let green = |p: &image::Rgba<u8>| p[1] > 50 && p[0] < 30 && p[2] < 30;
    let mut spans = Vec::new();
    for y in 0..60 {
        let on: Vec<u32> = (0..100).filter(|&x| green(image.get_pixel(x, y))).collect();
        assert!(!on.is_empty(), "row {y} has no pole");
        let mid = (f64::from(on[0]) + f64::from(*on.last().unwrap()) + 1.0) / 2.0;
        assert!((mid - centre).abs() < 1.0, "row {y}: pole at {mid}, expected {centre}");
        spans.push(on.len());
    }
    assert!(spans.iter().all(|&s| (2..10).contains(&s)), "pole widths {spans:?}");
    // Every pixel opaque: no leftover padding bytes.
    assert!(image.pixels().all(|p| p[3] == 255));
}

/// The overlay changes pixels in the top-left corner only.
#[test]
fn overlay_changes_only_the_top_left_corner() {
    let Some(mut r) = renderer(320, 180) else { return };
    let mut scene = golden_scene(&mut r);
    let plain = r.render(&scene).expect("render");
    scene.overlay = vec!["t = 12.50 s".into(), "wind 3.0 m/s".into()];
    let text = r.render(&scene).expect("render");
    let mut changed = 0;
    for (x, y, p) in text.enumerate_pixels() {
        if p != plain.get_pixel(x, y) {
            changed += 1;
            assert!(x < 100 && y < 40, "pixel ({x}, {y}) changed outside the corner");
        }
    }
    assert!(changed > 200, "overlay changed only {changed} pixels");
}

/// A label is drawn beside its projected point, in its colour, inside its box only; one near
/// an edge is moved inside the image, one behind the camera is not drawn.
#[test]
fn labels_sit_beside_their_point_in_their_colour_and_inside_the_image() {
    let Some(mut r) = renderer(320, 180) else { return };
    let mut scene = golden_scene(&mut r);
    let plain = r.render(&scene).expect("render");
    assert!(r.last_labels().is_empty());
    let behind = [8.0, -10.0, 6.0];
    let yellow = [1.0, 0.9, 0.1, 1.0];
    scene.labels = vec![
        Label {
            position_m: BOX_CENTRE,
            text: "box".into(),
            rgba: yellow,
        },
        Label {
            position_m: [0.5, 0.3, 6.0],
            text: "a label near the top edge".into(),
            rgba: [1.0, 0.2, 0.2, 1.0],
        },
        Label {
            position_m: behind,
            text: "behind".into(),
            rgba: yellow,
        },
    ];
    let image = r.render(&scene).expect("render");
    let drawn = r.last_labels().to_vec();
    assert_eq!(drawn.len(), 3);
    let at = r.project(&scene.camera, BOX_CENTRE).unwrap();
    let (x0, y0, x1, y1) = drawn[0].rect.unwrap();
    assert!(!drawn[0].clamped && !drawn[0].clipped, "{:?}", drawn[0]);
    // Just right of the point, vertically centred on it.
    assert!(
        f64::from(x0) > at[0] && f64::from(x0) < at[0] + 10.0,
        "{at:?} {:?}",
        drawn[0]
    );
    assert!(f64::from(y0) < at[1] && f64::from(y1) > at[1]);
    assert_eq!(drawn[0].rgb, [255, 230, 26]);
    let ink = (x0..x1)
        .flat_map(|x| (y0..y1).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            // Within 64 per channel: text (the box behind it is darkened to 2/5 of full scale).
            let p = image.get_pixel(x, y).0;
            (0..3).all(|i| p[i].abs_diff(drawn[0].rgb[i]) <= 64)
        })
        .count();
    assert!(ink > 10, "{ink} pixels of the label's colour");
    let top = &drawn[1];
    let (_, y0, _, _) = top.rect.unwrap();
    assert!(top.clamped && !top.clipped && y0 == 0, "{top:?}");
    assert!(drawn[2].rect.is_none() && drawn[2].clipped && drawn[2].anchor_px.is_none());
    // Pixels change only inside the drawn boxes.
    let rects: Vec<_> = drawn.iter().filter_map(|d| d.rect).collect();
    for (x, y, p) in image.enumerate_pixels() {
        let inside = rects
            .iter()
            .any(|&(x0, y0, x1, y1)| (x0..x1).contains(&x) && (y0..y1).contains(&y));
        assert!(inside || p == plain.get_pixel(x, y), "pixel ({x}, {y}) changed");
    }
}

/// Lines are drawn with their width and occluded by objects; blended discs and unknown meshes
/// behave.
#[test]
fn lines_and_errors() {
    let Some(mut r) = renderer(160, 120) else { return };
    let camera = Camera::looking_at([0.0, -10.0, 2.0], [0.0, 0.0, 2.0]);
    let line = Polyline {
        points_m: vec![[-3.0, 0.0, 2.0], [3.0, 0.0, 2.0]],
        rgba: [0.0, 1.0, 0.0, 1.0],
        width_px: 5.0,
    };
    let scene = Scene {
        camera,
        objects: vec![],
        lines: vec![line],
        overlay: vec![],
        labels: vec![],
        sky_rgb: [0.0, 0.0, 0.0],
    };
    let image = r.render(&scene).expect("render");
    let [x, y] = r.project(&camera, [0.0, 0.0, 2.0]).unwrap();
    let column: Vec<u32> = (0..120).filter(|&yy| image.get_pixel(x as u32, yy)[1] > 200).collect();
    assert!(
        (4..=6).contains(&column.len()),
        "line is {} px wide: {column:?}",
        column.len()
    );
    assert!(column.iter().all(|&yy| (f64::from(yy) + 0.5 - y).abs() < 3.5));

    let bad = Scene {
        objects: vec![Object::new(MeshId(7), [0.0; 3], [1.0; 4])],
        ..scene.clone()
    };
    assert!(matches!(r.render(&bad), Err(RenderError::UnknownMesh { index: 0, .. })));
    let degenerate = Scene {
        camera: Camera::looking_at([1.0, 1.0, 1.0], [1.0, 1.0, 1.0]),
        ..scene
    };
    assert!(matches!(r.render(&degenerate), Err(RenderError::InvalidCamera(_))));
}

/// Mean colour of the 3x3 pixels around `point_m` projected with `camera`.
fn mean_around(r: &Renderer, image: &RgbaImage, camera: &Camera, point_m: [f64; 3]) -> [f64; 3] {
    let [px, py] = r.project(camera, point_m).expect("in front");
    let (cx, cy) = (px as u32, py as u32);
    let mut sum = [0.0; 3];
    for y in cy - 1..=cy + 1 {
        for x in cx - 1..=cx + 1 {
            let p = pixel_f(image, x, y);
            for c in 0..3 {
                sum[c] += p[c] / 9.0;
            }
        }
    }
    sum
}

fn luminance(c: [f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// A box floating above the ground casts a shadow where its centre, moved along the sun's
/// rays, meets the ground; the ground there is lit without the box or with shadows off, and
/// the box's sunlit top is not shadowed by the box itself.
#[test]
fn floating_box_casts_a_shadow_on_the_ground() {
    let Some(mut r) = renderer(320, 240) else { return };
    let cube = r.add_mesh(MeshSource::UnitBox);
    let camera = Camera::looking_at([0.0, -8.0, 10.0], [0.0, 0.0, 0.0]);
    let light = Vector3::from(LIGHT_DIR).normalize();
    // Chosen so that the shadow's centre falls in the middle of a grid cell.
    let centre = [0.5 + 2.0 * light.x / light.z, 0.5 + 2.0 * light.y / light.z, 2.0];
    let shadow = [
        centre[0] - light.x * centre[2] / light.z,
        centre[1] - light.y * centre[2] / light.z,
        0.0,
    ];
    assert!((shadow[0] - 0.5).abs() < 1e-9 && (shadow[1] - 0.5).abs() < 1e-9);
    // Far from the box and its shadow, also mid-cell.
    let far = [3.5, -1.5, 0.0];
    let grey = [0.8, 0.8, 0.8, 1.0];
    let with_box = Scene {
        camera,
        objects: vec![Object::new(cube, centre, grey)],
        lines: vec![],
        overlay: vec![],
        labels: vec![],
        sky_rgb: [0.45, 0.65, 0.9],
    };
    let without_box = Scene {
        objects: vec![],
        ..with_box.clone()
    };
    let shadowed = r.render(&with_box).expect("render");
    let plain = r.render(&without_box).expect("render");
    let save = |name: &str, image: &RgbaImage| {
        let out = std::env::temp_dir().join(name);
        let _ = image.save(&out);
        out.display().to_string()
    };

    let (in_shadow, away) = (
        luminance(mean_around(&r, &shadowed, &camera, shadow)),
        luminance(mean_around(&r, &shadowed, &camera, far)),
    );
    assert!(
        in_shadow < 0.6 * away,
        "no shadow: ground luminance {in_shadow:.3} under the box's shadow, {away:.3} away \
         (this render: {})",
        save("quadsim_render_shadow.png", &shadowed)
    );
    let (no_box_there, no_box_away) = (
        luminance(mean_around(&r, &plain, &camera, shadow)),
        luminance(mean_around(&r, &plain, &camera, far)),
    );
    assert!(
        (no_box_there - no_box_away).abs() < 0.05 * no_box_away,
        "without the box the ground differs: {no_box_there:.3} vs {no_box_away:.3} (this render: {})",
        save("quadsim_render_no_shadow.png", &plain)
    );

    // Shadows off: the ground under the box is lit.
    r.set_shadows(false);
    let unshadowed = r.render(&with_box).expect("render");
    r.set_shadows(true);
    let (off_there, off_away) = (
        luminance(mean_around(&r, &unshadowed, &camera, shadow)),
        luminance(mean_around(&r, &unshadowed, &camera, far)),
    );
    assert!(
        (off_there - off_away).abs() < 0.05 * off_away,
        "shadows off, yet the ground differs: {off_there:.3} vs {off_away:.3}"
    );

    // The top faces the sun: fully lit, no self-shadowing (acne).
    let top = mean_around(&r, &shadowed, &camera, [centre[0], centre[1], centre[2] + 0.5]);
    let lit = 0.8 * (f64::from(AMBIENT) + (1.0 - f64::from(AMBIENT)) * light.z);
    assert!(
        top.iter().all(|c| (c - lit).abs() < 0.03),
        "box top {top:?}, expected {lit:.3} (this render: {})",
        save("quadsim_render_shadow.png", &shadowed)
    );
}

#[test]
fn no_adapter_message_names_the_packages() {
    let e = RenderError::NoAdapter {
        wanted: "software (CPU)",
        found: "none".into(),
    };
    let m = e.to_string();
    assert!(
        m.contains("mesa-vulkan-drivers") && m.contains("libgl1-mesa-dri") && m.contains("none"),
        "{m}"
    );
}

/// Frame rates at three sizes (`cargo test --features render --lib render -- --ignored
/// --nocapture bench`).
#[test]
#[ignore]
fn bench_render_sizes() {
    for (w, h) in [(640, 360), (1280, 720), (1920, 1080)] {
        for shadows in [false, true] {
            match bench_frames_with(w, h, 30, false, shadows) {
                Ok(b) => eprintln!(
                    "{}x{} shadows {}: {:.1} fps ({} frames) on {}",
                    b.width,
                    b.height,
                    if shadows { "on " } else { "off" },
                    b.fps,
                    b.frames,
                    b.adapter
                ),
                Err(e) => eprintln!("SKIPPED {w}x{h}: {e}"),
            }
        }
    }
}

/// Cost of a call of 1 and 5 sensor cameras at 64x48, 300 calls each (`taskset -c 0 cargo
/// test -p quadsim-render --lib -- --ignored --nocapture bench_sensor_cameras`; the dev
/// profile is optimised).
#[test]
#[ignore]
fn bench_sensor_cameras() {
    for cameras in [1, 5] {
        match bench::bench_cameras(cameras, 64, 48, 300, false) {
            Ok(b) => eprintln!(
                "{} cameras {}x{}: {:.2} ms a call, CPU {} ({} calls) on {}",
                b.cameras,
                b.width,
                b.height,
                b.ms_per_call,
                b.cpu_ms_per_call
                    .map_or("unknown".into(), |c| format!("{c:.2} ms a call")),
                b.calls,
                b.adapter
            ),
            Err(e) => eprintln!("SKIPPED {cameras} cameras: {e}"),
        }
    }
}

/// Writes the bench scene and the golden scene at 1280x720 to the temporary folder, for
/// looking at.
#[test]
#[ignore]
fn snapshot_bench_scene() {
    let Some(mut r) = renderer(1280, 720) else { return };
    let scene = bench_scene(&mut r);
    let path = std::env::temp_dir().join("quadsim_bench_scene.png");
    r.render(&scene).expect("render").save(&path).expect("save");
    eprintln!("wrote {}", path.display());
    let scene = golden_scene(&mut r);
    let path = std::env::temp_dir().join("quadsim_golden_scene.png");
    r.render(&scene).expect("render").save(&path).expect("save");
    eprintln!("wrote {}", path.display());
}

/// Frames queued with `submit` (several in flight) come back in order and equal `render`'s;
/// `render` refuses to run while frames are in flight.
#[test]
fn submitted_frames_equal_rendered_frames_in_order() {
    let Some(mut r) = renderer(160, 90) else { return };
    let base = golden_scene(&mut r);
    let scenes: Vec<Scene> = (0..7)
        .map(|k| {
            let mut s = base.clone();
            s.camera.eye_m[0] += 0.3 * f64::from(k);
            s.overlay = vec![format!("frame {k}")];
            s
        })
        .collect();
    let one_by_one: Vec<RgbaImage> = scenes.iter().map(|s| r.render(s).expect("render")).collect();
    let mut queued = Vec::new();
    for s in &scenes {
        queued.extend(r.submit(s).expect("submit"));
        assert!(r.frames_in_flight() < FRAME_RING);
    }
    assert!(r.frames_in_flight() > 0);
    assert!(matches!(r.render(&base), Err(RenderError::FramesInFlight { .. })));
    while let Some(image) = r.finish_next().expect("finish") {
        queued.push(image);
    }
    assert_eq!(queued.len(), scenes.len());
    for (k, (a, b)) in one_by_one.iter().zip(&queued).enumerate() {
        assert!(a == b, "frame {k} differs between render and submit");
    }
    assert_ne!(one_by_one[0], one_by_one[6], "the frames must differ from each other");
}

/// `finish_next_into` writes the frame (overlay included) at its origin and nothing else, and
/// refuses a target it does not fit in without losing the frame.
#[test]
fn finished_frames_go_into_their_place_in_a_larger_target() {
    let Some(mut r) = renderer(160, 90) else { return };
    let mut scene = golden_scene(&mut r);
    scene.overlay = vec!["t = 1.00 s".into()];
    let alone = r.render(&scene).expect("render");
    let grey = image::Rgba([7, 8, 9, 255]);
    let mut target = RgbaImage::from_pixel(400, 300, grey);
    r.queue(&scene).expect("queue");
    for origin in [(241, 0), (0, 211), (u32::MAX, 0)] {
        assert!(matches!(
            r.finish_next_into(&mut target, origin),
            Err(RenderError::OutsideTarget { .. })
        ));
        assert_eq!(r.frames_in_flight(), 1);
    }
    assert!(r.finish_next_into(&mut target, (240, 50)).expect("finish"));
    for (x, y, p) in target.enumerate_pixels() {
        if (240..400).contains(&x) && (50..140).contains(&y) {
            assert_eq!(p, alone.get_pixel(x - 240, y - 50), "({x}, {y})");
        } else {
            assert_eq!(*p, grey, "({x}, {y}) outside the frame changed");
        }
    }
    assert!(!r.finish_next_into(&mut target, (0, 0)).expect("nothing in flight"));
    // The ring holds FRAME_RING frames; one more is refused until one is taken.
    for _ in 0..FRAME_RING {
        r.queue(&scene).expect("queue");
    }
    assert!(matches!(r.queue(&scene), Err(RenderError::FramesInFlight { .. })));
    while r.finish_next_into(&mut target, (0, 0)).expect("finish") {}
}

/// The bare loop draws every scene and reports the renderer's errors.
#[test]
fn the_bare_loop_draws_every_scene() {
    let Some(mut r) = renderer(160, 90) else { return };
    let scene = bench_scene(&mut r);
    let scenes = vec![scene.clone(); 7];
    let (frames, elapsed) = bare_loop(&mut r, &scenes).expect("bare loop");
    assert_eq!(frames, 7);
    assert!(elapsed > std::time::Duration::ZERO);
    let mut bad = scene;
    bad.camera.target_m = bad.camera.eye_m;
    assert!(matches!(bare_loop(&mut r, [&bad]), Err(RenderError::InvalidCamera(_))));
    // The renderer still works afterwards.
    assert_eq!(r.render(&scenes[0]).expect("render").dimensions(), (160, 90));
}
