//! The library's typed error. Every variant names where the problem is: the file and line of an
//! OBJ, the key of a scene file, the path of an output.

use std::path::PathBuf;

/// A 1-based line and column (the column in characters) in a text file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    pub column: usize,
}

/// Everything that can go wrong in the library. The binary wraps it with `anyhow`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed at the operating-system level.
    #[error("{}: {err}", path.display())]
    Io { path: PathBuf, err: std::io::Error },

    /// A malformed OBJ file: `path:line: message`.
    #[error("{}:{line}: {msg}", path.display())]
    Obj { path: PathBuf, line: usize, msg: String },

    /// Another malformed input file (a `.chan` camera): `path:line: message`.
    #[error("{}:{line}: {msg}", path.display())]
    Parse { path: PathBuf, line: usize, msg: String },

    /// A frame of a shot that cannot be rendered, e.g. `frame 12: camera.position ... is
    /// above the water surface` or a missing file of a sequence.
    #[error("frame {frame}: {source}")]
    Frame { frame: i64, source: Box<Error> },

    /// A scene-file problem at a key, e.g. `scene.toml:7:1: camera.width: expected an
    /// integer`: the file (or `--set KEY=VALUE`), the line and column where the key is written
    /// (when it is written there), the dotted key (empty when the problem is not about one
    /// key) and what is wrong.
    #[error("{origin}{}: {}{msg}", at.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default(),
            if key.is_empty() { String::new() } else { format!("{key}: ") })]
    Scene { origin: String, at: Option<Location>, key: String, msg: String },

    /// A scene that parsed but cannot be rendered (e.g. the camera above the surface).
    #[error("invalid scene: {0}")]
    Invalid(String),

    /// Writing an output image failed for a reason other than I/O (e.g. the encoder).
    #[error("{}: {msg}", path.display())]
    Output { path: PathBuf, msg: String },
}

impl Error {
    /// A scene-file error at `key` in `origin` (usually the file name).
    pub fn scene(origin: &str, key: &str, msg: impl Into<String>) -> Self {
        Error::Scene { origin: origin.to_string(), at: None, key: key.to_string(), msg: msg.into() }
    }

    /// A scene-file error at `key`, written at `at` in `origin`.
    pub fn scene_at(origin: &str, at: Option<Location>, key: &str, msg: impl Into<String>) -> Self {
        Error::Scene { origin: origin.to_string(), at, key: key.to_string(), msg: msg.into() }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, err: std::io::Error) -> Self {
        Error::Io { path: path.into(), err }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
