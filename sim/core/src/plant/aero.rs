//! Aerodynamics of the rigid and the fast plant: body drag, the per-rotor terms of RotorPy's
//! model and ground effect, resolved from the airframe file and `[plant.rigid.aero]`.
//!
//! Per rotor `i` at arm `r_i` (from the centre of mass, body frame) with unit axis `a_i` and
//! speed `w_i`, the hub's air-relative velocity is `v_i = v_air + Omega x r_i` (body frame; the
//! wind is one vector over the vehicle, so the local wind at each hub is the vehicle's), split
//! into `v_ax = (v_i . a_i)` and the in-plane `v_p = v_i - v_ax a_i`. Then (J. Folk, RotorPy
//! 3.0, `multirotor.py` `compute_body_wrench`, for a rotor along body z):
//!
//! - thrust `kf w^2 g(h_i) + k_h |v_p|^2` along `a_i` (translational lift `k_h`; `g` the
//!   ground effect at the hub's height `h_i`);
//! - rotor drag (H-force) and induced inflow at the hub: `-w (k_d v_p + k_z v_ax a_i)`;
//! - blade-flapping moment `-k_flap w (v_i x a_i)`;
//! - body (parasitic) drag at the centre of mass: RotorPy's `-|v_air| diag(c) v_air` with its
//!   `c_D`, or the collision box's `-0.5 rho Cd A_j |v_j| v_j` per body axis `j`.
//!
//! Rotor faults scale every rotor term with the rotor's effectiveness (a damaged propeller
//! moves less air). Ground effect (`GroundModel`): Cheeseman and Bennett's image-rotor formula
//! `1 / (1 - (R / 4 h)^2)` (I. C. Cheeseman, W. E. Bennett, "The effect of the ground on a
//! helicopter rotor in forward flight", ARC R&M 3021, 1955), or gym-pybullet-drones' fit
//! `1 + c (R / 4 h)^2` (after G. Shi et al., "Neural Lander", ICRA 2019) with its clip height.

use crate::airframe::{Airframe, GroundEffectSpec};
use crate::scenario::{AeroConfig, BodyDragModel, GroundEffectModel, RigidPlantConfig};

/// Cheeseman-Bennett is held below this height over the rotor radius (`h / R`), where the
/// formula (singular at `h = R / 4`) leaves its data; the thrust there is 4/3 of the free one.
pub const CHEESEMAN_BENNETT_MIN_HEIGHT_OVER_RADIUS: f64 = 0.5;

/// The per-rotor coefficients of RotorPy's model (all zero: the plain `kf w^2` rotor).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RotorAero {
    /// Rotor drag `k_d`, kg/rad.
    pub rotor_drag_kg_rad: f64,
    /// Induced inflow `k_z`, kg/rad.
    pub induced_inflow_kg_rad: f64,
    /// Translational lift `k_h`, kg/m.
    pub translational_lift_kg_m: f64,
    /// Blade flapping `k_flap`, kg m/rad.
    pub flapping_kg_m_rad: f64,
}

impl RotorAero {
    /// True when every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }
}

/// A resolved ground-effect model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GroundModel {
    /// No ground effect.
    None,
    /// Cheeseman and Bennett, held below `CHEESEMAN_BENNETT_MIN_HEIGHT_OVER_RADIUS R`.
    CheesemanBennett,
    /// gym-pybullet-drones' `1 + coeff (R / 4 h)^2`, `h` held at
    /// `R / 4 sqrt(15 coeff / 4)` (its `GND_EFF_H_CLIP`: at most 4/15 more thrust).
    Empirical {
        /// Fitted coefficient, dimensionless.
        coeff: f64,
    },
}

impl GroundModel {
    /// Thrust in ground effect over thrust out of it, for a rotor of radius `radius_m` whose
    /// hub is `height_m` above the ground (m); 1 for [`GroundModel::None`] or a hub below it.
    pub fn thrust_ratio(&self, radius_m: f64, height_m: f64) -> f64 {
        if height_m.is_nan() || height_m <= 0.0 {
            return 1.0;
        }
        match *self {
            GroundModel::None => 1.0,
            GroundModel::CheesemanBennett => {
                let h = height_m.max(CHEESEMAN_BENNETT_MIN_HEIGHT_OVER_RADIUS * radius_m);
                let x = radius_m / (4.0 * h);
                1.0 / (1.0 - x * x)
            }
            GroundModel::Empirical { coeff } => {
                let clip = 0.25 * radius_m * (15.0 * coeff / 4.0).sqrt();
                let x = radius_m / (4.0 * height_m.max(clip));
                1.0 + coeff * x * x
            }
        }
    }
}

impl std::fmt::Display for GroundModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GroundModel::None => write!(f, "none"),
            GroundModel::CheesemanBennett => write!(f, "cheeseman_bennett"),
            GroundModel::Empirical { coeff } => write!(f, "empirical (coefficient {coeff})"),
        }
    }
}

/// Where each aerodynamic term of a plant came from: the scenario, the airframe file, or the
/// default (a guess); one line per term, for `quadsim check`.
pub type Provenance = Vec<String>;

/// The aerodynamics a plant flies with.
#[derive(Debug, Clone, PartialEq)]
pub struct Aero {
    /// Body drag per body axis, N/(m/s)^2.
    pub body_drag_n_s2_m2: [f64; 3],
    /// The box's form `-c_j |v_j| v_j` (true) or RotorPy's `-|v| c_j v_j` (false).
    pub box_drag: bool,
    /// Per-rotor terms.
    pub rotor: RotorAero,
    /// Ground effect.
    pub ground: GroundModel,
    /// Rotor radii, m (ground effect), one per rotor (0 when unknown and unused).
    pub radii_m: Vec<f64>,
    /// Whether there is a ground at z = 0 for the ground effect.
    pub ground_plane: bool,
    /// Where each term came from.
    pub provenance: Provenance,
}

/// The aerodynamics cannot be resolved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AeroError {
    /// A ground-effect model is asked for and a rotor's radius is not known.
    #[error(
        "plant.rigid.aero.ground_effect: rotor {rotor} has no radius (give `radius` in the airframe's \
         <quadsim_rotor>, `prop_radius` in gym-pybullet-drones' <properties>, or \
         plant.rigid.aero.rotor_radius_m)"
    )]
    NoRadius {
        /// The rotor's name.
        rotor: String,
    },
    /// The empirical model is asked for without its coefficient.
    #[error(
        "plant.rigid.aero.ground_effect = \"empirical\" needs plant.rigid.aero.ground_effect_coeff \
         (the airframe file gives none)"
    )]
    NoCoefficient,
}

/// One term's value: the scenario's, else the airframe's, else `default`, with where it came from.
fn pick(
    name: &str,
    unit: &str,
    scenario: Option<f64>,
    airframe: Option<f64>,
    default: f64,
    out: &mut Provenance,
) -> f64 {
    let (v, from) = match (scenario, airframe) {
        (Some(v), _) => (v, "scenario"),
        (None, Some(v)) => (v, "airframe file"),
        (None, None) => (default, "default (off)"),
    };
    let shown = if v == 0.0 { "0".to_string() } else { format!("{v:e}") };
    out.push(format!("{name} = {shown} {unit} ({from})"));
    v
}

impl Aero {
    /// Resolves the aerodynamics of `af` under `cfg` (`[plant.rigid]`): every key of
    /// `[plant.rigid.aero]` overrides the airframe file's value; what neither gives is off,
    /// except the body drag, which is the collision box's (`drag_coefficient`, `drag_area_m2`)
    /// when the airframe gives no aerodynamics at all (`body_drag = "auto"`).
    /// `box_half_extents_m` are the collision box's half extents (m).
    pub fn resolve(af: &Airframe, cfg: &RigidPlantConfig, box_half_extents_m: [f64; 3]) -> Result<Self, AeroError> {
        let a: &AeroConfig = &cfg.aero;
        let file = &af.aero;
        let mut prov = Provenance::new();
        let box_coeffs = || {
            let e = box_half_extents_m;
            let area = cfg
                .drag_area_m2
                .unwrap_or([4.0 * e[1] * e[2], 4.0 * e[0] * e[2], 4.0 * e[0] * e[1]]);
            area.map(|s| 0.5 * cfg.air_density_kg_m3 * cfg.drag_coefficient * s)
        };
        let coefficients = |prov: &mut Provenance| match (a.body_drag_n_s2_m2, file.body_drag_n_s2_m2) {
            (Some(c), _) => {
                prov.push(format!("body drag = {c:?} N/(m/s)^2 (scenario)"));
                c
            }
            (None, Some(c)) => {
                prov.push(format!("body drag = {c:?} N/(m/s)^2 (airframe file)"));
                c
            }
            (None, None) => {
                prov.push("body drag = 0 (the airframe file gives none)".to_string());
                [0.0; 3]
            }
        };
        // `auto` is the file's coefficients when it gives any aerodynamics, else the box.
        let own = file.any() || a.body_drag_n_s2_m2.is_some();
        let model = match a.body_drag {
            BodyDragModel::Auto if own => BodyDragModel::Coefficients,
            BodyDragModel::Auto => BodyDragModel::Box,
            m => m,
        };
        let box_drag = model == BodyDragModel::Box;
        let body_drag_n_s2_m2 = match model {
            BodyDragModel::Box => {
                let c = box_coeffs();
                let why = if a.body_drag == BodyDragModel::Auto {
                    "; the airframe file gives no aerodynamics"
                } else {
                    ""
                };
                prov.push(format!(
                    "body drag = {c:?} N/(m/s)^2 (collision box, Cd = {}: a guess{why})",
                    cfg.drag_coefficient
                ));
                c
            }
            BodyDragModel::None => {
                prov.push("body drag = 0 (scenario: none)".to_string());
                [0.0; 3]
            }
            BodyDragModel::Coefficients | BodyDragModel::Auto => coefficients(&mut prov),
        };
        let rotor = RotorAero {
            rotor_drag_kg_rad: pick(
                "rotor drag k_d",
                "kg/rad",
                a.rotor_drag_kg_rad,
                file.rotor_drag_kg_rad,
                0.0,
                &mut prov,
            ),
            induced_inflow_kg_rad: pick(
                "induced inflow k_z",
                "kg/rad",
                a.induced_inflow_kg_rad,
                file.induced_inflow_kg_rad,
                0.0,
                &mut prov,
            ),
            translational_lift_kg_m: pick(
                "translational lift k_h",
                "kg/m",
                a.translational_lift_kg_m,
                file.translational_lift_kg_m,
                0.0,
                &mut prov,
            ),
            flapping_kg_m_rad: pick(
                "blade flapping k_flap",
                "kg m/rad",
                a.flapping_kg_m_rad,
                file.flapping_kg_m_rad,
                0.0,
                &mut prov,
            ),
        };
        let ground = match (a.ground_effect, file.ground_effect) {
            (GroundEffectModel::None, _) | (GroundEffectModel::Auto, None) => GroundModel::None,
            (GroundEffectModel::CheesemanBennett, _)
            | (GroundEffectModel::Auto, Some(GroundEffectSpec::CheesemanBennett)) => GroundModel::CheesemanBennett,
            (GroundEffectModel::Auto, Some(GroundEffectSpec::Empirical { coeff })) => GroundModel::Empirical {
                coeff: a.ground_effect_coeff.unwrap_or(coeff),
            },
            (GroundEffectModel::Empirical, spec) => {
                let file_coeff = match spec {
                    Some(GroundEffectSpec::Empirical { coeff }) => Some(coeff),
                    _ => None,
                };
                GroundModel::Empirical {
                    coeff: a.ground_effect_coeff.or(file_coeff).ok_or(AeroError::NoCoefficient)?,
                }
            }
        };
        let radii_m = af
            .rotors
            .iter()
            .map(|r| match (a.rotor_radius_m, r.radius_m) {
                (Some(v), _) | (None, Some(v)) => Ok(v),
                (None, None) if ground == GroundModel::None => Ok(0.0),
                (None, None) => Err(AeroError::NoRadius { rotor: r.name.clone() }),
            })
            .collect::<Result<Vec<f64>, AeroError>>()?;
        let from = match (a.ground_effect, file.ground_effect) {
            (GroundEffectModel::Auto, Some(_)) => "airframe file",
            (GroundEffectModel::Auto, None) => "default: the airframe file names no model",
            _ => "scenario",
        };
        prov.push(format!("ground effect = {ground} ({from})"));
        Ok(Self {
            body_drag_n_s2_m2,
            box_drag,
            rotor,
            ground,
            radii_m,
            ground_plane: cfg.ground,
            provenance: prov,
        })
    }
}
