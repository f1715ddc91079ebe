//! Output folders that cannot be tricked: plain names, no writes through planted symlinks,
//! atomic files, and an earlier run kept aside until a new one completes.
//!
//! A run folder holds one run. When a new run starts in a folder that holds an earlier run's
//! files ([`RUN_FILES`]), those files move into `previous/` inside it (replacing an older
//! `previous/`); the new run writes `summary.json` with status `running` first and replaces it
//! when it ends. Only a run that completes removes `previous/`, so a failed, interrupted or
//! killed run never destroys an earlier result, and an earlier `summary.json` never sits beside
//! a new log.

use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{Error, SimError};

/// The files a run writes into its folder (moved to `previous/` by the next run there).
pub const RUN_FILES: &[&str] = &[
    "log.csv",
    "log.mcap",
    "log.parquet",
    "log.columns.json",
    "summary.json",
    "scenario.toml",
    "scene.json",
    "tracking.png",
    "inputs.png",
    "video.mp4",
    "video.gif",
    "frames",
    "vehicles",
];

/// The prefixes of the other files a run writes into its folder (moved to `previous/` too):
/// `camera_<name>.mp4` and `camera_<name>.json` of the onboard cameras.
pub const RUN_FILE_PREFIXES: &[&str] = &["camera_"];

/// Longest scenario name accepted as a folder name, bytes.
pub const MAX_NAME_LEN: usize = 128;

fn io_err(path: &Path, source: std::io::Error) -> Error {
    Error::Sim(SimError::Output {
        path: path.to_path_buf(),
        source,
    })
}

/// Checks that `name` (a scenario `name`) is a plain file name: 1 to [`MAX_NAME_LEN`] bytes
/// of ASCII letters, digits, `_`, `-` and `.`, not starting with `.`. Anything else (a path,
/// `..`, an absolute path, spaces, control characters) is rejected, so `renders/<name>` stays
/// inside `renders/`.
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() || name.len() > MAX_NAME_LEN {
        return Err(format!(
            "must be 1 to {MAX_NAME_LEN} characters long, got {}",
            name.len()
        ));
    }
    if name.starts_with('.') {
        return Err(format!("`{name}` must not start with `.`"));
    }
    match name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
    {
        Some(c) => Err(format!(
            "`{}` is not a plain folder name: {c:?} is not allowed (letters, digits, `_`, `-`, `.`)",
            name.escape_debug()
        )),
        None => Ok(()),
    }
}

pub use quadsim_core::files::{create_fresh, remove_entry};

/// Writes `bytes` to `path` atomically ([`quadsim_core::files::write_atomic`]), creating its
/// folder first.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    Ok(quadsim_core::files::write_atomic(path, bytes)?)
}

/// A run's output folder, prepared for a new run (see the module documentation).
#[derive(Debug, Clone)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// Creates `path` if needed (refusing a symlink or a file there) and moves an earlier run's
    /// files ([`RUN_FILES`], and those starting with one of [`RUN_FILE_PREFIXES`]) into
    /// `previous/`.
    pub fn prepare(path: &Path) -> Result<Self, Error> {
        match fs::symlink_metadata(path) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(io_err(
                    path,
                    std::io::Error::other("is a symbolic link; give a real folder as the output"),
                ));
            }
            Ok(m) if !m.is_dir() => {
                return Err(io_err(path, std::io::Error::other("exists and is not a folder")));
            }
            Ok(_) => {}
            Err(_) => fs::create_dir_all(path).map_err(|e| io_err(path, e))?,
        }
        let dir = Self {
            path: path.to_path_buf(),
        };
        let mut earlier: Vec<String> = RUN_FILES
            .iter()
            .filter(|f| fs::symlink_metadata(path.join(f)).is_ok())
            .map(|f| f.to_string())
            .collect();
        let entries = fs::read_dir(path).map_err(|e| io_err(path, e))?;
        for entry in entries {
            let name = entry
                .map_err(|e| io_err(path, e))?
                .file_name()
                .to_string_lossy()
                .into_owned();
            if RUN_FILE_PREFIXES.iter().any(|p| name.starts_with(p)) {
                earlier.push(name);
            }
        }
        if !earlier.is_empty() {
            let prev = dir.previous();
            remove_entry(&prev, true)?;
            fs::create_dir(&prev).map_err(|e| io_err(&prev, e))?;
            for f in &earlier {
                fs::rename(path.join(f), prev.join(f)).map_err(|e| io_err(&path.join(f), e))?;
            }
        }
        Ok(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A file in the folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Where an earlier run's files were moved.
    pub fn previous(&self) -> PathBuf {
        self.path.join("previous")
    }

    /// After a run that completed: the earlier run in `previous/` is no longer needed.
    pub fn completed(&self) -> Result<(), Error> {
        Ok(remove_entry(&self.previous(), true)?)
    }
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("quadsim-output-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn names_that_are_not_plain_file_names_are_rejected() {
        for bad in [
            "",
            "/abs/elsewhere",
            "../../x",
            "a/b",
            "..",
            ".hidden",
            "a b",
            "x\u{0}y",
            "é",
        ] {
            assert!(check_name(bad).is_err(), "{bad:?} accepted");
        }
        assert!(check_name(&"a".repeat(MAX_NAME_LEN + 1)).is_err());
        for good in ["hover", "paper_sensor_fault", "run-2.v1"] {
            assert!(check_name(good).is_ok(), "{good:?} rejected");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_symlink_is_replaced_not_followed() {
        let d = tmp("symlink");
        let target = d.join("target.txt");
        fs::write(&target, "keep").unwrap();
        std::os::unix::fs::symlink(&target, d.join("summary.json")).unwrap();
        write_atomic(&d.join("summary.json"), b"new").unwrap();
        assert_eq!(fs::read_to_string(&target).unwrap(), "keep");
        assert!(
            !fs::symlink_metadata(d.join("summary.json"))
                .unwrap()
                .file_type()
                .is_symlink()
        );
        std::os::unix::fs::symlink(&target, d.join("log.csv")).unwrap();
        create_fresh(&d.join("log.csv")).unwrap().write_all(b"x").unwrap();
        assert_eq!(fs::read_to_string(&target).unwrap(), "keep");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn an_earlier_run_moves_aside_and_goes_only_when_a_new_run_completes() {
        let d = tmp("previous");
        fs::write(d.join("summary.json"), "old").unwrap();
        fs::write(d.join("log.csv"), "old log").unwrap();
        fs::write(d.join("notes.txt"), "mine").unwrap();
        fs::write(d.join("camera_front.json"), "old camera").unwrap();
        let run = RunDir::prepare(&d).unwrap();
        assert!(!d.join("summary.json").exists());
        assert!(!d.join("camera_front.json").exists());
        assert_eq!(
            fs::read_to_string(d.join("previous/camera_front.json")).unwrap(),
            "old camera"
        );
        assert_eq!(fs::read_to_string(d.join("previous/summary.json")).unwrap(), "old");
        assert_eq!(fs::read_to_string(d.join("notes.txt")).unwrap(), "mine");
        run.completed().unwrap();
        assert!(!d.join("previous").exists());
        let _ = fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_output_folder_is_refused() {
        let d = tmp("linkdir");
        std::os::unix::fs::symlink(std::env::temp_dir(), d.join("out")).unwrap();
        let err = RunDir::prepare(&d.join("out")).unwrap_err().to_string();
        assert!(err.contains("symbolic link"), "{err}");
        let _ = fs::remove_dir_all(&d);
    }
}
