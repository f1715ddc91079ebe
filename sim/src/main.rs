//! The `quadsim` binary: the library's command line with the built-in controllers. A crate that
//! adds controllers has the same three lines with its own registry (see `quadsim::cli`).

fn main() -> std::process::ExitCode {
    quadsim::cli::main_with(quadsim::controllers::registry::Registry::default())
}
