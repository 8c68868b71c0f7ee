//! Walks for the plan's unit tests.

use super::WalkPlan;
use crate::scene;

/// A steady walk at 1.3 m/s.
pub(super) const STEADY: &str = r#"<scene duration="4"><walk velocity="1.3"/></scene>"#;
/// The same walk starting from standing at 0.5 s and stopping from 4 s.
pub(super) const START_STOP: &str = r#"<scene duration="8"><walk velocity="1.3" start="standing" start-at="0.5" stop-at="4"/></scene>"#;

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
