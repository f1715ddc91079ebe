//! Loading a URDF file: XML check, `urdf-rs` parse, base link, inertial and geometry. The rotors
//! come from a second pass over the XML (`super::rotors`), since `urdf-rs` drops unknown elements.

use std::path::Path;

use nalgebra::Matrix3;
use quadsim_controllers::frames;

use super::error::AirframeError;
use super::model::{Airframe, Collision, Pose, Shape, Visual};
use super::rotors;
use crate::check;

/// Loads the airframe described by the URDF file at `path`.
///
/// The base link is the root of the link tree (the link that is no joint's child); its
/// `<inertial>` gives the mass, centre of mass and inertia (other links' inertials are ignored:
/// the supported files put zero mass in the rotor links). Its collision and visual elements give
/// the geometry; mesh paths are resolved relative to the file's folder. Rotors come from
/// `<quadsim_rotor>` elements or gym-pybullet-drones' `<properties>` (see `urdf/README.md`).
///
/// The file must be a regular file of at most [`crate::limits::MAX_URDF_BYTES`].
pub fn load(path: &Path) -> Result<Airframe, AirframeError> {
    let text = crate::files::read_text(path, crate::limits::MAX_URDF_BYTES).map_err(|source| AirframeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_str(&text, path)
}

/// Loads an airframe from URDF text; `path` names the file in errors and is the base for
/// relative mesh paths (its folder).
pub fn load_str(text: &str, path: &Path) -> Result<Airframe, AirframeError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| AirframeError::Xml {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    // urdf-rs parses recursively: a hostile nesting depth would overflow the stack.
    let depth = xml_depth(&doc);
    if depth > crate::limits::MAX_XML_DEPTH {
        return Err(AirframeError::Xml {
            path: path.to_path_buf(),
            message: format!(
                "elements nested {depth} deep; at most {} levels are read",
                crate::limits::MAX_XML_DEPTH
            ),
        });
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| AirframeError::Urdf {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let base = base_link(&robot, path)?;
    let link_el = format!("link `{}`", base.name);

    let inertial = &base.inertial;
    let mass_kg = finite(path, &link_el, "<inertial><mass value>", inertial.mass.value)?;
    if !(mass_kg > 0.0 && mass_kg <= crate::limits::MAX_MASS_KG) {
        return Err(AirframeError::Mass {
            path: path.to_path_buf(),
            link: base.name.clone(),
            value: mass_kg,
        });
    }
    let origin = pose(path, &link_el, "<inertial><origin>", &inertial.origin)?;
    let inertia_kg_m2 = inertia(path, &base.name, &inertial.inertia, &origin)?;

    let base_dir = path.parent().unwrap_or_else(|| Path::new(""));
    let mut collision = Vec::new();
    for c in &base.collision {
        collision.push(Collision {
            shape: shape(path, base_dir, &base.name, &c.geometry)?,
            pose: pose(path, &link_el, "<collision><origin>", &c.origin)?,
        });
    }
    let mut visuals = Vec::new();
    let mut notes = Vec::new();
    for v in &base.visual {
        let rgba = match v.material.as_ref().and_then(|m| m.color.as_ref()) {
            Some(c) => Some(vec_n(path, &link_el, "<visual><material><color rgba>", c.rgba.0)?),
            None => None,
        };
        // A visual mesh that cannot be found only changes the picture: the renderer draws a box
        // the size of the rotor layout (with the arms it always adds) instead, and says so.
        let shape = match shape(path, base_dir, &base.name, &v.geometry) {
            Err(AirframeError::Mesh { filename, reason, .. }) => {
                notes.push(format!(
                    "link `{}` <visual><mesh filename=\"{filename}\">: {reason}; the body is drawn as a box with arms instead",
                    base.name
                ));
                Shape::Mesh {
                    path: base_dir.join(&filename),
                    scale: [1.0; 3],
                }
            }
            other => other?,
        };
        visuals.push(Visual {
            shape,
            pose: pose(path, &link_el, "<visual><origin>", &v.origin)?,
            rgba,
        });
    }

    let (rotors, aero) = rotors::read(&doc, &robot, path, mass_kg, inertia_kg_m2[2][2], &mut notes)?;
    // Each note once (two visuals of one missing mesh say it once).
    let mut seen = std::collections::HashSet::new();
    notes.retain(|n| seen.insert(n.clone()));
    Ok(Airframe {
        name: robot.name.clone(),
        mass_kg,
        com_m: origin.xyz_m,
        inertia_kg_m2,
        rotors,
        collision,
        visuals,
        aero,
        notes,
    })
}

/// The deepest nesting of elements, computed without recursion (roxmltree stores the nodes in
/// document order, parents first).
fn xml_depth(doc: &roxmltree::Document) -> usize {
    let mut depth = vec![0usize; doc.descendants().count() + 1];
    let mut deepest = 0;
    for node in doc.descendants() {
        let d = node.parent().map_or(0, |p| depth[p.id().get_usize()] + 1);
        depth[node.id().get_usize()] = d;
        deepest = deepest.max(d);
    }
    deepest
}

/// The root link: the one link that is no joint's child.
fn base_link<'a>(robot: &'a urdf_rs::Robot, path: &Path) -> Result<&'a urdf_rs::Link, AirframeError> {
    let roots: Vec<&urdf_rs::Link> = robot
        .links
        .iter()
        .filter(|l| !robot.joints.iter().any(|j| j.child.link == l.name))
        .collect();
    match roots.as_slice() {
        [one] => Ok(one),
        [] => Err(AirframeError::BaseLink {
            path: path.to_path_buf(),
            reason: if robot.links.is_empty() {
                "the file has no <link>".to_string()
            } else {
                "every link is some joint's child (the joints form a cycle)".to_string()
            },
        }),
        many => Err(AirframeError::BaseLink {
            path: path.to_path_buf(),
            reason: format!(
                "several root links (no joint's child): {}",
                many.iter()
                    .map(|l| format!("`{}`", l.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// The inertia tensor in body axes (rotated by the inertial origin's rpy), checked symmetric
/// positive definite by a Cholesky factorisation.
fn inertia(path: &Path, link: &str, i: &urdf_rs::Inertia, origin: &Pose) -> Result<[[f64; 3]; 3], AirframeError> {
    let el = format!("link `{link}` <inertial><inertia>");
    for (name, v) in [
        ("ixx", i.ixx),
        ("ixy", i.ixy),
        ("ixz", i.ixz),
        ("iyy", i.iyy),
        ("iyz", i.iyz),
        ("izz", i.izz),
    ] {
        finite(path, &el, name, v)?;
    }
    let local = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    let rot = frames::rotation_from_euler_zyx(origin.rpy_rad).into_inner();
    let body = rot * local * rot.transpose();
    let body = (body + body.transpose()) * 0.5;
    if body.cholesky().is_none() {
        return Err(AirframeError::Inertia {
            path: path.to_path_buf(),
            link: link.to_string(),
            reason: format!(
                "tensor is not positive definite (ixx={} ixy={} ixz={} iyy={} iyz={} izz={} kg m^2)",
                i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
            ),
        });
    }
    let mut out = [[0.0; 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = body[(r, c)];
        }
    }
    Ok(out)
}

fn shape(path: &Path, base_dir: &Path, link: &str, g: &urdf_rs::Geometry) -> Result<Shape, AirframeError> {
    let el = format!("link `{link}` <geometry>");
    Ok(match g {
        urdf_rs::Geometry::Box { size } => {
            let size_m = vec_n(path, &el, "<box size>", size.0)?;
            for v in size_m {
                size_value(path, &el, "<box size>", v)?;
            }
            Shape::Box { size_m }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius_m: size_value(path, &el, "<cylinder radius>", *radius)?,
            length_m: size_value(path, &el, "<cylinder length>", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius_m: size_value(path, &el, "<capsule radius>", *radius)?,
            length_m: check(path, &el, "<capsule length>", *length, |k, v| {
                check::non_negative_at_most(k, v, crate::limits::MAX_SIZE_M, "m")
            })?,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
            radius_m: size_value(path, &el, "<sphere radius>", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let mesh_err = |reason: String| AirframeError::Mesh {
                path: path.to_path_buf(),
                link: link.to_string(),
                filename: filename.clone(),
                reason,
            };
            if filename.contains("://") {
                return Err(mesh_err(
                    "URLs (package://, file://, ...) are not supported: give a path relative to \
                     the URDF file"
                        .to_string(),
                ));
            }
            let resolved = base_dir.join(filename);
            if let Err(e) = crate::files::check_regular(&resolved, crate::limits::MAX_MESH_BYTES) {
                return Err(mesh_err(if e.kind() == std::io::ErrorKind::NotFound {
                    format!("no such file {}", resolved.display())
                } else {
                    format!("{}: {e}", resolved.display())
                }));
            }
            let scale = match scale {
                Some(s) => vec_n(path, &el, "<mesh scale>", s.0)?,
                None => [1.0; 3],
            };
            for v in scale {
                check(path, &el, "<mesh scale>", v, |k, v| {
                    check::positive_at_most(k, v, crate::limits::MAX_MESH_SCALE, "")
                })?;
            }
            Shape::Mesh { path: resolved, scale }
        }
    })
}

fn pose(path: &Path, el: &str, what: &str, p: &urdf_rs::Pose) -> Result<Pose, AirframeError> {
    Ok(Pose {
        xyz_m: vec_n(path, el, &format!("{what} xyz"), p.xyz.0)?,
        rpy_rad: vec_n(path, el, &format!("{what} rpy"), p.rpy.0)?,
    })
}

fn vec_n<const N: usize>(path: &Path, el: &str, attr: &str, v: [f64; N]) -> Result<[f64; N], AirframeError> {
    for x in v {
        finite(path, el, attr, x)?;
    }
    Ok(v)
}

/// `v` if `rule` (a [`crate::check`] function, given the attribute as its key) accepts it, else
/// a [`AirframeError::Value`] naming the element and attribute.
pub(super) fn check(
    path: &Path,
    el: &str,
    attr: &str,
    v: f64,
    rule: impl Fn(&str, f64) -> check::Checked,
) -> Result<f64, AirframeError> {
    rule(attr, v).map_err(|e| AirframeError::Value {
        path: path.to_path_buf(),
        element: el.to_string(),
        attribute: attr.to_string(),
        reason: e.reason,
    })?;
    Ok(v)
}

/// A size of a collision or visual shape: positive, at most [`crate::limits::MAX_SIZE_M`] (a
/// negative cylinder radius would trip an assertion in the physics engine).
fn size_value(path: &Path, el: &str, attr: &str, v: f64) -> Result<f64, AirframeError> {
    check(path, el, attr, v, |k, v| {
        check::positive_at_most(k, v, crate::limits::MAX_SIZE_M, "m")
    })
}

/// `v` if finite, else a [`AirframeError::Value`] naming the element and attribute.
pub(super) fn finite(path: &Path, el: &str, attr: &str, v: f64) -> Result<f64, AirframeError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(AirframeError::Value {
            path: path.to_path_buf(),
            element: el.to_string(),
            attribute: attr.to_string(),
            reason: format!("not a finite number ({v})"),
        })
    }
}
