//! Files in and out, safely.
//!
//! Reading: regular files only (a FIFO must not block, `/dev/zero` must not be read), with a
//! size cap checked before opening and enforced while reading. Errors are `std::io::Error`s
//! with a clear message (`is a directory, not a file`), so every loader's existing "`path`:
//! cannot read: ..." variant carries them.
//!
//! Writing ([`create_fresh`], [`write_atomic`], [`write_json`]): never through a planted
//! symlink, and whole or not at all. These write the file they are given, in a folder that
//! must exist: laying out output folders is the application's job.

use std::fs::{File, Metadata, OpenOptions};
use std::io::{Error, ErrorKind, Read, Write};
use std::path::Path;

use crate::error::SimError;

fn kind_of(meta: &Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

fn regular(meta: &Metadata) -> Result<(), Error> {
    if meta.is_file() {
        Ok(())
    } else {
        Err(Error::new(
            ErrorKind::InvalidInput,
            format!("is {}, not a regular file", kind_of(meta)),
        ))
    }
}

fn too_large(len: u64, max_bytes: u64) -> Error {
    Error::new(
        ErrorKind::InvalidData,
        format!("file is too large: {len} bytes, at most {max_bytes} are read"),
    )
}

/// Checks that `path` (after symlinks) is a regular file of at most `max_bytes`, without
/// opening it.
pub fn check_regular(path: &Path, max_bytes: u64) -> Result<u64, Error> {
    let meta = std::fs::metadata(path)?;
    regular(&meta)?;
    if meta.len() > max_bytes {
        return Err(too_large(meta.len(), max_bytes));
    }
    Ok(meta.len())
}

fn open(path: &Path) -> Result<File, Error> {
    let mut opts = OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        // A FIFO swapped in after the metadata check must not block the open.
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NONBLOCK);
    }
    opts.open(path)
}

/// Reads a regular file of at most `max_bytes`.
pub fn read_bytes(path: &Path, max_bytes: u64) -> Result<Vec<u8>, Error> {
    check_regular(path, max_bytes)?;
    let file = open(path)?;
    let meta = file.metadata()?;
    regular(&meta)?;
    let mut out = Vec::with_capacity(meta.len().min(max_bytes) as usize);
    file.take(max_bytes.saturating_add(1)).read_to_end(&mut out)?;
    if out.len() as u64 > max_bytes {
        return Err(too_large(out.len() as u64, max_bytes));
    }
    Ok(out)
}

/// Reads a regular UTF-8 text file of at most `max_bytes`.
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String, Error> {
    String::from_utf8(read_bytes(path, max_bytes)?)
        .map_err(|e| Error::new(ErrorKind::InvalidData, format!("not UTF-8 text: {e}")))
}

fn io_err(path: &Path, source: Error) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        source,
    }
}

/// Removes the file or symlink at `path` (the link itself, not its target); nothing there is
/// fine. A real folder there is removed with its contents when `allow_dir`, refused otherwise.
pub fn remove_entry(path: &Path, allow_dir: bool) -> Result<(), SimError> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_err(path, e)),
        Ok(m) if m.is_dir() && !m.file_type().is_symlink() => {
            if allow_dir {
                std::fs::remove_dir_all(path).map_err(|e| io_err(path, e))
            } else {
                Err(io_err(path, Error::other("is a folder, expected a file")))
            }
        }
        Ok(_) => std::fs::remove_file(path).map_err(|e| io_err(path, e)),
    }
}

/// Creates `path` as a new, empty file: a file or a symlink already there is removed first
/// (the link itself, not its target), so nothing is written through a planted link.
pub fn create_fresh(path: &Path) -> Result<File, SimError> {
    remove_entry(path, false)?;
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| io_err(path, e))
}

/// Writes `bytes` to `path` atomically: into a new temporary file in the same folder (which
/// must exist), then renamed over `path` (a rename replaces a symlink, it does not follow it).
/// Readers see the old content or the new, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = create_fresh(&tmp)?;
        f.write_all(bytes).map_err(|e| io_err(&tmp, e))?;
        f.sync_all().map_err(|e| io_err(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `value` as pretty JSON with a final newline, atomically ([`write_atomic`]).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| io_err(path, Error::other(e)))?;
    write_atomic(path, (text + "\n").as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("quadsim-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn reads_a_small_file_and_refuses_a_large_one() {
        let p = temp("small.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_text(&p, 5).unwrap(), "hello");
        let e = read_text(&p, 4).unwrap_err();
        assert!(e.to_string().contains("too large: 5 bytes, at most 4"), "{e}");
    }

    #[test]
    fn refuses_directories_and_devices() {
        let e = read_text(&std::env::temp_dir(), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        #[cfg(unix)]
        {
            // /dev/zero would be read until memory runs out.
            let e = read_bytes(Path::new("/dev/zero"), 1 << 20).unwrap_err();
            assert!(e.to_string().contains("a device"), "{e}");
        }
        let e = read_text(&temp("absent.txt"), 10).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::NotFound);
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_does_not_block() {
        let p = temp("fifo");
        let _ = std::fs::remove_file(&p);
        let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = read_text(&p, 10).unwrap_err();
        assert!(e.to_string().contains("FIFO"), "{e}");
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn non_utf8_is_named() {
        let p = temp("latin1.txt");
        std::fs::write(&p, [0xff, 0xfe, 0x41]).unwrap();
        assert!(read_text(&p, 10).unwrap_err().to_string().contains("UTF-8"));
    }
}
