//! Errors of the video writers and reader.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// A video file could not be written or read. Every variant names the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VideoError {
    /// A caller's argument is unusable (odd size, wrong frame size, zero fps, ...).
    #[error("{path}: {reason}")]
    Invalid {
        /// The video file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The file could not be created, written or read.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The video file.
        path: PathBuf,
        /// What was being done, e.g. `create` or `write`.
        action: &'static str,
        /// The cause.
        source: std::io::Error,
    },
    /// The H.264 encoder failed or produced an unusable bitstream.
    #[error("{path}: H.264 encoder: {reason}")]
    Encoder {
        /// The video file.
        path: PathBuf,
        /// The encoder's message.
        reason: String,
    },
    /// The MP4 container could not be written or parsed.
    #[error("{path}: MP4: {reason}")]
    Mp4 {
        /// The video file.
        path: PathBuf,
        /// The muxer's or parser's message.
        reason: String,
    },
    /// The GIF encoder failed.
    #[error("{path}: GIF: {reason}")]
    Gif {
        /// The video file.
        path: PathBuf,
        /// The encoder's message.
        reason: String,
    },
}

impl VideoError {
    pub(crate) fn invalid(path: &Path, reason: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }

    pub(crate) fn io(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }

    pub(crate) fn encoder(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self::Encoder {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        }
    }

    /// Maps an `mp4` crate error; its I/O errors become [`VideoError::Io`].
    pub(crate) fn mp4(path: &Path, action: &'static str, err: ::mp4::Error) -> Self {
        match err {
            ::mp4::Error::IoError(source) => Self::io(path, action, source),
            other => Self::Mp4 {
                path: path.to_path_buf(),
                reason: other.to_string(),
            },
        }
    }

    /// Maps a `gif` crate error; its I/O errors become [`VideoError::Io`].
    pub(crate) fn gif(path: &Path, action: &'static str, err: ::gif::EncodingError) -> Self {
        match err {
            ::gif::EncodingError::Io(source) => Self::io(path, action, source),
            other => Self::Gif {
                path: path.to_path_buf(),
                reason: other.to_string(),
            },
        }
    }
}
