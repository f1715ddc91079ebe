//! Errors of the URDF airframe loader. Every variant names the file and, where there is one, the
//! element and attribute at fault.

use std::path::PathBuf;

use thiserror::Error;

/// An airframe description is unusable.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AirframeError {
    /// The file could not be read (missing, unreadable, not UTF-8).
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not well-formed XML.
    #[error("{path}: malformed XML: {message}")]
    Xml {
        /// The file.
        path: PathBuf,
        /// Parser message, with line and column.
        message: String,
    },
    /// The XML is well formed but is not a URDF that `urdf-rs` accepts.
    #[error("{path}: not a valid URDF: {message}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// Parser message.
        message: String,
    },
    /// The link tree has no single root link.
    #[error("{path}: no base link: {reason}")]
    BaseLink {
        /// The file.
        path: PathBuf,
        /// Why (no link, several roots, ...).
        reason: String,
    },
    /// The base link's mass is zero, negative, or above [`crate::limits::MAX_MASS_KG`].
    #[error(
        "{path}: link `{link}` <inertial><mass value>: mass must be positive and at most {max} kg, got {value} kg",
        max = crate::limits::MAX_MASS_KG
    )]
    Mass {
        /// The file.
        path: PathBuf,
        /// The base link.
        link: String,
        /// The mass as read, kg.
        value: f64,
    },
    /// The base link's inertia tensor is not symmetric positive definite.
    #[error("{path}: link `{link}` <inertial><inertia>: {reason}")]
    Inertia {
        /// The file.
        path: PathBuf,
        /// The base link.
        link: String,
        /// Why the tensor is rejected.
        reason: String,
    },
    /// Neither rotor convention is present.
    #[error(
        "{path}: no rotors: expected <quadsim_rotor> elements, or a gym-pybullet-drones \
         <properties> element with links prop0_link..prop3_link"
    )]
    NoRotors {
        /// The file.
        path: PathBuf,
    },
    /// An element carries an attribute the loader does not know.
    #[error("{path}: {element}: unknown attribute `{attribute}` (known: {known})")]
    UnknownAttribute {
        /// The file.
        path: PathBuf,
        /// The element, e.g. `<quadsim_rotor name="r1">`.
        element: String,
        /// The attribute.
        attribute: String,
        /// The accepted attributes.
        known: String,
    },
    /// A required attribute or element is absent.
    #[error("{path}: {element}: missing `{attribute}`")]
    Missing {
        /// The file.
        path: PathBuf,
        /// The element.
        element: String,
        /// The attribute or child element.
        attribute: String,
    },
    /// A value is not a finite number, or is out of its range.
    #[error("{path}: {element} `{attribute}`: {reason}")]
    Value {
        /// The file.
        path: PathBuf,
        /// The element.
        element: String,
        /// The attribute.
        attribute: String,
        /// What is wrong with the value.
        reason: String,
    },
    /// A mesh file is missing or its path form is unsupported.
    #[error("{path}: link `{link}` <mesh filename=\"{filename}\">: {reason}")]
    Mesh {
        /// The file.
        path: PathBuf,
        /// The link holding the mesh.
        link: String,
        /// The filename as written.
        filename: String,
        /// Why it is rejected.
        reason: String,
    },
}
