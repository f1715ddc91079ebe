//! Runs are deterministic, bit for bit.

use crate::common::{scenario, simulate, temp_dir};

#[test]
fn two_runs_give_bit_identical_csvs() {
    let dir = temp_dir("determinism");
    let sc = scenario("paper_actuator_sensor_fault", &[]);
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    simulate(&sc, Some(&a));
    simulate(&sc, Some(&b));
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ta.len() > 1_000_000, "log too small: {}", ta.len());
    assert!(ta == tb, "logs differ");
    // And the CSV holds what the recording holds: 40,000 rows plus a header.
    assert_eq!(ta.iter().filter(|&&c| c == b'\n').count(), 40_001);
}
