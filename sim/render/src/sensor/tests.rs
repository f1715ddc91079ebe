//! Sensor-camera tests against closed-form geometry. Like the renderer's tests they need a
//! software adapter: without one they print why and pass, except with `CI=true`.

use nalgebra::{UnitQuaternion, Vector3};

use super::*;
use crate::tests::or_skip;
use crate::{MeshSource, Object, RenderError};

const W: u32 = 64;
const H: u32 = 48;
const WALL: u16 = 7;
const GROUND: u16 = 1;
const EYE: [f64; 3] = [0.0, 0.0, 1.5];
/// The wall's front face, x = 3 m; it spans |y| <= 20 m and 0 <= z <= 3 m.
const WALL_X_M: f64 = 3.0;
const WALL_HALF_WIDTH_M: f64 = 20.0;
const WALL_TOP_M: f64 = 3.0;

fn sensors(width: u32, height: u32) -> Option<SensorRenderer> {
    let r = or_skip(SensorRenderer::new(width, height, false))?;
    eprintln!("sensor test on {}", r.adapter_info());
    Some(r)
}

fn pinhole(width: u32, height: u32, hfov_deg: f64) -> Pinhole {
    Pinhole {
        width_px: width,
        height_px: height,
        hfov_rad: hfov_deg.to_radians(),
        near_m: 0.05,
        far_m: 200.0,
    }
}

fn wxyz(q: UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn yawed(yaw_deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians())
}

/// The wall (a 0.1 m thick box behind the plane x = 3 m) and the ground.
fn wall_scene(r: &mut SensorRenderer) -> SensorScene {
    let cube = r.add_mesh(MeshSource::UnitBox);
    let mut wall = Object::new(cube, [WALL_X_M + 0.05, 0.0, 0.5 * WALL_TOP_M], [0.8, 0.7, 0.6, 1.0]);
    wall.scale = [0.1, 2.0 * WALL_HALF_WIDTH_M, WALL_TOP_M];
    SensorScene {
        objects: vec![SensorObject::new(wall, WALL)],
        ground: Some(SensorGround {
            label: GROUND,
            rgb: [0.4, 0.45, 0.4],
        }),
        sky_rgb: [0.45, 0.65, 0.9],
    }
}

/// What the ray through pixel coordinates (u, v) (centres at integers) of `camera` hits in
/// [`wall_scene`]: the label and the optical-axis depth, m.
fn cast(camera: &SensorCamera, u: f64, v: f64) -> (u16, f64) {
    let i = camera.pinhole.intrinsics();
    let q = camera.rotation_wxyz;
    let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    // Camera-frame ray with unit forward component: the ray parameter is the depth.
    let d = rotation * Vector3::new(1.0, -(u - i.cx) / i.fx, -(v - i.cy) / i.fy);
    let e = Vector3::from(camera.eye_m);
    let (near, far) = (camera.pinhole.near_m, camera.pinhole.far_m);
    let wall = (d.x > 0.0).then(|| (WALL_X_M - e.x) / d.x).filter(|&t| {
        let p = e + t * d;
        p.y.abs() <= WALL_HALF_WIDTH_M && (0.0..=WALL_TOP_M).contains(&p.z)
    });
    let ground = (d.z < 0.0).then(|| -e.z / d.z);
    match (wall, ground) {
        (Some(t), g) if g.is_none_or(|g| t <= g) && (near..=far).contains(&t) => (WALL, t),
        (_, Some(t)) if (near..=far).contains(&t) => (GROUND, t),
        _ => (0, f64::INFINITY),
    }
}

/// Pixels whose whole footprint sees one surface, with what [`cast`] says at their centre.
fn clear_pixels(camera: &SensorCamera) -> Vec<(usize, u16, f64)> {
    let (w, h) = (camera.pinhole.width_px, camera.pinhole.height_px);
    let mut out = Vec::new();
    for row in 0..h {
        for col in 0..w {
            let (u, v) = (f64::from(col), f64::from(row));
            let (label, depth) = cast(camera, u, v);
            let corners = [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)];
            if corners.iter().all(|(du, dv)| cast(camera, u + du, v + dv).0 == label) {
                out.push(((row * w + col) as usize, label, depth));
            }
        }
    }
    out
}

#[test]
fn intrinsics_follow_the_ros_pixel_centre_convention() {
    let p = pinhole(64, 48, 90.0);
    let i = p.intrinsics();
    assert!((i.fx - 32.0).abs() < 1e-12 && i.fy == i.fx);
    assert_eq!((i.cx, i.cy), (31.5, 23.5));
    assert!((p.vfov_rad() - 2.0 * (24.0f64 / 32.0).atan()).abs() < 1e-12);
    // Left and up of the axis are left of and above the centre.
    let [u, v] = i.project([2.0, 0.5, 0.25]).expect("in front");
    assert!((u - (31.5 - 8.0)).abs() < 1e-12 && (v - (23.5 - 4.0)).abs() < 1e-12);
    assert_eq!(i.project([-1.0, 0.0, 0.0]), None);
    assert_eq!(i.project([f64::NAN, 0.0, 0.0]), None);
}

/// A wall 3 m ahead along the optical axis: depth 3 m over the centre half of the image.
#[test]
fn wall_straight_ahead_is_three_metres_deep() {
    let Some(mut r) = sensors(W, H) else { return };
    let scene = wall_scene(&mut r);
    let camera = SensorCamera::new(pinhole(W, H, 90.0), EYE, [1.0, 0.0, 0.0, 0.0]);
    let frame = &r.render(&scene, &[camera]).expect("render")[0];
    assert_eq!((frame.width, frame.height), (W, H));
    assert_eq!(frame.rgb.len(), (3 * W * H) as usize);
    for row in H / 4..3 * H / 4 {
        for col in W / 4..3 * W / 4 {
            let k = (row * W + col) as usize;
            let d = frame.depth_m[k];
            assert!((d - 3.0).abs() <= 0.01, "pixel ({col}, {row}): depth {d} m");
            assert_eq!(frame.segmentation[k], WALL, "pixel ({col}, {row})");
        }
    }
}

/// Yawed 30 degrees from the wall's normal (and a bit to the side), every pixel's z-depth is
/// the ray-plane distance along the optical axis, within 1 cm; the ground's too.
#[test]
fn yawed_wall_depth_matches_the_ray_plane_formula() {
    let Some(mut r) = sensors(W, H) else { return };
    let scene = wall_scene(&mut r);
    let camera = SensorCamera::new(pinhole(W, H, 90.0), [0.2, -0.4, 1.5], wxyz(yawed(30.0)));
    let frame = &r.render(&scene, &[camera]).expect("render")[0];
    let (mut walls, mut worst) = (0, 0.0f64);
    for (k, label, depth) in clear_pixels(&camera) {
        let got = f64::from(frame.depth_m[k]);
        if label != 0 {
            worst = worst.max((got - depth).abs());
        }
        match label {
            0 => assert_eq!(got, f64::INFINITY, "pixel {k}: sky depth {got}"),
            _ => assert!(
                (got - depth).abs() <= 0.01,
                "pixel {k} ({label}): depth {got} m, expected {depth} m"
            ),
        }
        walls += usize::from(label == WALL);
    }
    eprintln!("{walls} wall pixels, worst depth error {:.2e} m", worst);
    assert!(walls > (W * H / 2) as usize, "only {walls} wall pixels");
}

/// The wall's pixels have its label, the sky's 0, the ground's the ground's; depth is
/// infinite in the sky.
#[test]
fn segmentation_labels_wall_sky_and_ground() {
    let Some(mut r) = sensors(W, H) else { return };
    let scene = wall_scene(&mut r);
    // Pitched up a little so that sky, wall and ground are all in view.
    let rotation = UnitQuaternion::from_euler_angles(0.0, -10f64.to_radians(), 20f64.to_radians());
    let camera = SensorCamera::new(pinhole(W, H, 90.0), EYE, wxyz(rotation));
    let frame = &r.render(&scene, &[camera]).expect("render")[0];
    let mut counts = [0usize; 3];
    for (k, label, _) in clear_pixels(&camera) {
        assert_eq!(frame.segmentation[k], label, "pixel {k}");
        if label == 0 {
            assert_eq!(frame.depth_m[k], f32::INFINITY, "pixel {k}");
            let sky = scene.sky_rgb.map(|c| c * 255.0);
            for (got, want) in frame.rgb[3 * k..3 * k + 3].iter().zip(sky) {
                assert!(
                    (f32::from(*got) - want).abs() <= 1.0,
                    "sky colour at {k}: {got} vs {want}"
                );
            }
        }
        counts[match label {
            0 => 0,
            GROUND => 1,
            _ => 2,
        }] += 1;
    }
    assert!(counts.iter().all(|&c| c > 50), "sky, ground, wall pixels: {counts:?}");
}

/// A 0.2 m box 2 m ahead, 0.5 m left, 0.3 m up of a turned, raised camera: the centroid of its
/// label lies within 1 px of its centre's pinhole projection.
#[test]
fn box_centroid_is_its_pinhole_projection() {
    let (w, h) = (128, 96);
    let Some(mut r) = sensors(w, h) else { return };
    let cube = r.add_mesh(MeshSource::UnitBox);
    let rotation = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.7);
    let eye = [1.0, 2.0, 1.5];
    let in_camera = Vector3::new(2.0, 0.5, 0.3);
    let centre = Vector3::from(eye) + rotation * in_camera;
    let mut block = Object::new(cube, centre.into(), [0.2, 0.3, 0.9, 1.0]);
    block.scale = [0.2; 3];
    block.rotation_wxyz = wxyz(rotation);
    let scene = SensorScene {
        objects: vec![SensorObject::new(block, 5)],
        ground: Some(SensorGround {
            label: GROUND,
            rgb: [0.4, 0.45, 0.4],
        }),
        sky_rgb: [0.45, 0.65, 0.9],
    };
    let camera = SensorCamera::new(pinhole(w, h, 90.0), eye, wxyz(rotation));
    let frame = &r.render(&scene, &[camera]).expect("render")[0];
    let (mut n, mut su, mut sv) = (0.0, 0.0, 0.0);
    for (k, &label) in frame.segmentation.iter().enumerate() {
        if label == 5 {
            n += 1.0;
            su += (k % w as usize) as f64;
            sv += (k / w as usize) as f64;
        }
    }
    let [u, v] = camera.pinhole.intrinsics().project(in_camera.into()).expect("in front");
    // 0.2 m at 2 m with fx = 64 px: about 6.4 px on a side.
    assert!(n > 25.0, "{n} box pixels");
    let (cu, cv) = (su / n, sv / n);
    eprintln!("{n} box pixels, centroid ({cu:.2}, {cv:.2}), projection ({u:.2}, {v:.2})");
    assert!(
        (cu - u).hypot(cv - v) <= 1.0,
        "centroid ({cu:.2}, {cv:.2}) vs projection ({u:.2}, {v:.2})"
    );
}

/// A scene with a wall, blocks, balls and five vehicles, each carrying a camera.
fn fleet_scene(r: &mut SensorRenderer) -> (SensorScene, Vec<SensorCamera>) {
    let mut scene = wall_scene(r);
    let cube = r.add_mesh(MeshSource::UnitBox);
    let sphere = r.add_mesh(MeshSource::UnitSphere);
    let cylinder = r.add_mesh(MeshSource::UnitCylinder);
    for k in 0..4 {
        let mut ball = Object::new(
            sphere,
            [1.5 + 0.3 * f64::from(k), -1.0 + 0.7 * f64::from(k), 1.0],
            [0.9, 0.2, 0.2, 1.0],
        );
        ball.scale = [0.25; 3];
        scene.objects.push(SensorObject::new(ball, 10 + k));
        let mut pillar = Object::new(cylinder, [2.0, 2.0 - 1.3 * f64::from(k), 1.0], [0.6, 0.5, 0.3, 1.0]);
        pillar.scale = [0.15, 0.15, 2.0];
        scene.objects.push(SensorObject::new(pillar, 20 + k));
    }
    let mut cameras = Vec::new();
    for k in 0..5u16 {
        let a = f64::from(k);
        let eye = [-1.0 + 0.3 * a, -1.0 + 0.5 * a, 1.0 + 0.1 * a];
        let mut body = Object::new(cube, eye, [0.2, 0.2, 0.25, 1.0]);
        body.scale = [0.3, 0.3, 0.1];
        scene.objects.push(SensorObject {
            owner: Some(k),
            ..SensorObject::new(body, 30 + k)
        });
        let rotation = UnitQuaternion::from_euler_angles(0.05 * a, 0.1 - 0.05 * a, 0.3 * a - 0.6);
        cameras.push(SensorCamera {
            mounted_on: Some(k),
            ..SensorCamera::new(pinhole(W, H, 90.0), eye, wxyz(rotation))
        });
    }
    (scene, cameras)
}

fn assert_bit_equal(a: &SensorFrame, b: &SensorFrame, what: &str) {
    assert_eq!(a.rgb, b.rgb, "{what}: colour");
    assert_eq!(a.segmentation, b.segmentation, "{what}: segmentation");
    let bits = |f: &SensorFrame| f.depth_m.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
    assert!(bits(a) == bits(b), "{what}: depth");
}

/// Five cameras in one call give the frames of five single-camera calls, bit for bit; the
/// same call twice gives the same frames.
#[test]
fn batched_cameras_equal_single_calls_and_repeat_exactly() {
    let Some(mut r) = sensors(W, H) else { return };
    let (scene, cameras) = fleet_scene(&mut r);
    let batched = r.render(&scene, &cameras).expect("batched");
    assert_eq!(batched.len(), 5);
    for (k, camera) in cameras.iter().enumerate() {
        let single = r.render(&scene, std::slice::from_ref(camera)).expect("single");
        assert_bit_equal(&batched[k], &single[0], &format!("camera {k}"));
        // Every camera sees others' vehicles or the world, not the same picture.
        assert!(k == 0 || batched[k] != batched[0]);
    }
    let again = r.render(&scene, &cameras).expect("again");
    for (k, (a, b)) in batched.iter().zip(&again).enumerate() {
        assert_bit_equal(a, b, &format!("repeat, camera {k}"));
    }
    // A fresh renderer (one layer, grown on the way) agrees too.
    let mut fresh = sensors(W, H).expect("renderer");
    let (scene, cameras) = fleet_scene(&mut fresh);
    let mut frames = Vec::new();
    fresh.render_into(&scene, &cameras[..2], &mut frames).expect("two");
    fresh.render_into(&scene, &cameras, &mut frames).expect("five");
    for (k, (a, b)) in batched.iter().zip(&frames).enumerate() {
        assert_bit_equal(a, b, &format!("fresh renderer, camera {k}"));
    }
}

/// A camera mounted on a vehicle does not see it; another camera at the same place does.
#[test]
fn a_vehicle_is_hidden_from_its_own_camera_only() {
    let Some(mut r) = sensors(W, H) else { return };
    let mut scene = wall_scene(&mut r);
    let cube = r.add_mesh(MeshSource::UnitBox);
    // A box around the eye, big enough to fill the view from inside.
    let mut body = Object::new(cube, EYE, [0.2, 0.2, 0.25, 1.0]);
    body.scale = [0.6; 3];
    scene.objects.push(SensorObject {
        owner: Some(3),
        ..SensorObject::new(body, 40)
    });
    let own = SensorCamera {
        mounted_on: Some(3),
        ..SensorCamera::new(pinhole(W, H, 90.0), EYE, [1.0, 0.0, 0.0, 0.0])
    };
    let other = SensorCamera {
        mounted_on: Some(4),
        ..own
    };
    let frames = r.render(&scene, &[own, other]).expect("render");
    let centre = (H / 2 * W + W / 2) as usize;
    assert_eq!(frames[0].segmentation[centre], WALL);
    assert!((frames[0].depth_m[centre] - 3.0).abs() < 0.01);
    assert_eq!(frames[1].segmentation[centre], 40);
    assert!((frames[1].depth_m[centre] - 0.3).abs() < 0.01);
}

/// Colours are lit as the scene renderer lights its meshes: the wall (normal -x, turned away
/// from the sun) gets the ambient share only, the ground (normal +z) ambient + Lambert.
#[test]
fn colour_is_lambert_plus_ambient_from_the_scene_sun() {
    let Some(mut r) = sensors(W, H) else { return };
    let scene = wall_scene(&mut r);
    let camera = SensorCamera::new(pinhole(W, H, 90.0), EYE, [1.0, 0.0, 0.0, 0.0]);
    let frame = &r.render(&scene, &[camera]).expect("render")[0];
    let sun = Vector3::from(crate::shadow::LIGHT_DIR).normalize();
    let ambient = f64::from(crate::frame::AMBIENT);
    let expect =
        |rgb: [f32; 3], lambert: f64| rgb.map(|c| 255.0 * f64::from(c) * (ambient + (1.0 - ambient) * lambert));
    let wall = expect([0.8, 0.7, 0.6], (-sun.x).max(0.0));
    let ground = expect(scene.ground.expect("ground").rgb, sun.z);
    for (k, label, _) in clear_pixels(&camera) {
        let want = match label {
            WALL => wall,
            GROUND => ground,
            _ => continue,
        };
        for (got, want) in frame.rgb[3 * k..3 * k + 3].iter().zip(want) {
            assert!(
                (f64::from(*got) - want).abs() <= 1.0,
                "pixel {k} ({label}): {got} vs {want:.1}"
            );
        }
    }
}

/// Bad cameras and objects are typed errors naming the field; no cameras, no frames.
#[test]
fn bad_input_is_a_typed_error_naming_the_field() {
    for (w, h) in [(0, 48), (64, 0), (1 << 20, 48)] {
        match SensorRenderer::new(w, h, false) {
            Err(RenderError::InvalidSize { width, height, .. }) => assert_eq!((width, height), (w, h)),
            Err(RenderError::NoAdapter { .. }) if std::env::var("CI").as_deref() != Ok("true") => return,
            other => panic!("{w}x{h}: {other:?}"),
        }
    }
    let Some(mut r) = sensors(W, H) else { return };
    let scene = wall_scene(&mut r);
    assert_eq!(r.render(&scene, &[]).expect("no cameras"), vec![]);
    let good = SensorCamera::new(pinhole(W, H, 90.0), EYE, [1.0, 0.0, 0.0, 0.0]);
    let with = |f: fn(&mut SensorCamera)| {
        let mut c = good;
        f(&mut c);
        c
    };
    let cases: [(SensorCamera, &str); 14] = [
        (with(|c| c.pinhole.width_px = 32), "width_px"),
        (with(|c| c.pinhole.height_px = 49), "height_px"),
        (with(|c| c.pinhole.hfov_rad = 0.0), "hfov_rad"),
        (with(|c| c.pinhole.hfov_rad = std::f64::consts::PI), "hfov_rad"),
        (with(|c| c.pinhole.hfov_rad = f64::NAN), "hfov_rad"),
        (with(|c| c.pinhole.near_m = 0.0), "near_m"),
        (with(|c| c.pinhole.far_m = 0.01), "far_m"),
        (with(|c| c.pinhole.far_m = f64::INFINITY), "far_m"),
        (with(|c| c.eye_m[1] = f64::NAN), "eye_m"),
        (with(|c| c.eye_m[0] = 1e30), "eye_m"),
        (with(|c| c.pinhole.near_m = 1e-300), "near_m"),
        (with(|c| c.pinhole.far_m = 1e30), "far_m"),
        (with(|c| c.rotation_wxyz = [0.0; 4]), "rotation_wxyz"),
        (with(|c| c.rotation_wxyz[2] = f64::INFINITY), "rotation_wxyz"),
    ];
    for (camera, expected) in cases {
        match r.render(&scene, &[good, camera]) {
            Err(RenderError::InvalidSensorCamera { index: 1, field, .. }) => assert_eq!(field, expected),
            other => panic!("{expected}: {other:?}"),
        }
    }
    let mut bad = scene.clone();
    bad.objects[0].object.position_m[2] = f64::NAN;
    assert!(matches!(
        r.render(&bad, &[good]),
        Err(RenderError::InvalidSensorObject {
            index: 0,
            field: "position_m"
        })
    ));
    let mut other = sensors(W, H).expect("renderer");
    let mut unknown = wall_scene(&mut other);
    unknown.objects[0].object.mesh = other.add_mesh(MeshSource::Disc);
    assert!(matches!(
        r.render(&unknown, &[good]),
        Err(RenderError::UnknownMesh { index: 0, .. })
    ));
    // Still usable after the errors.
    assert_eq!(r.render(&scene, &[good]).expect("good").len(), 1);
}
