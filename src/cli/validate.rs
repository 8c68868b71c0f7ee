//! `strider validate SCENE... [--json]`: checks scene files without rendering them.

use std::fmt::Write as _;
use std::path::PathBuf;

use strider::scene::validate::{validate_file, Report};

use strider::json;

/// Exit codes of `strider validate`, shown under its `--help`.
pub const VALIDATE_HELP: &str = "\
Every error found is printed (`error: FILE:LINE:COL: …`), then the warnings a render would
print, then one line per file. Each part of a scene (the root, <figure>, <walk>, <camera>,
<image>, the script, <look>, <overlay>) is checked on its own, so independent mistakes are
reported together; an XML syntax error ends the check of its file.

Exit codes:
  0    every scene is valid (warnings allowed)
  1    a scene has an error (or cannot be read)
  2    usage error: no scene given, an unknown flag";

/// `strider validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Scene files (XML).
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// Print one JSON object instead of text: `{"valid": …, "files": [{"file", "valid",
    /// "errors": [{"line", "column", "message"}], "warnings": […]}]}`.
    #[arg(long)]
    pub json: bool,
}

/// Runs `strider validate`; returns the exit code.
pub fn main(args: &ValidateArgs, figure_dirs: &[PathBuf]) -> i32 {
    let reports: Vec<Report> = args
        .scenes
        .iter()
        .map(|p| validate_file(p, figure_dirs))
        .collect();
    let valid = reports.iter().all(Report::is_valid);
    if args.json {
        println!("{}", to_json(&reports));
    } else {
        for r in &reports {
            for e in &r.errors {
                eprintln!("error: {e}");
            }
            for w in &r.warnings {
                eprintln!("{w}");
            }
        }
        for r in &reports {
            match r.errors.len() {
                0 if r.warnings.is_empty() => println!("{}: valid", r.file),
                0 => println!("{}: valid, {} warning(s)", r.file, r.warnings.len()),
                n => println!("{}: invalid, {n} error(s)", r.file),
            }
        }
    }
    if valid {
        0
    } else {
        1
    }
}

/// The reports as one JSON object.
fn to_json(reports: &[Report]) -> String {
    let mut out = String::new();
    let valid = reports.iter().all(Report::is_valid);
    let _ = write!(out, "{{\"valid\":{valid},\"files\":[");
    for (i, r) in reports.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(
            out,
            "{{\"file\":{},\"valid\":{},\"errors\":[",
            json::string(&r.file),
            r.is_valid()
        );
        for (j, e) in r.errors.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            let (line, col) = e
                .loc
                .as_ref()
                .map_or(("null".to_string(), "null".to_string()), |l| {
                    (l.line.to_string(), l.col.to_string())
                });
            let _ = write!(
                out,
                "{{\"line\":{line},\"column\":{col},\"message\":{}}}",
                json::string(&e.message)
            );
        }
        out.push_str("],\"warnings\":[");
        for (j, w) in r.warnings.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            out.push_str(&json::string(w));
        }
        out.push_str("]}");
    }
    out.push_str("]}");
    out
}
