//! `--frames N|A..|..B|A..B`: the one parser of frame ranges (render and export).

use std::ops::Range;

/// A parsed `--frames` value, before the scene's frame count is known. Indices are frame
/// numbers (frame `i` is at time `i / fps` unless `--cycles` retimes the clip).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSpec {
    /// `N`: the one frame N.
    One(usize),
    /// `A..B`, `A..` or `..B`: half-open, A included (default 0), B excluded (default: the
    /// scene's frame count).
    Span(Option<usize>, Option<usize>),
}

const FORMS: &str =
    "expected N (one frame), A..B (A included, B excluded), A.. or ..B, e.g. 0..240";

/// Parses `N`, `A..B`, `A..` or `..B` (whole numbers ≥ 0; `..` alone is refused).
pub fn parse_frames(s: &str) -> Result<FrameSpec, String> {
    let num = |x: &str, which: &str| -> Result<usize, String> {
        x.trim().parse::<usize>().map_err(|_| {
            format!("--frames `{s}`: {which} `{x}` is not a whole number ≥ 0; {FORMS}")
        })
    };
    let Some((a, b)) = s.split_once("..") else {
        if s.trim().is_empty() || !s.trim().bytes().all(|c| c.is_ascii_digit()) {
            return Err(format!("--frames `{s}`: {FORMS}"));
        }
        return Ok(FrameSpec::One(num(s, "frame")?));
    };
    let (a, b) = (a.trim(), b.trim());
    if a.is_empty() && b.is_empty() {
        return Err(format!("--frames `{s}`: give at least one end; {FORMS}"));
    }
    let a = (!a.is_empty()).then(|| num(a, "start")).transpose()?;
    let b = (!b.is_empty()).then(|| num(b, "end")).transpose()?;
    if let (Some(a), Some(b)) = (a, b) {
        if a >= b {
            return Err(format!(
                "--frames `{s}`: the range is empty or reversed; A must be less than B"
            ));
        }
    }
    Ok(FrameSpec::Span(a, b))
}

impl FrameSpec {
    /// The half-open range of frames for a clip of `count` frames, checked against it.
    pub fn resolve(&self, count: usize) -> Result<Range<usize>, String> {
        let (a, b) = match *self {
            FrameSpec::One(n) => (n, n.saturating_add(1)),
            FrameSpec::Span(a, b) => (a.unwrap_or(0), b.unwrap_or(count)),
        };
        if a >= count {
            return Err(format!(
                "--frames {}: frame {a} is past the last frame; the scene has frames 0..{count}",
                self
            ));
        }
        if b > count {
            return Err(format!(
                "--frames {a}..{b}: the range ends past the last frame; the scene has frames 0..{count}"
            ));
        }
        Ok(a..b)
    }
}

impl std::fmt::Display for FrameSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            FrameSpec::One(n) => write!(f, "{n}"),
            FrameSpec::Span(a, b) => {
                if let Some(a) = a {
                    write!(f, "{a}")?;
                }
                f.write_str("..")?;
                if let Some(b) = b {
                    write!(f, "{b}")?;
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_parses_and_resolves() {
        let r = |s: &str, n: usize| parse_frames(s).and_then(|f| f.resolve(n));
        assert_eq!(r("100", 300), Ok(100..101));
        assert_eq!(r(" 7 ", 300), Ok(7..8));
        assert_eq!(r("100..", 300), Ok(100..300));
        assert_eq!(r("..40", 300), Ok(0..40));
        assert_eq!(r("10..20", 300), Ok(10..20));
        assert_eq!(r("0..300", 300), Ok(0..300));
        assert_eq!(r("299", 300), Ok(299..300));
        assert_eq!(parse_frames("3..").map(|f| f.to_string()), Ok("3..".into()));
        assert_eq!(parse_frames("..3").map(|f| f.to_string()), Ok("..3".into()));
    }

    #[test]
    fn bad_forms_say_what_is_expected() {
        let e = |s: &str| parse_frames(s).expect_err(s);
        assert!(e("..").contains("at least one end"));
        assert!(e("").contains("expected N"));
        assert!(e("1-4").contains("expected N"));
        assert!(e("-3..4").contains("start `-3` is not a whole number"));
        assert!(e("5..x").contains("end `x` is not a whole number"));
        assert!(e("5..5").contains("the range is empty or reversed"));
        assert!(e("9..3").contains("the range is empty or reversed"));
        assert!(e("99999999999999999999999..1").contains("is not a whole number"));
        assert!(e("1.5").contains("expected N"));
    }

    #[test]
    fn ranges_outside_the_scene_are_refused() {
        let r = |s: &str, n: usize| parse_frames(s).and_then(|f| f.resolve(n));
        assert!(r("300", 300).unwrap_err().contains("past the last frame"));
        assert!(r("300..", 300).unwrap_err().contains("past the last frame"));
        assert!(r("299..301", 300)
            .unwrap_err()
            .contains("the range ends past the last frame; the scene has frames 0..300"));
        assert!(r("..301", 300).unwrap_err().contains("0..300"));
    }
}
