//! The airframe description: rigid body, rotors and geometry, in SI units and body axes
//! (x forward, y left, z up; origin at the base link frame).

use std::path::PathBuf;

/// A rigid airframe with its rotors, read from a URDF file by [`super::load`].
#[derive(Debug, Clone, PartialEq)]
pub struct Airframe {
    /// The `<robot name>`.
    pub name: String,
    /// Mass of the base link, kg (links attached to it carry no mass in the supported files:
    /// only the base link's `<inertial>` is used).
    pub mass_kg: f64,
    /// Centre of mass in the base link frame (the base link's `<inertial><origin xyz>`), m.
    pub com_m: [f64; 3],
    /// Full inertia tensor about the centre of mass, body axes, kg m^2 (symmetric positive
    /// definite). The `<inertial><origin rpy>` rotation, if any, is applied.
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// The rotors, in the file's order (see `urdf/README.md`).
    pub rotors: Vec<Rotor>,
    /// Collision shapes of the base link, in the base link frame.
    pub collision: Vec<Collision>,
    /// Visual shapes of the base link, in the base link frame.
    pub visuals: Vec<Visual>,
    /// Aerodynamic coefficients the file gives (`<quadsim_aero>`, or gym-pybullet-drones'
    /// `drag_coeff_*` and `gnd_eff_coeff`); all `None` when it gives none.
    pub aero: AirframeAero,
    /// What the loader noticed and did not use, or replaced (a visual mesh it cannot find, a
    /// gym-pybullet-drones `arm` that disagrees with the rotor positions, `<properties>`
    /// attributes quadsim does not model): warnings for `quadsim check` and `gains`, each a
    /// sentence naming the element and attribute.
    pub notes: Vec<String>,
}

impl Airframe {
    /// Standard gravity used for weight-derived quantities (hover and maximum speeds), m/s^2.
    /// It is gym-pybullet-drones' value, so that its `thrust2weight` gives its maximum speed.
    pub const GRAVITY_M_S2: f64 = 9.8;

    /// Rotor speed at which all rotors together carry the weight, rad/s (equal rotors assumed:
    /// the mean thrust coefficient is used, thrust axes assumed vertical).
    pub fn hover_speed_rad_s(&self) -> f64 {
        let n = self.rotors.len().max(1) as f64;
        let kf = self.rotors.iter().map(|r| r.thrust_coeff_n_s2).sum::<f64>() / n;
        (self.mass_kg * Self::GRAVITY_M_S2 / (n * kf)).sqrt()
    }
}

/// Spin direction of a propeller, seen from above (from +z of its thrust axis, looking down).
///
/// Convention: a [`Spin::Ccw`] propeller turns counter-clockwise seen from above, i.e. its angular
/// velocity is `+w axis`; the air's drag on it makes it exert the opposite (clockwise) reaction
/// torque on the body: `-torque_coeff w^2 axis`. A [`Spin::Cw`] propeller exerts
/// `+torque_coeff w^2 axis`. See [`Spin::reaction_sign`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spin {
    /// Counter-clockwise seen from above; reaction torque on the body along `-axis`.
    Ccw,
    /// Clockwise seen from above; reaction torque on the body along `+axis`.
    Cw,
}

impl Spin {
    /// Sign of the drag (reaction) torque the rotor exerts on the body along its axis:
    /// -1 for [`Spin::Ccw`], +1 for [`Spin::Cw`].
    pub fn reaction_sign(self) -> f64 {
        match self {
            Spin::Ccw => -1.0,
            Spin::Cw => 1.0,
        }
    }

    /// Sign of the propeller's angular velocity along its axis: +1 for CCW, -1 for CW.
    pub fn rotation_sign(self) -> f64 {
        -self.reaction_sign()
    }
}

/// One rotor (motor + propeller). Thrust `thrust_coeff_n_s2 w^2` along `axis`, reaction torque
/// `spin.reaction_sign() torque_coeff_nm_s2 w^2` along `axis`, with `w` in rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Name (the `quadsim_rotor` name, or the gym-pybullet-drones link name `propN_link`).
    pub name: String,
    /// Rotor hub position in the body frame, relative to the base link origin, m.
    pub position_m: [f64; 3],
    /// Unit thrust axis in the body frame.
    pub axis: [f64; 3],
    /// Spin direction.
    pub spin: Spin,
    /// Thrust coefficient, N per (rad/s)^2.
    pub thrust_coeff_n_s2: f64,
    /// Drag-torque coefficient, N m per (rad/s)^2.
    pub torque_coeff_nm_s2: f64,
    /// First-order motor time constant while the rotor speeds up, s.
    pub time_constant_s: f64,
    /// First-order motor time constant while the rotor slows down, s (RotorS has the two
    /// distinct; equal to [`Rotor::time_constant_s`] when the file gives one only).
    pub time_constant_down_s: f64,
    /// Minimum rotor speed, rad/s.
    pub min_speed_rad_s: f64,
    /// Maximum rotor speed, rad/s.
    pub max_speed_rad_s: f64,
    /// Rotor (motor + propeller) inertia about its axis, kg m^2.
    pub inertia_kg_m2: f64,
    /// Propeller radius, m, when the file gives one (ground effect needs it).
    pub radius_m: Option<f64>,
}

impl Rotor {
    /// Thrust at the maximum speed, N.
    pub fn max_thrust_n(&self) -> f64 {
        self.thrust_coeff_n_s2 * self.max_speed_rad_s * self.max_speed_rad_s
    }
}

/// The aerodynamic coefficients an airframe file may carry, in RotorPy's model (J. Folk et al.,
/// RotorPy, 2023; `docs/aerodynamics.md`): each `None` when the file does not give it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AirframeAero {
    /// Parasitic (body) drag coefficients along body x, y, z, N/(m/s)^2: `-|v| diag(c) v` at
    /// the centre of mass (RotorPy's `c_Dx`, `c_Dy`, `c_Dz`).
    pub body_drag_n_s2_m2: Option<[f64; 3]>,
    /// Rotor drag (H-force) coefficient, N/(rad/s)/(m/s) = kg/rad: `-k_d w v_inplane` at each
    /// hub (RotorPy's `k_d`; gym-pybullet-drones' `drag_coeff_xy`).
    pub rotor_drag_kg_rad: Option<f64>,
    /// Induced-inflow coefficient, kg/rad: `-k_z w v_axial` along each rotor axis (RotorPy's
    /// `k_z`; gym-pybullet-drones' `drag_coeff_z`).
    pub induced_inflow_kg_rad: Option<f64>,
    /// Translational-lift coefficient, N/(m/s)^2 = kg/m: `+k_h |v_inplane|^2` of thrust
    /// (RotorPy's `k_h`).
    pub translational_lift_kg_m: Option<f64>,
    /// Blade-flapping moment coefficient, N m/(rad/s)/(m/s) = kg m/rad: `-k_flap w (v x axis)`
    /// (RotorPy's `k_flap`).
    pub flapping_kg_m_rad: Option<f64>,
    /// The ground-effect model the file names, with its coefficient.
    pub ground_effect: Option<GroundEffectSpec>,
    /// gym-pybullet-drones' downwash coefficients `dw_coeff_1` (N), `dw_coeff_2`
    /// (dimensionless), `dw_coeff_3` (m), when the file gives all three: flown between vehicles
    /// only by `world.downwash.model = "gym_pybullet_drones"` ([`crate::plant::downwash`]).
    pub gym_downwash: Option<[f64; 3]>,
}

impl AirframeAero {
    /// True when the file gives any aerodynamic coefficient.
    pub fn any(&self) -> bool {
        self.body_drag_n_s2_m2.is_some()
            || self.rotor_drag_kg_rad.is_some()
            || self.induced_inflow_kg_rad.is_some()
            || self.translational_lift_kg_m.is_some()
            || self.flapping_kg_m_rad.is_some()
            || self.ground_effect.is_some()
    }
}

/// A ground-effect model named by an airframe file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GroundEffectSpec {
    /// I. Cheeseman and W. Bennett (1955): `T / T_inf = 1 / (1 - (R / 4 z)^2)`.
    CheesemanBennett,
    /// gym-pybullet-drones' fit (after G. Shi et al., Neural Lander, 2019): extra thrust
    /// `coeff kf w^2 (R / 4 z)^2`, with `z` held at its clip height.
    Empirical {
        /// The fitted coefficient (gym-pybullet-drones' `gnd_eff_coeff`), dimensionless.
        coeff: f64,
    },
}

/// A placement in the link frame: translation, then roll-pitch-yaw (fixed axes x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Translation, m.
    pub xyz_m: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub rpy_rad: [f64; 3],
}

/// A geometric primitive, centred on its pose (URDF conventions: cylinders along local z).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Box with full side lengths, m.
    Box {
        /// Side lengths along x, y, z, m.
        size_m: [f64; 3],
    },
    /// Cylinder along local z.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// Capsule along local z (a URDF extension `urdf-rs` accepts).
    Capsule {
        /// Radius, m.
        radius_m: f64,
        /// Length of the cylindrical part, m.
        length_m: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius, m.
        radius_m: f64,
    },
    /// Triangle mesh file.
    Mesh {
        /// The mesh file, resolved relative to the URDF file's folder (it exists).
        path: PathBuf,
        /// Scale along x, y, z (1 when not given).
        scale: [f64; 3],
    },
}

/// A collision shape placed in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// The shape.
    pub shape: Shape,
    /// Its placement.
    pub pose: Pose,
}

/// A visual shape placed in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    /// The shape.
    pub shape: Shape,
    /// Its placement.
    pub pose: Pose,
    /// Material colour, red green blue alpha in 0..1, when the file gives one.
    pub rgba: Option<[f64; 4]>,
}
