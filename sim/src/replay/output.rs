//! Output files written under a temporary name in their folder and renamed into place when
//! complete, so that a failed or killed render never replaces a good file with a broken one.

use std::path::{Path, PathBuf};

#[cfg(feature = "render")]
use crate::error::{Error, SimError};

/// The temporary name of `path` while it is being written: `.NAME.PID.partial` in the same
/// folder (hidden, and unique per process, so that two renders do not share it).
pub fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "video".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// A file being written under its [`partial_path`]; removed on drop unless committed.
#[cfg(feature = "render")]
#[derive(Debug)]
pub(crate) struct Partial {
    target: PathBuf,
    temp: PathBuf,
    committed: bool,
}

#[cfg(feature = "render")]
impl Partial {
    pub(crate) fn new(target: &Path) -> Self {
        Self {
            target: target.to_path_buf(),
            temp: partial_path(target),
            committed: false,
        }
    }

    /// Where to write.
    pub(crate) fn path(&self) -> &Path {
        &self.temp
    }

    /// Renames the finished file into place (replacing the target atomically).
    pub(crate) fn commit(mut self) -> Result<(), Error> {
        std::fs::rename(&self.temp, &self.target).map_err(|source| SimError::Output {
            path: self.target.clone(),
            source,
        })?;
        self.committed = true;
        Ok(())
    }
}

#[cfg(feature = "render")]
impl Drop for Partial {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}
