//! The report page's HTML: fixed layout, fixed number formats, every image a `data:` URI.
//!
//! The top of the page (the title bar, the scrubber and the clip, the figures) has fixed
//! pixel sizes, so where its images lie does not depend on the fonts of the browser that
//! shows it (a screenshot of it can be compared across machines).

use std::fmt::Write as _;

use super::base64;
use super::Contents;
use crate::plot::{self, XQuantity};

/// Width of a figure on the page, pixels (half of the PNG's).
const FIG_W: u32 = plot::WIDTH / 2;
/// Height of a figure on the page, pixels.
const FIG_H: u32 = plot::HEIGHT / 2;

/// `s` with the characters HTML gives a meaning escaped (for text and attribute values).
pub(super) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn png_uri(png: &[u8]) -> String {
    format!("data:image/png;base64,{}", base64::encode(png))
}

/// The rows of `strider analyze`'s text: (measure, value); a line without a name of its
/// own continues the previous measure (an empty name).
pub(super) fn analysis_rows(text: &str) -> Vec<(String, String)> {
    /// The width of the name column in [`crate::GaitReport::to_text`].
    const NAME: usize = 19;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let chars: Vec<char> = line.chars().collect();
            let split = if chars.len() > NAME && chars[NAME - 1] == ' ' {
                Some(NAME)
            } else {
                line.find("  ").map(|b| line[..b].chars().count())
            };
            match split {
                Some(k) => {
                    let name: String = chars[..k].iter().collect();
                    let value: String = chars[k..].iter().collect();
                    (name.trim().to_string(), value.trim().to_string())
                }
                None => (line.trim().to_string(), String::new()),
            }
        })
        .collect()
}

/// The whole page.
pub(super) fn page(c: &Contents) -> String {
    let (w, h) = c.size;
    let title = escape(&c.title);
    let mut s = String::new();
    let first = c.frames.first();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>strider report: {title}</title>\n<style>\n\
         body{{margin:0;padding:0 16px 32px;font:14px/1.4 sans-serif;color:#222;background:#fff}}\n\
         header{{height:48px;overflow:hidden}}\n\
         h1{{margin:0;font-size:20px;line-height:48px;white-space:nowrap}}\n\
         #viewer{{display:flex;gap:16px;height:{vh}px;overflow:hidden}}\n\
         #viewer img{{display:block;width:{w}px;height:{h}px}}\n\
         #scrub{{display:block;width:{w}px;height:20px;margin:8px 0 0;padding:0}}\n\
         .label{{height:20px;line-height:20px;margin:4px 0 0;overflow:hidden;white-space:nowrap;width:{w}px;font-size:13px;color:#555}}\n\
         #figures{{display:grid;grid-template-columns:repeat(auto-fill,{fw}px);gap:12px;margin:16px 0 0}}\n\
         .fig{{position:relative;width:{fw}px;height:{fh}px;margin:0}}\n\
         .fig img{{display:block;width:{fw}px;height:{fh}px}}\n\
         .marker{{position:absolute;width:2px;margin-left:-1px;background:#d62728;pointer-events:none}}\n\
         h2{{font-size:17px;margin:28px 0 8px}}\n\
         #sheet{{max-width:100%;height:auto}}\n\
         table{{border-collapse:collapse;font-size:13px}}\n\
         td{{padding:2px 12px 2px 0;vertical-align:top}}\n\
         td:first-child{{white-space:nowrap;color:#555}}\n\
         footer{{margin-top:24px;font-size:12px;color:#777}}\n\
         </style>\n</head>\n<body>\n",
        vh = h + 56,
        fw = FIG_W,
        fh = FIG_H,
    );
    let _ = write!(
        s,
        "<header><h1>strider report: {title}</h1></header>\n<section id=\"viewer\">\n\
         <div class=\"player\">\n<img id=\"frame\" width=\"{w}\" height=\"{h}\" alt=\"frame\" src=\"{}\">\n\
         <input id=\"scrub\" type=\"range\" min=\"0\" max=\"{}\" value=\"0\" step=\"1\" aria-label=\"frame\">\n\
         <p class=\"label\" id=\"frame-label\">{}</p>\n</div>\n",
        first.map(|f| png_uri(&f.png)).unwrap_or_default(),
        c.frames.len().saturating_sub(1),
        first
            .map(|f| frame_label(f.index, f.time, f.cycle_pct))
            .unwrap_or_default(),
    );
    let _ = write!(
        s,
        "<div class=\"clip\">\n<img id=\"clip\" width=\"{w}\" height=\"{h}\" alt=\"the clip\" src=\"data:image/apng;base64,{}\">\n\
         <p class=\"label\">clip: {} frames, {} frames/s</p>\n</div>\n</section>\n",
        base64::encode(&c.apng),
        c.frames.len(),
        number(c.clip_fps),
    );
    s.push_str("<section id=\"figures\">\n");
    for (axis, png) in &c.figures {
        let pct_x = |px: f32| 100.0 * f64::from(px) / f64::from(plot::WIDTH);
        let pct_y = |px: f32| 100.0 * f64::from(px) / f64::from(plot::HEIGHT);
        let (left, right) = (pct_x(axis.left), pct_x(axis.right));
        let (top, bottom) = (pct_y(axis.top), pct_y(axis.bottom));
        let q = match axis.quantity {
            XQuantity::Time => "time",
            XQuantity::CyclePercent => "cycle",
        };
        let at = first.map(|f| match axis.quantity {
            XQuantity::Time => f.time,
            XQuantity::CyclePercent => f.cycle_pct,
        });
        let (marker_left, shown) = match at {
            Some(v) => {
                let f = (v - axis.lo) / (axis.hi - axis.lo);
                (left + f * (right - left), (0.0..=1.0).contains(&f))
            }
            None => (left, false),
        };
        let name = axis.name.trim_end_matches(".png");
        let _ = write!(
            s,
            "<figure class=\"fig\" id=\"fig-{name}\" data-q=\"{q}\" data-lo=\"{:.6}\" data-hi=\"{:.6}\" \
             data-left=\"{left:.4}\" data-right=\"{right:.4}\">\n\
             <img width=\"{FIG_W}\" height=\"{FIG_H}\" alt=\"{name}\" src=\"{}\">\n\
             <div class=\"marker\" style=\"left:{marker_left:.4}%;top:{top:.4}%;height:{:.4}%;display:{}\"></div>\n\
             </figure>\n",
            axis.lo,
            axis.hi,
            png_uri(png),
            bottom - top,
            if shown { "block" } else { "none" },
        );
    }
    s.push_str("</section>\n");
    let _ = write!(
        s,
        "<h2>Contact sheet</h2>\n<p>{} frames spread over the scene's {} (frames {}).</p>\n\
         <img id=\"sheet\" alt=\"contact sheet\" src=\"{}\">\n",
        c.sheet_indices.len(),
        plural(c.scene_frames, "frame"),
        c.sheet_indices
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        png_uri(&c.sheet),
    );
    s.push_str("<h2>Analysis</h2>\n<p>What <code>strider analyze</code> measures on the posed figure.</p>\n<table id=\"analysis\">\n");
    for (name, value) in analysis_rows(&c.analysis) {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td></tr>",
            escape(&name),
            escape(&value)
        );
    }
    s.push_str("</table>\n");
    let _ = writeln!(
        s,
        "<footer>strider {} · frames {w}×{h} at {} frames/s · the marker shows the scrubber's frame: \
         on the ankle figures at its time, on the others at its place in the left gait cycle</footer>",
        env!("CARGO_PKG_VERSION"),
        number(c.fps),
    );
    s.push_str("<script>\n\"use strict\";\n");
    let list = |v: Vec<String>| v.join(",");
    let _ = writeln!(
        s,
        "var I=[{}];",
        list(c.frames.iter().map(|f| f.index.to_string()).collect())
    );
    let _ = writeln!(
        s,
        "var T=[{}];",
        list(c.frames.iter().map(|f| format!("{:.4}", f.time)).collect())
    );
    let _ = writeln!(
        s,
        "var P=[{}];",
        list(
            c.frames
                .iter()
                .map(|f| format!("{:.3}", f.cycle_pct))
                .collect()
        )
    );
    s.push_str("var F=[\n");
    for (k, f) in c.frames.iter().enumerate() {
        let sep = if k + 1 == c.frames.len() { "" } else { "," };
        let _ = writeln!(s, "\"{}\"{sep}", png_uri(&f.png));
    }
    s.push_str("];\n");
    s.push_str(SCRIPT);
    s.push_str("</script>\n</body>\n</html>\n");
    s
}

/// The scrubber: shows frame `n` and moves every figure's marker to it.
const SCRIPT: &str = r#"(function () {
  var scrub = document.getElementById("scrub");
  var img = document.getElementById("frame");
  var label = document.getElementById("frame-label");
  var figs = document.querySelectorAll(".fig");
  function show(n) {
    n = Math.max(0, Math.min(F.length - 1, Math.round(n) || 0));
    scrub.value = String(n);
    img.src = F[n];
    label.textContent = "frame " + I[n] + " \u00b7 " + T[n].toFixed(3) + " s \u00b7 " +
      P[n].toFixed(1) + " % of the gait cycle";
    for (var k = 0; k < figs.length; k++) {
      var d = figs[k].dataset;
      var v = d.q === "time" ? T[n] : P[n];
      var lo = +d.lo, hi = +d.hi, l = +d.left, r = +d.right;
      var f = (v - lo) / (hi - lo);
      var m = figs[k].querySelector(".marker");
      if (f < 0 || f > 1) {
        m.style.display = "none";
      } else {
        m.style.display = "block";
        m.style.left = (l + f * (r - l)).toFixed(4) + "%";
      }
    }
    document.body.setAttribute("data-frame", String(n));
  }
  scrub.addEventListener("input", function () { show(+scrub.value); });
  var hash = /frame=(\d+)/.exec(location.hash);
  show(hash ? +hash[1] : 0);
  document.body.setAttribute("data-scrubber", "ready");
})();
"#;

/// The scrubber's text under the frame.
fn frame_label(index: usize, time: f64, pct: f64) -> String {
    format!("frame {index} · {time:.3} s · {pct:.1} % of the gait cycle")
}

/// A number with at most three decimals, trailing zeros dropped (`30`, `7.5`).
fn number(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

fn plural(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
    }

    #[test]
    fn analysis_lines_become_rows() {
        let text = "cadence              105.48 steps/min\n\
                    thorax \u{2212} pelvis    rotation range 17.6°\n\
                    legs (geometric)   knee 3.9°\n\
                    \x20                  hip range 49.7°\n";
        let rows = analysis_rows(text);
        assert_eq!(
            rows,
            vec![
                ("cadence".to_string(), "105.48 steps/min".to_string()),
                (
                    "thorax \u{2212} pelvis".to_string(),
                    "rotation range 17.6°".to_string()
                ),
                ("legs (geometric)".to_string(), "knee 3.9°".to_string()),
                (String::new(), "hip range 49.7°".to_string()),
            ]
        );
    }

    #[test]
    fn numbers_drop_trailing_zeros() {
        assert_eq!(number(30.0), "30");
        assert_eq!(number(7.5), "7.5");
        assert_eq!(number(29.97), "29.97");
    }
}
