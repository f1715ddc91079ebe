//! The whole quadsim command line, with one more controller.

fn main() -> std::process::ExitCode {
    let registry = quadsim::controllers::registry::Registry::default().with(quadsim_example_controller::ENTRY);
    quadsim::cli::main_with(registry)
}
