//! File-name patterns of a shot: the pipeline's output names
//! (`renders/{asset}/v{version:03}/{asset}_v{version:03}.{frame:04}.exr`) and the frame
//! sequences of OBJ files (`ocean.####.obj`, `ocean.%04d.obj`, `ocean.{frame:04}.obj`).
//!
//! Fields: `{asset}`, `{version}` and `{frame}`, the numbers optionally zero-padded to a width
//! (`{frame:04}`); a run of `#` (as wide as the run) and printf's `%d` / `%04d` stand for the
//! frame too. A negative frame keeps its sign before the padding (`-012`).

use std::path::{Path, PathBuf};

/// One piece of a pattern.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    Text(String),
    Asset,
    /// A number and the width it is zero-padded to (0: as is).
    Version(usize),
    Frame(usize),
}

/// A parsed pattern.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pattern {
    text: String,
    pieces: Vec<Piece>,
}

/// The values a pattern is filled in with.
#[derive(Debug, Clone, Copy)]
pub struct Fields<'a> {
    /// `{asset}`.
    pub asset: &'a str,
    /// `{version}`.
    pub version: u32,
    /// `{frame}` (and `####`, `%04d`).
    pub frame: i64,
}

impl Pattern {
    /// Parses `text`; an unknown `{field}`, a bad width or an unclosed brace is an error that
    /// says which.
    pub fn parse(text: &str) -> Result<Pattern, String> {
        let mut pieces = Vec::new();
        let mut literal = String::new();
        let mut rest = text;
        while let Some(c) = rest.chars().next() {
            let (piece, used) = if c == '{' {
                let close = rest.find('}').ok_or_else(|| format!("`{text}`: a `{{` without its `}}`"))?;
                (Some(field(&rest[1..close]).map_err(|e| format!("`{text}`: {e}"))?), close + 1)
            } else if c == '#' {
                let run = rest.len() - rest.trim_start_matches('#').len();
                (Some(Piece::Frame(run)), run)
            } else if let Some((width, used)) = printf_frame(rest) {
                (Some(Piece::Frame(width)), used)
            } else {
                (None, c.len_utf8())
            };
            match piece {
                Some(p) => {
                    if !literal.is_empty() {
                        pieces.push(Piece::Text(std::mem::take(&mut literal)));
                    }
                    pieces.push(p);
                }
                None => literal.push(c),
            }
            rest = &rest[used..];
        }
        if !literal.is_empty() {
            pieces.push(Piece::Text(literal));
        }
        Ok(Pattern { text: text.to_string(), pieces })
    }

    /// The pattern as written.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// Whether the frame number appears in the name (needed for more than one frame).
    pub fn has_frame(&self) -> bool {
        self.pieces.iter().any(|p| matches!(p, Piece::Frame(_)))
    }

    /// The name for `fields`.
    pub fn expand(&self, fields: &Fields) -> PathBuf {
        let mut s = String::new();
        for p in &self.pieces {
            match p {
                Piece::Text(t) => s.push_str(t),
                Piece::Asset => s.push_str(fields.asset),
                Piece::Version(w) => s.push_str(&padded(i64::from(fields.version), *w)),
                Piece::Frame(w) => s.push_str(&padded(fields.frame, *w)),
            }
        }
        PathBuf::from(s)
    }

    /// One more than the highest version that exists on disk (1 if none): the folder (or
    /// file) that holds `{version}` in this pattern is looked for beside its siblings, e.g.
    /// `renders/shafts/v003` for `renders/{asset}/v{version:03}/...`. `base` resolves a
    /// relative pattern.
    pub fn next_version(&self, base: &Path, fields: &Fields) -> u32 {
        // The path component that holds the version, and the folder above it.
        let mut folder = base.to_path_buf();
        for (text, split) in self.components(fields) {
            let Some((before, after)) = split else {
                folder.push(text);
                continue;
            };
            let here = if folder.as_os_str().is_empty() { Path::new(".") } else { folder.as_path() };
            let Ok(entries) = std::fs::read_dir(here) else {
                return 1;
            };
            let highest = entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter_map(|name| {
                    let digits = name.strip_prefix(&before)?.strip_suffix(&after)?;
                    (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()))
                        .then(|| digits.parse::<u32>().ok())?
                })
                .max();
            return highest.map_or(1, |v| v.saturating_add(1));
        }
        1
    }

    /// The pattern's path components filled in with `fields` but the version; the first one
    /// that holds the version comes as the text before and after it (that component only).
    fn components(&self, fields: &Fields) -> Vec<(String, Option<(String, String)>)> {
        // Split the pieces at `/`, keeping the version as a marker.
        const MARK: char = '\u{0}';
        let mut s = String::new();
        for p in &self.pieces {
            match p {
                Piece::Text(t) => s.push_str(t),
                Piece::Asset => s.push_str(fields.asset),
                Piece::Version(_) => s.push(MARK),
                Piece::Frame(w) => s.push_str(&padded(fields.frame, *w)),
            }
        }
        let mut out = Vec::new();
        for part in s.split('/') {
            if let Some((a, b)) = part.split_once(MARK) {
                out.push((part.to_string(), Some((a.to_string(), b.replace(MARK, "")))));
                break;
            }
            // An absolute pattern's empty first component is the root.
            out.push((if part.is_empty() && out.is_empty() { "/" } else { part }.to_string(), None));
        }
        out
    }
}

/// `{name}` or `{name:0W}` → a piece.
fn field(inner: &str) -> Result<Piece, String> {
    let (name, spec) = match inner.split_once(':') {
        Some((n, s)) => (n.trim(), Some(s.trim())),
        None => (inner.trim(), None),
    };
    let width = match spec {
        None => 0,
        Some(s) => {
            let digits = s.strip_prefix('0').unwrap_or(s);
            match digits.parse::<usize>() {
                Ok(w) if w <= 32 => w,
                _ => return Err(format!("`{{{inner}}}`: the width must be like `04` (found `{s}`)")),
            }
        }
    };
    match name {
        "asset" if spec.is_none() => Ok(Piece::Asset),
        "asset" => Err(format!("`{{{inner}}}`: the asset takes no width")),
        "version" => Ok(Piece::Version(width)),
        "frame" => Ok(Piece::Frame(width)),
        _ => Err(format!("unknown field `{{{inner}}}` (the fields are {{asset}}, {{version}}, {{frame}})")),
    }
}

/// printf's `%d` or `%0Wd` at the start of `text`: (width, bytes used).
fn printf_frame(text: &str) -> Option<(usize, usize)> {
    let rest = text.strip_prefix('%')?;
    let digits = rest.len() - rest.trim_start_matches(|c: char| c.is_ascii_digit()).len();
    if !rest[digits..].starts_with('d') {
        return None;
    }
    let width = if digits == 0 { 0 } else { rest[..digits].parse().ok()? };
    Some((width.min(32), 1 + digits + 1))
}

/// `n` zero-padded to `width` digits, the sign in front.
fn padded(n: i64, width: usize) -> String {
    if n < 0 {
        format!("-{:0width$}", n.unsigned_abs(), width = width.saturating_sub(1))
    } else {
        format!("{n:0width$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: Fields = Fields { asset: "shafts", version: 3, frame: 42 };

    fn expand(p: &str) -> String {
        Pattern::parse(p).unwrap().expand(&F).to_string_lossy().into_owned()
    }

    #[test]
    fn fields_hashes_and_printf() {
        assert_eq!(
            expand("renders/{asset}/v{version:03}/{asset}_v{version:03}.{frame:04}.exr"),
            "renders/shafts/v003/shafts_v003.0042.exr"
        );
        assert_eq!(expand("ocean.####.obj"), "ocean.0042.obj");
        assert_eq!(expand("ocean.#.obj"), "ocean.42.obj");
        assert_eq!(expand("ocean.%04d.obj"), "ocean.0042.obj");
        assert_eq!(expand("ocean.%d.obj"), "ocean.42.obj");
        assert_eq!(expand("100%.{frame}.obj"), "100%.42.obj");
        assert_eq!(expand("still.exr"), "still.exr");
        let neg = Pattern::parse("f.####.exr").unwrap().expand(&Fields { frame: -12, ..F });
        assert_eq!(neg, PathBuf::from("f.-012.exr"));
        assert!(Pattern::parse("a.{frame:04}.exr").unwrap().has_frame());
        assert!(!Pattern::parse("a.exr").unwrap().has_frame());
    }

    #[test]
    fn bad_fields_are_named() {
        let err = |p: &str| Pattern::parse(p).unwrap_err();
        assert!(err("a.{fram}.exr").contains("unknown field `{fram}`"), "{}", err("a.{fram}.exr"));
        assert!(err("a.{frame:x4}.exr").contains("width"));
        assert!(err("a.{frame.exr").contains("without"));
        assert!(err("{asset:03}.exr").contains("no width"));
    }

    #[test]
    fn next_version_is_one_more_than_the_highest_folder() {
        let dir = tempfile::tempdir().unwrap();
        let p = Pattern::parse("renders/{asset}/v{version:03}/{asset}_v{version:03}.{frame:04}.exr").unwrap();
        assert_eq!(p.next_version(dir.path(), &F), 1, "nothing yet");
        for v in ["v001", "v007", "v012x", "vxyz", "w099"] {
            std::fs::create_dir_all(dir.path().join("renders/shafts").join(v)).unwrap();
        }
        std::fs::create_dir_all(dir.path().join("renders/other/v050")).unwrap();
        assert_eq!(p.next_version(dir.path(), &F), 8);
        // A version in the file name itself.
        let q = Pattern::parse("out/{asset}_v{version}.exr").unwrap();
        std::fs::create_dir_all(dir.path().join("out")).unwrap();
        std::fs::write(dir.path().join("out/shafts_v4.exr"), "").unwrap();
        assert_eq!(q.next_version(dir.path(), &F), 5);
        // An absolute pattern ignores the base.
        let abs = format!("{}/renders/{{asset}}/v{{version:03}}/x.exr", dir.path().display());
        assert_eq!(Pattern::parse(&abs).unwrap().next_version(Path::new("/nonexistent"), &F), 8);
    }
}
