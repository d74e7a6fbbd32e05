//! Load errors: one line each, naming the file and the problem, so the command line can print
//! them as they are and exit with code 2.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct LoadError {
    pub path: PathBuf,
    pub problem: Problem,
}

#[derive(Debug, thiserror::Error)]
pub enum Problem {
    #[error("cannot read the file: {0}")]
    Io(std::io::Error),
    #[error("not a glTF 2.0 file (neither a .glb container nor glTF JSON)")]
    NotGltf,
    #[error("truncated: the GLB header declares {declared} bytes, the file holds {actual}")]
    Truncated { declared: usize, actual: usize },
    /// Any major version but 2 (glTF 1.0 has another schema).
    #[error("unsupported glTF version: {0} (only glTF 2.x files load)")]
    UnsupportedVersion(String),
    #[error("invalid glTF: {0}")]
    Invalid(String),
    #[error("buffer {index} ({uri}) cannot be loaded: {reason}")]
    MissingBuffer { index: usize, uri: String, reason: String },
    #[error("buffer {index} holds {actual} bytes but declares byteLength {declared} (truncated file?)")]
    ShortBuffer { index: usize, declared: usize, actual: usize },
    #[error("mesh '{mesh}': {what}")]
    BadAccessor { mesh: String, what: String },
    #[error("mesh '{mesh}': index {index} is out of range ({vertices} vertices)")]
    IndexOutOfRange { mesh: String, index: u32, vertices: usize },
    #[error("mesh '{mesh}': vertex {vertex} has a non-finite position ({value})")]
    NonFinite { mesh: String, vertex: usize, value: String },
    #[error("the scene has no triangles")]
    NoTriangles,
    #[error(
        "the scene has no emitter (a material with emissiveFactor > 0 on some triangle); nothing would be lit"
    )]
    NoEmitter,
    #[error("the scene has no camera node; add one to the file or pass --camera")]
    NoCamera,
    #[error("unsupported: {0} (pass --lenient to ignore it and render anyway)")]
    Unsupported(String),
    #[error("bad settings in the scene's extras: {0}")]
    Settings(String),
}

impl LoadError {
    pub(crate) fn new(path: &std::path::Path, problem: Problem) -> Self {
        LoadError { path: path.to_path_buf(), problem }
    }
}
