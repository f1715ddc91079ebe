use quadsim::runner::{Progress, RunOptions, run};
use quadsim::scenario::load;
fn main() {
    for name in ["paper_fault_free", "paper_sensor_fault", "paper_actuator_sensor_fault"] {
        for kind in ["proposed", "baseline"] {
            let o: quadsim::scenario::Override = format!("controller.kind={kind}").parse().unwrap();
            let (s, _) = load(name, &[o]).unwrap();
            let mut c = quadsim_controllers::registry::build(&s.controller, &s.vehicle).unwrap();
            let r = run(
                &s,
                c.as_mut(),
                RunOptions {
                    csv: None,
                    progress: Progress::Quiet,
                },
            )
            .unwrap();
            println!(
                "{name} {kind} {:?} wall {:.3}s\n  rmse {:?}\n  full {:?}\n  fe {:?}",
                r.status, r.wall_s, r.metrics.rmse, r.metrics.rmse_full, r.metrics.fault_estimation_rmse
            );
        }
    }
}
