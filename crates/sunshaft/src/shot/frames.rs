//! Frame ranges as render managers write them: `1-240`, `1-240x2` (every second frame),
//! `1,5,10-20`, `12` (a still), and negative frames (`-10--1`); `1-240:2` (Open Job
//! Description's and Deadline's way of writing a step) reads as `1-240x2`.

/// The frames of a shot: distinct, in increasing order, never empty.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frames(Vec<i64>);

/// The most frames one range may name (a typo like `1-10000000` is an error, not a day of
/// work queued).
pub const MAX_FRAMES: usize = 1_000_000;

impl Frames {
    /// Parses a frame list: comma-separated items, each `N`, `A-B` or `A-BxS` (from A to B
    /// inclusive in steps of S ≥ 1, A ≤ B; also `A-B:S`). Whitespace around items is ignored. The error says
    /// what is wrong with which item.
    pub fn parse(text: &str) -> Result<Frames, String> {
        let mut frames = Vec::new();
        if text.trim().is_empty() {
            return Err("no frames (expected e.g. \"1-240\", \"1-240x2\", \"1,5,10-20\" or \"12\")".into());
        }
        for item in text.split(',') {
            let item = item.trim();
            let (range, step) = match item.split_once(['x', 'X', ':']) {
                Some((r, s)) if !r.trim().is_empty() && !s.trim().is_empty() => {
                    let step: i64 =
                        s.trim().parse().map_err(|_| format!("`{item}`: the step `{s}` is not an integer"))?;
                    if step < 1 {
                        return Err(format!("`{item}`: the step must be >= 1 (found {step})"));
                    }
                    (r.trim(), step)
                }
                // No step, or half of one (`x`, `1-5x`): read as a range, which it is not.
                _ => (item, 1),
            };
            let (first, last) = split_range(range)
                .ok_or_else(|| format!("`{item}` is not a frame, a range `A-B` or a stepped range `A-BxS`"))?;
            if last < first {
                return Err(format!("`{item}`: the last frame comes before the first"));
            }
            let count = (i128::from(last) - i128::from(first)) / i128::from(step) + 1;
            if frames.len() as i128 + count > MAX_FRAMES as i128 {
                return Err(format!("`{item}`: more than {MAX_FRAMES} frames"));
            }
            frames.extend((first..=last).step_by(step as usize));
        }
        frames.sort_unstable();
        frames.dedup();
        Ok(Frames(frames))
    }

    /// One frame.
    pub fn single(frame: i64) -> Frames {
        Frames(vec![frame])
    }

    /// The frames of `list` (any order, repeats dropped); `None` if it is empty.
    pub fn from_list(mut list: Vec<i64>) -> Option<Frames> {
        list.sort_unstable();
        list.dedup();
        (!list.is_empty()).then_some(Frames(list))
    }

    /// The frames, increasing.
    pub fn as_slice(&self) -> &[i64] {
        &self.0
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Never true (a frame list names at least one frame); for clippy's sake.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether this is more than one frame.
    pub fn is_sequence(&self) -> bool {
        self.0.len() > 1
    }
}

/// `N` or `A-B` (either may be negative: `-5`, `-10--1`, `-3-4`).
fn split_range(text: &str) -> Option<(i64, i64)> {
    if let Ok(n) = text.parse::<i64>() {
        return Some((n, n));
    }
    // The separating `-` is the first one that is not a sign (not at the start).
    let cut = text.char_indices().skip(1).find(|&(_, c)| c == '-').map(|(i, _)| i)?;
    let (a, b) = (text[..cut].trim(), text[cut + 1..].trim());
    Some((a.parse().ok()?, b.parse().ok()?))
}

impl std::fmt::Display for Frames {
    /// Compactly: runs as `A-B`, the rest as single frames (`1-5,8,10-12`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        let mut i = 0;
        while i < self.0.len() {
            let mut j = i;
            while j + 1 < self.0.len() && self.0[j + 1] == self.0[j] + 1 {
                j += 1;
            }
            parts.push(if j == i { self.0[i].to_string() } else { format!("{}-{}", self.0[i], self.0[j]) });
            i = j + 1;
        }
        write!(f, "{}", parts.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(text: &str) -> Vec<i64> {
        Frames::parse(text).unwrap().0
    }

    #[test]
    fn ranges_steps_lists_and_singles() {
        assert_eq!(frames("1-5"), [1, 2, 3, 4, 5]);
        assert_eq!(frames("1-9x2"), [1, 3, 5, 7, 9]);
        assert_eq!(frames("1-10x4"), [1, 5, 9]);
        assert_eq!(frames("1-10:4"), [1, 5, 9], "OpenJD's step");
        assert_eq!(frames("3-3"), [3], "an OpenJD chunk of one frame");
        assert_eq!(frames("1, 5,10-12"), [1, 5, 10, 11, 12]);
        assert_eq!(frames("12"), [12]);
        assert_eq!(frames("3,1-3"), [1, 2, 3], "sorted, each once");
        assert_eq!(frames("-2-1"), [-2, -1, 0, 1]);
        assert_eq!(frames("-10--8"), [-10, -9, -8]);
        assert_eq!(Frames::parse("1-240").unwrap().len(), 240);
        assert!(Frames::parse("1-240").unwrap().is_sequence());
        assert!(!Frames::parse("7").unwrap().is_sequence());
    }

    #[test]
    fn bad_ranges_say_what_is_wrong() {
        let err = |t: &str| Frames::parse(t).unwrap_err();
        assert!(err("10-1").contains("before the first"), "{}", err("10-1"));
        assert!(err("").contains("no frames"));
        assert!(err("1-5x0").contains("step must be >= 1"));
        assert!(err("1-5xq").contains("not an integer"));
        assert!(err("a-b").contains("`a-b` is not a frame"));
        assert!(err("x").contains("`x` is not a frame"));
        assert!(err("1-5x").contains("`1-5x` is not a frame"));
        assert!(err("1,,2").contains("`` is not a frame"));
        assert!(err("1-99999999").contains("more than"));
        assert!(err("0-9223372036854775807").contains("more than"));
        assert!(err("-9223372036854775808-9223372036854775807").contains("more than"));
    }

    #[test]
    fn display_is_compact_and_parses_back() {
        for text in ["1-5,8,10-12", "7", "-3--1,4"] {
            let f = Frames::parse(text).unwrap();
            assert_eq!(f.to_string(), text);
            assert_eq!(Frames::parse(&f.to_string()).unwrap(), f);
        }
        assert_eq!(Frames::parse("1-9x2").unwrap().to_string(), "1,3,5,7,9");
        assert_eq!(Frames::from_list(vec![3, 1, 2, 2, 7]).unwrap().to_string(), "1-3,7");
        assert!(Frames::from_list(vec![]).is_none());
    }
}
