//! `strider validate SCENE...`: every scene checked without rendering, all the errors found
//! at once with file:line:column, the render's warnings, exit codes 0 / 1 / 2, `--json`.

mod common;

use std::path::{Path, PathBuf};

use common::{scene_path, stderr, strider, TempDir};

fn write(dir: &Path, name: &str, xml: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, xml).expect("write scene");
    p
}

fn validate(args: &[&std::ffi::OsStr]) -> std::process::Output {
    strider()
        .arg("validate")
        .args(args)
        .output()
        .expect("run strider")
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn every_shipped_scene_is_valid() {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(common::repo_path("scenes"))
        .expect("scenes")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() > 10);
    let args: Vec<&std::ffi::OsStr> = scenes.iter().map(|p| p.as_os_str()).collect();
    let o = validate(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().count(), scenes.len(), "{out}");
    assert!(out.lines().all(|l| l.contains(": valid")), "{out}");
}

#[test]
fn all_errors_of_all_files_are_reported_and_the_exit_code_is_1() {
    let dir = TempDir::new("validate-bad");
    let bad = write(
        &dir,
        "bad.xml",
        "<scene fps=\"0\">\n  <camera veiw=\"side\"/>\n  <image width=\"0\"/>\n  \
         <look shading=\"glossy\"/>\n</scene>\n",
    );
    let syntax = write(
        &dir,
        "syntax.xml",
        "<scene>\n  <walk velocity=\"1.3\">\n</scene>\n",
    );
    let good = scene_path("walk_fast.xml");
    let missing = dir.join("missing.xml");
    let o = validate(&[
        bad.as_ref(),
        good.as_ref(),
        syntax.as_ref(),
        missing.as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    let b = bad.display().to_string();
    for (at, what) in [
        ("1:8", "`fps` = 0"),
        ("2:11", "did you mean `view`"),
        ("3:10", "`width` = 0"),
        ("4:9", "`shading` = `glossy`"),
    ] {
        assert!(
            e.lines()
                .any(|l| l.starts_with(&format!("error: {b}:{at}: ")) && l.contains(what)),
            "{at} {what}:\n{e}"
        );
    }
    assert!(e.contains(&format!("error: {}:", syntax.display())), "{e}");
    assert!(
        e.contains(&format!("error: {}: cannot read", missing.display())),
        "{e}"
    );
    let out = stdout(&o);
    assert!(out.contains(&format!("{b}: invalid, 4 error(s)")), "{out}");
    assert!(out.contains(&format!("{}: valid", good.display())), "{out}");
    assert!(
        out.contains(&format!("{}: invalid, 1 error(s)", syntax.display())),
        "{out}"
    );
    // Nothing was rendered or written.
    assert_eq!(common::files_in(&dir), ["bad.xml", "syntax.xml"]);
}

#[test]
fn warnings_are_printed_and_leave_the_scene_valid() {
    let dir = TempDir::new("validate-warn");
    let s = write(
        &dir,
        "reach.xml",
        "<scene duration=\"2\">\n  <goal joint=\"r_wrist\" t=\"1\" x=\"0\" y=\"5\" z=\"0\"/>\n</scene>\n",
    );
    let o = validate(&[s.as_ref()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("{}:2:3: warning:", s.display())) && e.contains("missed"),
        "{e}"
    );
    assert!(stdout(&o).contains("valid, 1 warning(s)"), "{}", stdout(&o));
}

#[test]
fn json_output_has_positions_messages_and_warnings() {
    let dir = TempDir::new("validate-json");
    let bad = write(
        &dir,
        "bad.xml",
        "<scene>\n  <walk velocty=\"1.3\"/>\n</scene>\n",
    );
    let good = scene_path("walk_slow.xml");
    let o = validate(&["--json".as_ref(), bad.as_ref(), good.as_ref()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().count(), 1, "one JSON object: {out}");
    assert!(
        out.starts_with("{\"valid\":false,\"files\":[{\"file\":"),
        "{out}"
    );
    assert!(
        out.contains(
            "\"errors\":[{\"line\":2,\"column\":9,\"message\":\"unknown attribute `velocty`"
        ),
        "{out}"
    );
    assert!(
        out.contains("\"valid\":true,\"errors\":[],\"warnings\":[]}"),
        "{out}"
    );
    let o = validate(&["--json".as_ref(), good.as_ref()]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).starts_with("{\"valid\":true,"));
}

#[test]
fn usage_errors_exit_2() {
    let o = validate(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("<SCENE>"), "{}", stderr(&o));
    let o = validate(&["--bogus".as_ref(), scene_path("walk_slow.xml").as_ref()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_schema_location_on_the_root_is_accepted() {
    // What an editor needs to find the schema is not an unknown attribute.
    let dir = TempDir::new("validate-xsi");
    let s = write(
        &dir,
        "s.xml",
        "<scene xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" \
         xsi:noNamespaceSchemaLocation=\"scene.xsd\" duration=\"1\"/>\n",
    );
    let o = validate(&[s.as_ref()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
