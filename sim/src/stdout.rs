//! Standard output of the commands: a closed pipe ends the process quietly.

use std::io::Write;

/// Writes `args` to standard output and flushes. When the reader has closed the pipe the
/// process exits at once with code 0 (what it wrote before was read; nothing else is lost: the
/// commands print after their files are written). Other write errors are reported on standard
/// error once per call and otherwise ignored.
pub(crate) fn write(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("warning: standard output: {e}");
    }
}
