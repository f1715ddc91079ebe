//! The world the cameras of a vehicle see, built once from the run's scene description: the
//! ground, the obstacles (dynamic ones moved to their logged pose) and the vehicle itself, each
//! with its segmentation label.

use nalgebra::UnitQuaternion;

use crate::error::Error;
use quadsim_controllers::frames;

use crate::plant::ObstaclePose;
use crate::render::{MeshId, MeshSource, Object, SensorGround, SensorObject, SensorRenderer, SensorScene};
use crate::replay::frame::SKY_RGB;
use crate::replay::meshes::{AddMesh, Meshes};
use crate::replay::vehicle::Body;
use crate::runner::PeerPose;
use crate::scene::{Peer, SceneDescription};

/// The label of the sky (where nothing is hit).
pub const SKY_LABEL: u16 = 0;
/// The label of the ground.
pub const GROUND_LABEL: u16 = 1;
/// The label of the first obstacle; the others follow in scene order, then the vehicles.
pub const FIRST_OBSTACLE_LABEL: u16 = 2;
/// The ground's colour (RGB in 0..1).
const GROUND_RGB: [f32; 3] = [0.42, 0.47, 0.40];

/// Uploads each mesh to every renderer of a rig (one per image size), so that a mesh has the
/// same id in all of them and one scene serves them all.
struct Everywhere<'a> {
    first: &'a mut SensorRenderer,
    rest: &'a mut [SensorRenderer],
}

impl AddMesh for Everywhere<'_> {
    fn add_mesh(&mut self, source: MeshSource) -> MeshId {
        let id = self.first.add_mesh(source.clone());
        for r in self.rest.iter_mut() {
            // Every renderer is given the same meshes in the same order: the same ids.
            let other = r.add_mesh(source.clone());
            debug_assert_eq!(other, id);
        }
        id
    }
}

/// The scene of one vehicle's cameras, moved to each control instant.
pub(super) struct RigWorld {
    /// The scene of the latest frame: the obstacles (in scene order), then the vehicle.
    scene: SensorScene,
    /// The obstacles at their start pose.
    statics: Vec<Object>,
    /// Which obstacles move (in scene order).
    dynamic: Vec<bool>,
    body: Body,
    /// The vehicle's label and owner id.
    vehicle_label: u16,
    vehicle: u16,
    /// The other vehicles of a fleet: index, body, label.
    peers: Vec<(u16, Body, u16)>,
    /// Scratch for the body's parts.
    parts: Vec<Object>,
    /// Label to name: sky, ground, each obstacle, the vehicle.
    pub labels: Vec<(u16, String)>,
}

impl RigWorld {
    /// The world of `scene` for the cameras of vehicle `vehicle` (named `vehicle_name`), with
    /// the other vehicles of a fleet (`peers`: index, scene, name; empty for one vehicle), its
    /// meshes uploaded to every renderer of the rig (one, then the rest).
    pub fn new(
        (first, rest): (&mut SensorRenderer, &mut [SensorRenderer]),
        scene: &SceneDescription,
        (vehicle, vehicle_name): (u16, &str),
        peers: &[Peer<'_>],
    ) -> Result<Self, Error> {
        let mut up = Everywhere { first, rest };
        let meshes = Meshes::new(&mut up);
        let statics = meshes.statics(&scene.obstacles, &mut up)?;
        let body = Body::new(&mut up, &meshes, scene)?;
        let mut labels = vec![(SKY_LABEL, "sky".to_string()), (GROUND_LABEL, "ground".to_string())];
        let mut label = FIRST_OBSTACLE_LABEL;
        for (i, o) in scene.obstacles.iter().enumerate() {
            labels.push((label, o.display_name(i)));
            label = label.saturating_add(1);
        }
        let first_vehicle_label = label;
        let vehicle_label = label.saturating_add(vehicle);
        labels.push((vehicle_label, vehicle_name.to_string()));
        let mut peer_bodies = Vec::with_capacity(peers.len());
        for p in peers {
            let l = first_vehicle_label.saturating_add(p.vehicle);
            peer_bodies.push((p.vehicle, Body::new(&mut up, &meshes, p.scene)?, l));
            labels.push((l, p.name.to_string()));
        }
        labels.sort_by_key(|(l, _)| *l);
        Ok(Self {
            scene: SensorScene {
                objects: Vec::new(),
                ground: scene.ground.then_some(SensorGround {
                    label: GROUND_LABEL,
                    rgb: GROUND_RGB,
                }),
                sky_rgb: SKY_RGB,
            },
            statics,
            dynamic: scene.obstacles.iter().map(|o| o.dynamic).collect(),
            body,
            vehicle_label,
            vehicle,
            peers: peer_bodies,
            parts: Vec::new(),
            labels,
        })
    }

    /// The scene with the dynamic obstacles at `poses` (in scene order, fixed ones skipped:
    /// [`crate::plant::Plant::obstacle_poses`]), the vehicle at `p_m` with attitude `q_body`,
    /// and the other vehicles still in the world at theirs (`peers`).
    pub fn at(
        &mut self,
        (poses, peers): (&[ObstaclePose], &[PeerPose]),
        p_m: [f64; 3],
        q_body: &UnitQuaternion<f64>,
    ) -> &SensorScene {
        let objects = &mut self.scene.objects;
        objects.clear();
        let mut poses = poses.iter();
        for (i, o) in self.statics.iter().enumerate() {
            let mut o = *o;
            if self.dynamic[i]
                && let Some(pose) = poses.next()
                && pose.position_m.iter().chain(&pose.quaternion).all(|v| v.is_finite())
            {
                (o.position_m, o.rotation_wxyz) = (pose.position_m, pose.quaternion);
            }
            let label = FIRST_OBSTACLE_LABEL.saturating_add(i as u16);
            objects.push(SensorObject::new(o, label));
        }
        self.parts.clear();
        self.body.push(p_m, q_body, &mut self.parts);
        for part in &self.parts {
            objects.push(SensorObject {
                object: *part,
                label: self.vehicle_label,
                owner: Some(self.vehicle),
            });
        }
        for pose in peers {
            let Some((j, body, label)) = self.peers.iter().find(|(j, ..)| *j == pose.vehicle) else {
                continue;
            };
            if !pose.position_m.iter().chain(&pose.quaternion).all(|v| v.is_finite()) {
                continue;
            }
            self.parts.clear();
            body.push(
                pose.position_m,
                &frames::quat_from_wxyz(pose.quaternion),
                &mut self.parts,
            );
            for part in &self.parts {
                objects.push(SensorObject {
                    object: *part,
                    label: *label,
                    owner: Some(*j),
                });
            }
        }
        &self.scene
    }
}
