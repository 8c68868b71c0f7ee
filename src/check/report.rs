//! Check results as text (for a terminal or a test's panic message), JSON and JUnit XML
//! (for CI systems that show test results).

use crate::json;
use std::fmt::Write as _;
use std::path::Path;

use super::clip::{ClipReport, FrameResult, FrameStatus};
use super::compare::{Budget, Comparison, FrameDiff};

/// Failing frames listed one by one in [`to_text`]; the rest are counted.
const TEXT_FRAMES: usize = 10;

fn diff_text(d: &FrameDiff) -> String {
    let mut s = format!(
        "{} pixels differ ({:.3} %), largest channel difference {}",
        d.differing,
        100.0 * d.ratio(),
        d.max_channel_delta
    );
    if d.anti_aliased > 0 {
        let _ = write!(s, ", {} anti-aliased pixels left out", d.anti_aliased);
    }
    if let Some(b) = d.bbox {
        let _ = write!(s, ", in {}×{} at ({}, {})", b.width, b.height, b.x, b.y);
    }
    s
}

/// One line for a frame.
fn frame_text(f: &FrameResult) -> String {
    let mut s = format!("frame {}: ", f.index);
    match (f.status, &f.diff) {
        (FrameStatus::Missing, _) => {
            let _ = write!(s, "no reference {}", f.reference.display());
        }
        (FrameStatus::Created, _) => {
            let _ = write!(s, "wrote the missing reference {}", f.reference.display());
        }
        (FrameStatus::Updated, _) => {
            let _ = write!(s, "rewrote the reference {}", f.reference.display());
        }
        (_, Some(d)) => s.push_str(&diff_text(d)),
        (status, None) => s.push_str(status.name()),
    }
    if let Some(p) = &f.diff_image {
        let _ = write!(s, "; diff {}", p.display());
    }
    if let Some(p) = &f.candidate {
        let _ = write!(s, "; candidate {}", p.display());
    }
    s
}

/// A summary of one clip: a first line with the verdict and counts, then one indented
/// line per failing (and per written) frame, at most ten of each kind listed.
pub fn to_text(report: &ClipReport) -> String {
    let total = report.frames.len();
    let (differ, missing) = (
        report.count(FrameStatus::Differ),
        report.count(FrameStatus::Missing),
    );
    let written = report.count(FrameStatus::Created) + report.count(FrameStatus::Updated);
    let mut out = format!(
        "{}: {} {} of {total} frame(s) {}..{} against {} ({})",
        report.name,
        if report.passed() { "ok" } else { "FAILED" },
        if report.passed() {
            format!("{}", report.count(FrameStatus::Match) + written)
        } else {
            format!("{differ} differing, {missing} missing")
        },
        report.range.start,
        report.range.end,
        report.references.display(),
        report.comparison.describe()
    );
    if let Some(f) = report.first_failure() {
        let _ = write!(out, "; first failing frame {}", f.index);
    }
    if written > 0 {
        let _ = write!(out, "; wrote {written} reference(s)");
    }
    out.push('\n');
    for pick in [
        |f: &FrameResult| f.status.failed(),
        |f: &FrameResult| matches!(f.status, FrameStatus::Created | FrameStatus::Updated),
    ] {
        let picked: Vec<&FrameResult> = report.frames.iter().filter(|f| pick(f)).collect();
        for f in picked.iter().take(TEXT_FRAMES) {
            let _ = writeln!(out, "  {}", frame_text(f));
        }
        if picked.len() > TEXT_FRAMES {
            let _ = writeln!(out, "  … and {} more", picked.len() - TEXT_FRAMES);
        }
    }
    out
}

fn json_path(p: &Path) -> String {
    json::string(&p.to_string_lossy())
}

fn json_opt_path(p: &Option<std::path::PathBuf>) -> String {
    p.as_deref().map_or_else(|| "null".to_string(), json_path)
}

/// A finite number as JSON (`null` otherwise).
fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".to_string()
    }
}

fn json_budget(b: Budget) -> String {
    match b {
        Budget::Count(n) => format!("{{\"max_pixels\":{n}}}"),
        Budget::Ratio(r) => format!("{{\"max_ratio\":{}}}", json_num(r)),
    }
}

/// The comparison as a JSON object: `{"mode":"exact"}`, `{"mode":"tolerance",
/// "threshold":2,"budget":{"max_pixels":10}}`, `{"mode":"perceptual","threshold":0.1,
/// "aa":true,"budget":{"max_ratio":0.001}}`.
pub fn comparison_json(c: &Comparison) -> String {
    match *c {
        Comparison::Exact => "{\"mode\":\"exact\"}".to_string(),
        Comparison::Tolerance { threshold, budget } => format!(
            "{{\"mode\":\"tolerance\",\"threshold\":{threshold},\"budget\":{}}}",
            json_budget(budget)
        ),
        Comparison::Perceptual {
            threshold,
            aa,
            budget,
        } => format!(
            "{{\"mode\":\"perceptual\",\"threshold\":{},\"aa\":{aa},\"budget\":{}}}",
            json_num(threshold),
            json_budget(budget)
        ),
    }
}

fn frame_json(f: &FrameResult) -> String {
    let mut s = format!(
        "{{\"frame\":{},\"status\":{},\"reference\":{}",
        f.index,
        json::string(f.status.name()),
        json_path(&f.reference)
    );
    if let Some(d) = &f.diff {
        let bbox = d.bbox.map_or_else(
            || "null".to_string(),
            |b| {
                format!(
                    "{{\"x\":{},\"y\":{},\"width\":{},\"height\":{}}}",
                    b.x, b.y, b.width, b.height
                )
            },
        );
        let _ = write!(
            s,
            ",\"differing_pixels\":{},\"ratio\":{},\"anti_aliased_pixels\":{},\
             \"max_channel_delta\":{},\"bbox\":{bbox}",
            d.differing,
            json_num(d.ratio()),
            d.anti_aliased,
            d.max_channel_delta
        );
    }
    let _ = write!(
        s,
        ",\"diff\":{},\"candidate\":{}}}",
        json_opt_path(&f.diff_image),
        json_opt_path(&f.candidate)
    );
    s
}

fn clip_json(r: &ClipReport) -> String {
    let first = r
        .first_failure()
        .map_or_else(|| "null".to_string(), |f| f.index.to_string());
    let counts = [
        FrameStatus::Match,
        FrameStatus::Differ,
        FrameStatus::Missing,
        FrameStatus::Created,
        FrameStatus::Updated,
    ]
    .iter()
    .map(|s| format!("\"{}\":{}", s.name(), r.count(*s)))
    .collect::<Vec<_>>()
    .join(",");
    let frames = r
        .frames
        .iter()
        .map(frame_json)
        .collect::<Vec<_>>()
        .join(",");
    format!(
        "{{\"name\":{},\"scene\":{},\"references\":{},\"frames\":{{\"start\":{},\"end\":{}}},\
         \"passed\":{},\"first_failing_frame\":{first},\"counts\":{{{counts}}},\
         \"comparison\":{},\"frame_results\":[{frames}]}}",
        json::string(&r.name),
        json::string(&r.scene),
        json_path(&r.references),
        r.range.start,
        r.range.end,
        r.passed(),
        comparison_json(&r.comparison)
    )
}

/// All clips as one JSON object (one line): `{"passed":…,"clips":[…]}`; each clip with its
/// name, scene, reference directory, frame range, `passed`, `first_failing_frame` (the
/// first frame that differs or has no reference, or `null`), counts per status, the
/// comparison and `frame_results`: per frame its status, reference path, and (where a
/// reference was compared) `differing_pixels`, `ratio`, `anti_aliased_pixels`,
/// `max_channel_delta` (0–255) and `bbox` (`{x,y,width,height}` in pixels from the top
/// left, or `null`), and the `diff` and `candidate` files written (or `null`).
pub fn to_json(reports: &[ClipReport]) -> String {
    let passed = reports.iter().all(ClipReport::passed);
    let clips = reports.iter().map(clip_json).collect::<Vec<_>>().join(",");
    format!("{{\"passed\":{passed},\"clips\":[{clips}]}}")
}

/// `s` escaped for XML text and attribute values; characters XML 1.0 does not allow are
/// replaced by `?`.
fn xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{fffe}' || c == '\u{ffff}' => out.push('?'),
            c => out.push(c),
        }
    }
    out
}

/// All clips as a JUnit XML document: one `<testsuite>` per clip (named after it, with the
/// scene, references and comparison as properties), one `<testcase>` per frame
/// (`frame_NNNN`), a `<failure>` for each that differs (`type="differ"`) or has no
/// reference (`type="missing"`).
pub fn to_junit(reports: &[ClipReport]) -> String {
    let tests: usize = reports.iter().map(|r| r.frames.len()).sum();
    let failures: usize = reports
        .iter()
        .map(|r| r.frames.iter().filter(|f| f.status.failed()).count())
        .sum();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<testsuites name=\"strider check\" tests=\"{tests}\" failures=\"{failures}\" errors=\"0\">"
    );
    for r in reports {
        let fails = r.frames.iter().filter(|f| f.status.failed()).count();
        let _ = writeln!(
            out,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{fails}\" errors=\"0\" skipped=\"0\">",
            xml(&r.name),
            r.frames.len()
        );
        out.push_str("    <properties>\n");
        for (k, v) in [
            ("scene", r.scene.clone()),
            ("references", r.references.to_string_lossy().into_owned()),
            ("comparison", r.comparison.describe()),
        ] {
            let _ = writeln!(out, "      <property name=\"{k}\" value=\"{}\"/>", xml(&v));
        }
        out.push_str("    </properties>\n");
        for f in &r.frames {
            let name = format!("frame_{:04}", f.index);
            let _ = write!(
                out,
                "    <testcase classname=\"{}\" name=\"{name}\"",
                xml(&format!("strider.check.{}", r.name))
            );
            if f.status.failed() {
                let message = frame_text(f);
                let _ = write!(
                    out,
                    ">\n      <failure type=\"{}\" message=\"{}\">{}</failure>\n    </testcase>\n",
                    f.status.name(),
                    xml(&message),
                    xml(&message)
                );
            } else {
                out.push_str("/>\n");
            }
        }
        out.push_str("  </testsuite>\n");
    }
    out.push_str("</testsuites>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::compare::Rect;

    fn report() -> ClipReport {
        let frame = |index, status, diff| FrameResult {
            index,
            reference: format!("golden/w\"alk/frame_{index:04}.png").into(),
            status,
            diff,
            diff_image: None,
            candidate: None,
        };
        let d = FrameDiff {
            width: 10,
            height: 10,
            differing: 5,
            anti_aliased: 0,
            max_channel_delta: 40,
            bbox: Some(Rect {
                x: 1,
                y: 2,
                width: 3,
                height: 4,
            }),
            passed: false,
        };
        ClipReport {
            name: "w<alk>".into(),
            scene: "scenes/walk.xml".into(),
            references: "golden/walk".into(),
            range: 3..6,
            comparison: Comparison::Exact,
            frames: vec![
                frame(3, FrameStatus::Match, None),
                frame(4, FrameStatus::Differ, Some(d)),
                frame(5, FrameStatus::Missing, None),
            ],
        }
    }

    #[test]
    fn json_names_the_first_failing_frame_and_escapes() {
        let j = to_json(&[report()]);
        assert!(j.starts_with("{\"passed\":false,"), "{j}");
        assert!(j.contains("\"first_failing_frame\":4"), "{j}");
        assert!(j.contains("\"differing_pixels\":5,\"ratio\":0.05"), "{j}");
        assert!(
            j.contains("\"bbox\":{\"x\":1,\"y\":2,\"width\":3,\"height\":4}"),
            "{j}"
        );
        assert!(j.contains("w\\\"alk"), "{j}");
        assert!(
            j.contains("\"counts\":{\"match\":1,\"differ\":1,\"missing\":1,"),
            "{j}"
        );
    }

    #[test]
    fn junit_has_a_case_per_frame_and_a_failure_per_failing_one() {
        let x = to_junit(&[report()]);
        assert!(x.contains("tests=\"3\" failures=\"2\""), "{x}");
        assert_eq!(x.matches("<testcase ").count(), 3);
        assert!(x.contains("<failure type=\"differ\""), "{x}");
        assert!(x.contains("<failure type=\"missing\""), "{x}");
        assert!(x.contains("name=\"w&lt;alk&gt;\""), "{x}");
        assert!(!x.contains("w<alk"), "{x}");
    }

    #[test]
    fn text_says_what_failed() {
        let t = to_text(&report());
        assert!(
            t.starts_with("w<alk>: FAILED 1 differing, 1 missing of 3"),
            "{t}"
        );
        assert!(t.contains("first failing frame 4"), "{t}");
        assert!(t.contains("frame 4: 5 pixels differ (5.000 %), largest channel difference 40, in 3×4 at (1, 2)"), "{t}");
        assert!(t.contains("frame 5: no reference"), "{t}");
    }
}
