//! `strider schema` (the scene format's XSD, checked with xmllint against every shipped
//! scene), `strider completions` and `strider man`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{assert_success, stderr, strider, TempDir};

/// Every subcommand of the command line.
const SUBCOMMANDS: [&str; 14] = [
    "render",
    "info",
    "ik",
    "analyze",
    "export",
    "plot",
    "report",
    "check",
    "plan",
    "join",
    "validate",
    "schema",
    "completions",
    "man",
];

fn run(args: &[&str]) -> Output {
    strider().args(args).output().expect("run strider")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Whether xmllint is installed (it has no `-version` that exits 0 everywhere; `--version`
/// does).
fn have_xmllint() -> bool {
    Command::new("xmllint")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `xmllint --noout --schema XSD FILES…`.
fn xmllint(xsd: &Path, files: &[PathBuf]) -> Output {
    Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(xsd)
        .args(files)
        .output()
        .expect("run xmllint")
}

fn shipped_scenes() -> Vec<PathBuf> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(common::repo_path("scenes"))
        .expect("scenes")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    scenes.sort();
    scenes
}

#[test]
fn schema_is_printed_and_written_atomically() {
    let o = run(&["schema"]);
    assert_success(&o);
    let xsd = stdout(&o);
    assert!(xsd.starts_with("<?xml"), "{xsd}");
    assert_eq!(xsd, strider::scene::SCHEMA);
    // Every element of the format is declared.
    for el in [
        "scene",
        "figure",
        "walk",
        "camera",
        "image",
        "look",
        "overlay",
        "path",
        "point",
        "velocity",
        "distance",
        "key",
        "keyframes",
        "goal",
    ] {
        assert!(xsd.contains(&format!("name=\"{el}\"")), "<{el}> missing");
    }
    let dir = TempDir::new("schema-out");
    let out = dir.join("scene.xsd");
    let o = run(&["schema", "-o", out.to_str().expect("utf-8 path")]);
    assert_success(&o);
    assert_eq!(std::fs::read_to_string(&out).expect("written"), xsd);
    assert_eq!(common::temporaries(&dir), Vec::<String>::new());
}

#[test]
fn every_shipped_scene_validates_against_the_schema() {
    if !have_xmllint() {
        eprintln!("skipped: xmllint not installed (apt-get install libxml2-utils)");
        return;
    }
    let dir = TempDir::new("schema-xmllint");
    let xsd = dir.join("scene.xsd");
    std::fs::write(&xsd, strider::scene::SCHEMA).expect("write xsd");
    let scenes = shipped_scenes();
    assert!(scenes.len() > 10);
    let o = xmllint(&xsd, &scenes);
    assert!(o.status.success(), "{}", stderr(&o));
    // The built-in scene too.
    let builtin = dir.join("builtin.xml");
    std::fs::write(&builtin, strider::scene::DEFAULT_SCENE).expect("write");
    let o = xmllint(&xsd, &[builtin]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_scenes_fail_the_schema() {
    if !have_xmllint() {
        eprintln!("skipped: xmllint not installed (apt-get install libxml2-utils)");
        return;
    }
    let dir = TempDir::new("schema-bad");
    let xsd = dir.join("scene.xsd");
    std::fs::write(&xsd, strider::scene::SCHEMA).expect("write xsd");
    for (name, xml, what) in [
        (
            "attr.xml",
            "<scene><walk velocty=\"1.3\"/></scene>",
            "velocty",
        ),
        ("element.xml", "<scene><walkk/></scene>", "walkk"),
        ("range.xml", "<scene fps=\"2000\"/>", "fps"),
        (
            "colour.xml",
            "<scene><image background=\"red\"/></scene>",
            "background",
        ),
        (
            "choice.xml",
            "<scene><camera view=\"left\"/></scene>",
            "view",
        ),
        (
            "required.xml",
            "<scene><goal joint=\"l_wrist\" x=\"0\" y=\"1\" z=\"0\"/></scene>",
            "t",
        ),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, xml).expect("write");
        let o = xmllint(&xsd, &[p]);
        assert!(!o.status.success(), "{name} passed the schema");
        assert!(stderr(&o).contains(what), "{name}: {}", stderr(&o));
        // The loader refuses each of them too.
        let o = run(&["validate", dir.join(name).to_str().expect("utf-8")]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
    }
}

#[test]
fn bash_completion_names_every_subcommand() {
    let o = run(&["completions", "bash"]);
    assert_success(&o);
    let script = stdout(&o);
    assert!(script.contains("_strider()"), "{script}");
    for sub in SUBCOMMANDS {
        // Its case in the dispatch, and its name among the words offered after `strider`.
        assert!(
            script.contains(&format!("strider,{sub})")),
            "{sub}: no case"
        );
        let top = script
            .lines()
            .find(|l| l.contains("opts=\"") && l.contains(" render "))
            .expect("the top-level words");
        assert!(
            top.split_whitespace().any(|w| w == sub),
            "{sub} not offered: {top}"
        );
    }
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        let o = run(&["completions", shell]);
        assert_success(&o);
        assert!(stdout(&o).contains("render"), "{shell}");
    }
    let o = run(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn man_page_starts_with_th_and_names_every_subcommand() {
    let o = run(&["man"]);
    assert_success(&o);
    let page = stdout(&o);
    let th = page
        .lines()
        .find(|l| !l.starts_with(".ie") && !l.starts_with(".el"));
    assert!(th.is_some_and(|l| l.starts_with(".TH strider 1")), "{page}");
    for sub in SUBCOMMANDS {
        assert!(
            page.contains(&format!("strider\\-{sub}")),
            "{sub} not in the man page"
        );
    }
    let dir = TempDir::new("man-out");
    let out = dir.join("man1");
    let o = run(&["man", "-o", out.to_str().expect("utf-8")]);
    assert_success(&o);
    let mut want: Vec<String> = SUBCOMMANDS
        .iter()
        .map(|s| format!("strider-{s}.1"))
        .chain(["strider.1".to_string()])
        .collect();
    want.sort();
    assert_eq!(common::files_in(&out), want);
    let render = std::fs::read_to_string(out.join("strider-render.1")).expect("page");
    assert!(render.contains(".TH strider-render 1"), "{render}");
    assert!(render.contains("\\-\\-frames"), "{render}");
}

#[test]
fn unknown_flags_are_usage_errors() {
    for args in [
        &["schema", "--bogus"][..],
        &["man", "--bogus"],
        &["completions"],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
}
