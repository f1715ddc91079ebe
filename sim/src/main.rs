//! The `quadsim` binary: the library's command line with the built-in controllers. A crate that
//! adds controllers has the same lines with its own registry (see `quadsim::cli`).

fn main() -> std::process::ExitCode {
    // SAFETY: first thing in `main`, before any other thread exists: it sets XDG_RUNTIME_DIR
    // when it is unset, so that Mesa does not print an error for every adapter it probes.
    #[cfg(feature = "render")]
    unsafe {
        quadsim::render::quiet_runtime_dir();
    }
    quadsim::cli::main_with(quadsim::controllers::registry::Registry::default())
}
