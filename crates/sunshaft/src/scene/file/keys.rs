//! Reading one table of a scene file by hand, key by key, so that every error names the full
//! dotted key: unknown keys (with a "did you mean" suggestion), wrong types and out-of-range
//! values. The scene's sections themselves are walked in [`super`].

use super::spans::Spans;
use crate::{Error, Result};
use glam::DVec3;
use toml::{Table, Value};

/// Where errors are reported: the scene's origin (the file name as given, or
/// `"<default scene>"`) at the line and column where the key is written, except for keys that a
/// `--set` override wrote, which report that override (`--set camera.width=wide`).
pub(super) struct Ctx<'a> {
    /// The scene's origin, as errors name it.
    pub(super) file: &'a str,
    /// Where each key of the file is written.
    pub(super) spans: &'a Spans,
    /// The dotted keys that `--set` overrides assigned, each with the override's text.
    pub(super) overridden: &'a [(String, String)],
    /// Every section's path and valid keys, for the hint "it belongs in another section".
    pub(super) all_keys: &'a [(&'a str, &'a [&'a str])],
}

impl Ctx<'_> {
    /// The override that assigned `key`, or else created the table nearest above it, if one
    /// did; of several that set the same key, the last (its value is the one kept).
    fn override_of(&self, key: &str) -> Option<&str> {
        let covers = |o: &str| key == o || (key.starts_with(o) && key[o.len()..].starts_with('.'));
        let mut best: Option<&(String, String)> = None;
        for entry in self.overridden.iter().filter(|(o, _)| covers(o)) {
            if best.is_none_or(|b| entry.0.len() >= b.0.len()) {
                best = Some(entry);
            }
        }
        best.map(|(_, text)| text.as_str())
    }

    /// An error at `key`, with the line and column where the file writes it.
    pub(super) fn err(&self, key: &str, msg: impl Into<String>) -> Error {
        match self.override_of(key) {
            Some(text) => Error::scene(&format!("--set {text}"), key, msg),
            None => Error::scene_at(self.file, self.spans.get(key), key, msg),
        }
    }

    /// An error reported at `key` about several keys: at the first of `involved` that an
    /// override assigned, if any, else at `key` in the file.
    pub(super) fn err_among(&self, key: &str, involved: &[String], msg: impl Into<String>) -> Error {
        match involved.iter().find_map(|k| self.override_of(k)) {
            Some(text) => Error::scene(&format!("--set {text}"), key, msg),
            None => self.err(key, msg),
        }
    }
}

/// A numeric range a value must lie in (the value must also be finite).
#[derive(Debug, Clone, Copy)]
pub(super) enum Bound {
    /// Any finite number.
    Any,
    /// `x > a`.
    Gt(f64),
    /// `x >= a`.
    Ge(f64),
    /// `a < x < b`.
    Open(f64, f64),
    /// `a < x <= b`.
    OpenClosed(f64, f64),
}

impl Bound {
    fn holds(self, x: f64) -> bool {
        match self {
            Bound::Any => true,
            Bound::Gt(a) => x > a,
            Bound::Ge(a) => x >= a,
            Bound::Open(a, b) => x > a && x < b,
            Bound::OpenClosed(a, b) => x > a && x <= b,
        }
    }

    fn describe(self) -> String {
        match self {
            Bound::Any => "finite".to_string(),
            Bound::Gt(a) => format!("> {a:?}"),
            Bound::Ge(a) => format!(">= {a:?}"),
            Bound::Open(a, b) => format!("in ({a:?}, {b:?})"),
            Bound::OpenClosed(a, b) => format!("in ({a:?}, {b:?}]"),
        }
    }
}

/// A short description of a value for "found ..." in messages: `string "wide"`, `integer 3`.
pub(super) fn describe(v: &Value) -> String {
    match v {
        Value::String(s) if s.chars().count() > 40 => {
            let head: String = s.chars().take(40).collect();
            format!("string {head:?}...")
        }
        Value::String(s) => format!("string {s:?}"),
        Value::Integer(i) => format!("integer {i}"),
        Value::Float(f) => format!("float {f:?}"),
        Value::Boolean(b) => format!("boolean {b}"),
        Value::Datetime(d) => format!("datetime {d}"),
        Value::Array(a) if a.len() == 1 => "an array of 1 element".to_string(),
        Value::Array(a) => format!("an array of {} elements", a.len()),
        Value::Table(_) => "a table".to_string(),
    }
}

/// How alike a mistyped key and a valid one are, in [0, 1]: 1 for one edit away, else the
/// Jaro–Winkler similarity of the whole names or (slightly discounted) of one name and a word
/// of the other, so that `fov` finds `vertical_fov_deg` and `elevation` finds `elevation_deg`.
fn similarity(typed: &str, valid: &str) -> f64 {
    let typed = typed.to_ascii_lowercase();
    let words = |s: &str| s.split(['_', '-', ' ']).filter(|w| w.len() >= 3).map(str::to_string).collect::<Vec<_>>();
    // One edit (a transposition counts as one) away is a typo even in a short name (`bhv`).
    if typed.chars().count() >= 3 && strsim::damerau_levenshtein(&typed, valid) <= 1 {
        return 1.0;
    }
    let mut best = strsim::jaro_winkler(&typed, valid);
    for w in words(valid) {
        best = best.max(0.95 * strsim::jaro_winkler(&typed, &w));
    }
    for w in words(&typed) {
        best = best.max(0.95 * strsim::jaro_winkler(&w, valid));
    }
    best
}

/// The valid name closest to `typed`, if any is close enough to be a likely typo.
pub(super) fn suggest<'v>(typed: &str, valid: &[&'v str]) -> Option<&'v str> {
    const THRESHOLD: f64 = 0.8;
    let mut best: Option<(&str, f64)> = None;
    for &v in valid {
        let s = similarity(typed, v);
        if s >= THRESHOLD && best.is_none_or(|(_, b)| s > b) {
            best = Some((v, s));
        }
    }
    best.map(|(v, _)| v)
}

/// `a`, `a or b`, `a, b or c`, each item formatted by `f`.
pub(super) fn one_of(items: &[&str], f: impl Fn(&str) -> String) -> String {
    let items: Vec<String> = items.iter().map(|s| f(s)).collect();
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

/// One table of the scene being read (`camera`, `surface.waves`, or the root with path "").
pub(super) struct Section<'a> {
    ctx: &'a Ctx<'a>,
    path: String,
    table: Option<&'a Table>,
}

impl<'a> Section<'a> {
    /// Opens the table `path` (absent = empty: every key takes its default) and rejects any key
    /// not in `known`, suggesting the closest valid one.
    pub(super) fn new(ctx: &'a Ctx<'a>, path: &str, table: Option<&'a Table>, known: &[&str]) -> Result<Self> {
        let section = Section { ctx, path: path.to_string(), table };
        for k in table.into_iter().flat_map(|t| t.keys()) {
            if !known.contains(&k.as_str()) {
                return Err(section.err(k, section.unknown_key_message(k, known)));
            }
        }
        Ok(section)
    }

    fn unknown_key_message(&self, k: &str, known: &[&str]) -> String {
        if let Some(s) = suggest(k, known) {
            return format!("unknown key (did you mean `{s}`?)");
        }
        // The right name in the wrong table, e.g. `ior` under [camera].
        for (path, keys) in self.ctx.all_keys {
            if *path != self.path && keys.contains(&k) {
                let full = if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
                return format!("unknown key (did you mean `{full}`?)");
            }
        }
        let list = if known.is_empty() { "none".to_string() } else { known.join(", ") };
        let at = if self.path.is_empty() { "the top level".to_string() } else { format!("[{}]", self.path) };
        format!("unknown key (valid keys in {at}: {list})")
    }

    /// The full dotted key of `k` in this table.
    pub(super) fn key(&self, k: &str) -> String {
        if self.path.is_empty() { k.to_string() } else { format!("{}.{k}", self.path) }
    }

    /// An error at key `k` of this table.
    pub(super) fn err(&self, k: &str, msg: impl Into<String>) -> Error {
        self.ctx.err(&self.key(k), msg)
    }

    /// The context errors are reported in.
    pub(super) fn ctx(&self) -> &'a Ctx<'a> {
        self.ctx
    }

    /// The raw value of `k`, if given.
    pub(super) fn get(&self, k: &str) -> Option<&'a Value> {
        self.table.and_then(|t| t.get(k))
    }

    /// Whether `k` is given.
    pub(super) fn has(&self, k: &str) -> bool {
        self.get(k).is_some()
    }

    /// A sub-table `k`, if given; any other type is an error.
    pub(super) fn table(&self, k: &str) -> Result<Option<&'a Table>> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.err(k, format!("expected a table, found {}", describe(v)))),
        }
    }

    /// The tables of an array of tables `[[k]]`, if given (empty if not); any other type is
    /// an error.
    pub(super) fn tables(&self, k: &str) -> Result<Vec<&'a Table>> {
        match self.get(k) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => Ok(t),
                    other => {
                        Err(self.err(&format!("{k}[{i}]"), format!("expected a table, found {}", describe(other))))
                    }
                })
                .collect(),
            Some(v) => {
                Err(self.err(k, format!("expected an array of tables `[[{}]]`, found {}", self.key(k), describe(v))))
            }
        }
    }

    /// A number (integers accepted) in `bound`, if given.
    pub(super) fn opt_float(&self, k: &str, bound: Bound) -> Result<Option<f64>> {
        let Some(v) = self.get(k) else {
            return Ok(None);
        };
        let x = number(v).ok_or_else(|| self.err(k, format!("expected a number, found {}", describe(v))))?;
        if !x.is_finite() {
            return Err(self.err(k, format!("expected a finite number, found {x:?}")));
        }
        if !bound.holds(x) {
            return Err(self.err(k, format!("must be {} (found {x:?})", bound.describe())));
        }
        Ok(Some(x))
    }

    /// A number (integers accepted) in `bound`, or `default`.
    pub(super) fn float(&self, k: &str, default: f64, bound: Bound) -> Result<f64> {
        Ok(self.opt_float(k, bound)?.unwrap_or(default))
    }

    /// An integer in `[min, max]`, or `default`. Floats are not accepted.
    pub(super) fn int(&self, k: &str, default: u64, min: u64, max: u64) -> Result<u64> {
        let Some(v) = self.get(k) else {
            return Ok(default);
        };
        let Value::Integer(i) = *v else {
            let what = match min {
                0 => "a non-negative integer",
                _ => "a positive integer",
            };
            return Err(self.err(k, format!("expected {what}, found {}", describe(v))));
        };
        // Bounds this large are limits of the type rather than of the meaning: say only the
        // side that was crossed.
        let unbounded = max >= u64::from(u32::MAX);
        match u64::try_from(i) {
            Ok(n) if (min..=max).contains(&n) => Ok(n),
            Ok(n) if n > max && unbounded => Err(self.err(k, format!("must be <= {max} (found {i})"))),
            _ if unbounded => Err(self.err(k, format!("must be >= {min} (found {i})"))),
            _ => Err(self.err(k, format!("must be in [{min}, {max}] (found {i})"))),
        }
    }

    /// An array of 3 numbers, if given.
    pub(super) fn opt_vec3(&self, k: &str) -> Result<Option<DVec3>> {
        let Some(v) = self.get(k) else {
            return Ok(None);
        };
        vec3(v).map(Some).map_err(|found| self.err(k, format!("expected an array of 3 numbers, found {found}")))
    }

    /// An array of 3 numbers, or `default`.
    pub(super) fn vec3(&self, k: &str, default: DVec3) -> Result<DVec3> {
        Ok(self.opt_vec3(k)?.unwrap_or(default))
    }

    /// An RGB triple with every channel >= 0: an array of 3 numbers, or one number for grey
    /// (`0.05` = `[0.05, 0.05, 0.05]`); or `default`.
    pub(super) fn rgb(&self, k: &str, default: DVec3) -> Result<DVec3> {
        let Some(v) = self.get(k) else {
            return Ok(default);
        };
        let c = match number(v) {
            Some(x) => DVec3::splat(x),
            None => vec3(v).map_err(|found| {
                self.err(k, format!("expected a number or an array of 3 numbers (RGB), found {found}"))
            })?,
        };
        for (channel, x) in ["red", "green", "blue"].iter().zip(c.to_array()) {
            if !x.is_finite() {
                return Err(self.err(k, format!("expected finite numbers, found {x:?} in {channel}")));
            }
            if x < 0.0 {
                return Err(self.err(k, format!("must be >= 0.0 in every channel (found {x:?} in {channel})")));
            }
        }
        Ok(c)
    }

    /// A string, if given.
    pub(super) fn opt_str(&self, k: &str) -> Result<Option<&'a str>> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.err(k, format!("expected a string, found {}", describe(v)))),
        }
    }

    /// One of the named `options` (a string), or `default`.
    pub(super) fn choice<T: Copy>(&self, k: &str, options: &[(&str, T)], default: T) -> Result<T> {
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        let expected = one_of(&names, |n| format!("\"{n}\""));
        let Some(v) = self.get(k) else {
            return Ok(default);
        };
        let Value::String(s) = v else {
            return Err(self.err(k, format!("expected {expected}, found {}", describe(v))));
        };
        if let Some((_, t)) = options.iter().find(|(n, _)| n == s) {
            return Ok(*t);
        }
        let hint = suggest(s, &names).map(|n| format!(" (did you mean \"{n}\"?)")).unwrap_or_default();
        Err(self.err(k, format!("expected {expected}, found {}{hint}", describe(v))))
    }
}

/// A TOML integer or float as f64.
fn number(v: &Value) -> Option<f64> {
    match *v {
        Value::Integer(i) => Some(i as f64),
        Value::Float(f) => Some(f),
        _ => None,
    }
}

/// An array of exactly 3 numbers; on failure, what was found instead.
fn vec3(v: &Value) -> std::result::Result<DVec3, String> {
    let Value::Array(a) = v else {
        return Err(describe(v));
    };
    if a.len() != 3 {
        return Err(describe(v));
    }
    let mut out = [0.0; 3];
    for (i, (o, e)) in out.iter_mut().zip(a).enumerate() {
        *o = number(e).ok_or_else(|| format!("{} at index {i}", describe(e)))?;
        if !o.is_finite() {
            return Err(format!("{o:?} at index {i}"));
        }
    }
    Ok(DVec3::from_array(out))
}
