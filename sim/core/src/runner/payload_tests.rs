//! `[[payloads]]` through the whole `Simulation`: a payload the controller does not know of
//! makes the vehicle sink at the predicted rate, and one hung forward tips its nose down at
//! the rate the shifted centre of mass predicts.

use super::open_loop_tests::{hover, scenario, ticks_within, urdf};

#[test]
fn a_payload_at_the_centre_of_mass_sinks_the_vehicle_at_the_predicted_rate() {
    let com = crate::airframe::load(urdf().as_ref()).expect("airframe").com_m;
    for plant in ["paper", "fast", "rigid"] {
        let offset = if plant == "paper" { [0.0; 3] } else { com };
        let m0 = hover(&scenario(plant, 0.01, "")).info.mass_kg;
        let mp = 0.25 * m0;
        let sc = scenario(
            plant,
            1.0,
            &format!("[[payloads]]\nmass_kg = {mp}\noffset_m = {offset:?}\nattach_s = 0.3\nrelease_s = 0.8"),
        );
        let f = hover(&sc);
        // Carried over the ticks in [0.3, 0.8): thrust m0 g on a mass m0 + mp.
        let n = ticks_within(0.3, 0.8, f.dt_s);
        let expected = -sc.vehicle.gravity_m_s2 * mp / (m0 + mp) * n * f.dt_s;
        let (v, w) = (f.state.velocity_m_s, f.state.body_rate_rad_s);
        assert!(
            (v[2] - expected).abs() <= 1e-6 * expected.abs(),
            "{plant}: v_z = {} m/s, predicted {expected} m/s",
            v[2]
        );
        assert!(w.iter().all(|x| x.abs() < 1e-9), "{plant}: no rotation: {w:?}");
    }
}

#[test]
fn a_payload_hung_forward_tips_the_nose_down_as_the_shifted_centre_predicts() {
    let af = crate::airframe::load(urdf().as_ref()).expect("airframe");
    for plant in ["fast", "rigid"] {
        let (m0, d) = (af.mass_kg, 0.1);
        let mp = 0.1 * m0;
        let offset = [af.com_m[0] + d, af.com_m[1], af.com_m[2]];
        let t = 0.05;
        let sc = scenario(
            plant,
            t,
            &format!("[[payloads]]\nmass_kg = {mp}\noffset_m = {offset:?}"),
        );
        let w = hover(&sc).state.body_rate_rad_s;
        // The centre moves forward by c = mp d / M; the hover thrust T = m0 g, behind it, and
        // gravity at it give a pitch torque c T about the new centre; the inertia about it
        // grows by mp (d - c)^2 + m0 c^2. Positive pitch is nose down.
        let c = mp * d / (m0 + mp);
        let iyy = af.inertia_kg_m2[1][1] + mp * (d - c).powi(2) + m0 * c * c;
        let expected = c * m0 * sc.vehicle.gravity_m_s2 / iyy * t;
        assert!(w[1] > 0.0, "{plant}: nose down");
        assert!(
            (w[1] - expected).abs() <= 0.02 * expected,
            "{plant}: pitch rate {} rad/s after {t} s, predicted {expected} rad/s",
            w[1]
        );
    }
}
