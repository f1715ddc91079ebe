//! The README's "Writing a controller" examples are the files the tests run.

#[path = "../examples/minimal_controller.rs"]
mod minimal_controller;

use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The fenced block between `<!-- readme:NAME:begin -->` and `<!-- readme:NAME:end -->`.
fn readme_block(name: &str) -> String {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let begin = format!("<!-- readme:{name}:begin -->");
    let end = format!("<!-- readme:{name}:end -->");
    let inner = readme
        .split(begin.as_str())
        .nth(1)
        .and_then(|r| r.split(end.as_str()).next())
        .unwrap_or_else(|| panic!("README has no {begin}"));
    let (_, body) = inner.trim().split_once('\n').expect("a fenced block");
    body.strip_suffix("```").expect("closing fence").to_string()
}

#[test]
fn readme_examples_are_the_tested_files() {
    for (name, file) in [
        ("rust", "controllers/examples/minimal_controller.rs"),
        ("python", "assets/controllers/minimal.py"),
    ] {
        let text = std::fs::read_to_string(root().join(file)).expect(file);
        assert_eq!(readme_block(name), text, "README block `{name}` differs from {file}");
    }
}

/// The Rust example's PD (wn = 2 rad/s, critically damped) closes a 0.1 m gap: after 5 s the
/// error is 0.1 (1 + 10) e^-10 = 5e-5 m of a linear loop.
#[test]
fn rust_example_holds_altitude() {
    let z = minimal_controller::fly();
    assert!((z - 1.0).abs() < 1e-4, "{z}");
}
