//! Documented upper bounds on the inputs, checked by `quadsim check` and `quadsim run` before
//! anything is simulated (README, "Limits"). They keep a hostile or mistyped file from running
//! for years, exhausting memory or feeding the physics engine numbers it cannot integrate; each
//! is far above any vehicle or world the simulator is meant for.

/// Physics ticks of one run (duration x physics rate on the rigid plant, duration x control
/// rate on the paper plant): 1e8 is 27.8 h of simulated time at 1 kHz.
pub const MAX_TICKS: f64 = 1e8;

/// Control and physics rates, Hz (a tick of 1 us).
pub const MAX_RATE_HZ: f64 = 1e6;

/// Lowest control and physics rate, Hz (a step of 1 s); with [`MAX_TICKS`] it bounds the
/// duration of a run, and so the frames of its video.
pub const MIN_RATE_HZ: f64 = 1.0;

/// The longest run the bounds above allow, s ([`MAX_TICKS`] at [`MIN_RATE_HZ`]); a bound for
/// durations such as `metrics.pre_fault_s`.
pub const MAX_DURATION_S: f64 = MAX_TICKS / MIN_RATE_HZ;

/// Wind speed, m/s: constant wind and gust peaks (vector magnitude), Dryden intensities, the
/// wind at 6 m and the airspeed. The strongest measured surface gust is 113 m/s.
pub const MAX_WIND_SPEED_M_S: f64 = 150.0;

/// Air density, kg/m^3 (sea level: 1.225; the surface of Venus: about 65).
pub const MAX_AIR_DENSITY_KG_M3: f64 = 100.0;

/// Density of a dynamic obstacle, kg/m^3 (osmium, the densest element: 22,590).
pub const MAX_SOLID_DENSITY_KG_M3: f64 = 25_000.0;

/// A size (edge, radius, length) of an obstacle or of an airframe's collision shape, m.
pub const MAX_SIZE_M: f64 = 1e4;

/// Mesh scale factor (per axis).
pub const MAX_MESH_SCALE: f64 = 1e4;

/// Magnitude of a coordinate: positions, world bounds, waypoints, m.
pub const MAX_COORDINATE_M: f64 = 1e6;

/// Initial speed of the vehicle, m/s.
pub const MAX_SPEED_M_S: f64 = 1e3;

/// Mass of a vehicle (`[vehicle]` or a URDF base link), kg.
pub const MAX_MASS_KG: f64 = 1e4;

/// Gravity, m/s^2 (Jupiter: 24.8).
pub const MAX_GRAVITY_M_S2: f64 = 100.0;

/// Friction coefficients (ground, obstacles); real pairs are below about 2.
pub const MAX_FRICTION: f64 = 100.0;

/// Restitution coefficients: above 1 a bounce would create energy.
pub const MAX_RESTITUTION: f64 = 1.0;

/// Body drag coefficient Cd (a flat plate: about 2).
pub const MAX_DRAG_COEFFICIENT: f64 = 100.0;

/// Body drag area, m^2.
pub const MAX_DRAG_AREA_M2: f64 = 1e4;

/// Body drag coefficient per axis (RotorPy's `c_D`), N/(m/s)^2.
pub const MAX_BODY_DRAG_N_S2_M2: f64 = 1e3;

/// A rotor aerodynamic coefficient (rotor drag, inflow, translational lift, flapping), in its
/// SI unit (the Crazyflie's are about 1e-6).
pub const MAX_ROTOR_AERO_COEFF: f64 = 10.0;

/// The empirical ground-effect coefficient, dimensionless (gym-pybullet-drones' cf2x: 11.4).
pub const MAX_GROUND_EFFECT_COEFF: f64 = 1e3;

/// A motor time constant, s.
pub const MAX_MOTOR_TIME_CONSTANT_S: f64 = 10.0;

/// A rotor's inertia about its axis, kg m^2.
pub const MAX_ROTOR_INERTIA_KG_M2: f64 = 1e3;

/// Cells in series of a battery pack (the largest multirotor packs are 14S to 24S).
pub const MAX_BATTERY_CELLS: u32 = 32;

/// Capacity of a battery pack, mAh (10,000 Ah).
pub const MAX_BATTERY_CAPACITY_MAH: f64 = 1e7;

/// Internal resistance of a battery pack, ohm (a small LiPo pack: about 0.01 to 0.1).
pub const MAX_BATTERY_RESISTANCE_OHM: f64 = 100.0;

/// A cell voltage, V (lithium cells: at most 4.35 V).
pub const MAX_CELL_V: f64 = 10.0;

/// Rotors of one airframe.
pub const MAX_ROTORS: usize = 64;

/// Longest control latency (`latency.*_steps`, and their sum with the jitter), control steps:
/// 25 s at 400 Hz; a delay line holds one command per step of it.
pub const MAX_LATENCY_STEPS: u32 = 10_000;

/// Size of a scenario file, bytes (the built-in ones are below 4 KiB).
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;
/// Size of a URDF file, bytes.
pub const MAX_URDF_BYTES: u64 = 16 << 20;
/// Size of a mesh file (OBJ, STL), bytes.
pub const MAX_MESH_BYTES: u64 = 256 << 20;
/// Size of a run folder's `log.csv` read by `quadsim render`, bytes.
pub const MAX_LOG_BYTES: u64 = 4 << 30;
/// Size of a run folder's `scene.json`, bytes.
pub const MAX_SCENE_BYTES: u64 = 64 << 20;
/// Size of a run folder's `summary.json` read by `quadsim render` for its status, bytes.
pub const MAX_SUMMARY_BYTES: u64 = 1 << 20;
/// Largest campaign description (`campaign.json`: the expanded runs of a campaign) read, bytes.
pub const MAX_CAMPAIGN_JSON_BYTES: u64 = 512 << 20;

/// Segments of a `--set` key (`a.b.c` has 3), and nesting of arrays and tables in a value.
pub const MAX_KEY_DEPTH: usize = 32;
/// Length of a `--set` argument, bytes.
pub const MAX_OVERRIDE_BYTES: usize = 64 << 10;

/// Nesting depth of XML elements in a URDF (real files nest about 5 deep).
pub const MAX_XML_DEPTH: usize = 64;
