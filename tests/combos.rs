//! Route, speed keys and terrain each work on the straight one-speed walk; the pairs that
//! are not built yet are refused at load with the element's position, never walked as
//! something else.

mod common;

use common::{stderr, strider, TempDir};

fn validate_xml(xml: &str) -> (Option<i32>, String) {
    let dir = TempDir::new("combos");
    let p = dir.path().join("s.xml");
    std::fs::write(&p, xml).expect("write scene");
    let o = strider()
        .arg("validate")
        .arg(&p)
        .output()
        .expect("run strider");
    (
        o.status.code(),
        stderr(&o) + &String::from_utf8_lossy(&o.stdout),
    )
}

const ROUTE: &str =
    r#"<route><point x="0" z="0"/><point x="0" z="4"/><point x="2" z="8"/></route>"#;
const STAIRS: &str =
    r#"<ground><stairs riser="0.17" tread="0.3" count="4" start="2" direction="up"/></ground>"#;

#[test]
fn a_route_with_speed_keys_is_valid() {
    // Long enough to walk the change and stop at its end.
    let route = r#"<route><point x="0" z="0"/><point x="0" z="6"/><point x="3" z="14"/></route>"#;
    let xml = format!(
        "<scene duration=\"16\">\n<walk velocity=\"1.3\">{route}\n<speed t=\"3\" velocity=\"0.9\"/></walk>\n</scene>\n"
    );
    let (code, err) = validate_xml(&xml);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn terrain_with_a_route_or_speed_keys_is_refused_at_the_ground() {
    for walk in [
        format!("<walk velocity=\"1.3\">{ROUTE}</walk>"),
        "<walk velocity=\"1.3\"><speed t=\"3\" velocity=\"0.9\"/></walk>".to_string(),
    ] {
        let xml = format!("<scene duration=\"6\">\n{walk}\n{STAIRS}\n</scene>\n");
        let (code, err) = validate_xml(&xml);
        assert_eq!(code, Some(1), "{err}");
        assert!(err.contains(":3:"), "names the <ground> line: {err}");
        assert!(err.contains("cannot be combined"), "{err}");
    }
}

#[test]
fn each_alone_is_valid() {
    for body in [
        format!("<walk velocity=\"1.3\">{ROUTE}</walk>"),
        "<walk velocity=\"1.3\"><speed t=\"3\" velocity=\"0.9\"/></walk>".to_string(),
        format!("<walk velocity=\"1.3\"/>\n{STAIRS}"),
    ] {
        let xml = format!("<scene duration=\"6\">\n{body}\n</scene>\n");
        let (code, err) = validate_xml(&xml);
        assert_eq!(code, Some(0), "{body}: {err}");
    }
}
