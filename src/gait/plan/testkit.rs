//! Walks for the plan's unit tests.

use super::WalkPlan;
use crate::scene;

/// A steady walk at 1.3 m/s.
pub(super) const STEADY: &str = r#"<scene duration="4"><walk velocity="1.3"/></scene>"#;
/// The same walk starting from standing at 0.5 s and stopping from 4 s.
pub(super) const START_STOP: &str = r#"<scene duration="8"><walk velocity="1.3" start="standing" start-at="0.5" stop-at="4"/></scene>"#;

/// The same walk with a steady stretch between the start and a stop from 12 s.
pub(super) const LONG: &str = r#"<scene duration="16"><walk velocity="1.3" start="standing" start-at="0.5" stop-at="12"/></scene>"#;

/// The plan of a scene given as XML text.
pub(super) fn plan_of(xml: &str) -> WalkPlan {
    let sc = scene::parse(
        xml.as_bytes(),
        std::path::Path::new("t.xml"),
        std::path::Path::new("."),
    )
    .expect("scene");
    WalkPlan::new(&sc.skeleton, sc.walk.expect("walk").params).expect("plan")
}

/// `n + 1` evenly spaced times from `a` to `b` inclusive, s.
pub(super) fn times(a: f64, b: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..=n).map(move |i| a + (b - a) * i as f64 / n as f64)
}
