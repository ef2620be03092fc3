//! The library's typed error. Every variant names where the problem is: the file and line of an
//! OBJ, the key of a scene file, the path of an output.

use std::path::PathBuf;

/// A 1-based line and column (the column in characters) in a text file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1, counted in characters (not bytes).
    pub column: usize,
}

/// Everything that can go wrong in the library. The binary wraps it with `anyhow`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed at the operating-system level.
    #[error("{}: {err}", path.display())]
    Io {
        /// The file or folder the operation was on.
        path: PathBuf,
        /// What the operating system reported.
        err: std::io::Error,
    },

    /// A malformed OBJ file: `path:line: message`.
    #[error("{}:{line}: {msg}", path.display())]
    Obj {
        /// The OBJ file.
        path: PathBuf,
        /// The offending line, from 1.
        line: usize,
        /// What is wrong with the line.
        msg: String,
    },

    /// Another malformed input file (a `.chan` camera): `path:line: message`.
    #[error("{}:{line}: {msg}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The offending line, from 1.
        line: usize,
        /// What is wrong with the line.
        msg: String,
    },

    /// A frame of a shot that cannot be rendered, e.g. `frame 12: camera.position ... is
    /// above the water surface` or a missing file of a sequence.
    #[error("frame {frame}: {source}")]
    Frame {
        /// The frame number, as in the shot's frame range.
        frame: i64,
        /// What went wrong on that frame.
        source: Box<Error>,
    },

    /// A scene-file problem at a key, e.g. `scene.toml:7:1: camera.width: expected an
    /// integer`: the file (or `--set KEY=VALUE`), the line and column where the key is written
    /// (when it is written there), the dotted key (empty when the problem is not about one
    /// key) and what is wrong.
    #[error("{origin}{}: {}{msg}", at.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default(),
            if key.is_empty() { String::new() } else { format!("{key}: ") })]
    Scene {
        /// The scene file as displayed (`<default scene>` for the built-in one), or the
        /// `--set KEY=VALUE` override that wrote the key.
        origin: String,
        /// Where the key is written in the file; `None` when it is not written there.
        at: Option<Location>,
        /// The dotted key, e.g. `camera.width`; empty when the problem is not about one key.
        key: String,
        /// What is wrong.
        msg: String,
    },

    /// A scene that parsed but cannot be rendered (e.g. the camera above the surface).
    #[error("invalid scene: {0}")]
    Invalid(String),

    /// Writing an output image failed for a reason other than I/O (e.g. the encoder).
    #[error("{}: {msg}", path.display())]
    Output {
        /// The image being written.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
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
