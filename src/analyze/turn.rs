//! Per-turn measures of the turns on the spot (`<walk><turn>`), on the drawn figure: how
//! many steps each takes, how far a planted foot moves, and how far the figure turned.

use std::fmt::Write as _;

use glam::DVec3;

use crate::gait::Contact;
use crate::motion::{Animator, FrameState};
use crate::scene::Scene;
use crate::skeleton::Side;

/// One turn on the spot, measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnReport {
    /// Start of its span, s.
    pub from: f64,
    /// End of its span, s.
    pub to: f64,
    /// The turn asked for, degrees (+ to the left).
    pub angle: f64,
    /// Steps taken: lift offs of either foot within the span.
    pub steps: usize,
    /// The pelvis's heading after the turn minus before it, degrees (within ±180° of
    /// `angle`).
    pub turned: f64,
    /// Most a planted foot's heel or toe tip moved while it was down, mm.
    pub slide_mm: f64,
    /// Closest the two ankles came in the ground plane, m.
    pub closest_ankles_m: f64,
}

fn wrap(a: f64) -> f64 {
    a - (a / std::f64::consts::TAU).round() * std::f64::consts::TAU
}

fn heading(st: &FrameState) -> f64 {
    let f = st.world.rot[0] * DVec3::Z;
    f.x.atan2(f.z)
}

/// The turns of `scene`'s walk sampled at `rate` Hz; empty without any.
pub fn turns(scene: &Scene, animator: &Animator, rate: f64) -> Vec<TurnReport> {
    let Some(plan) = animator.plan() else {
        return Vec::new();
    };
    let sk = &scene.skeleton;
    let legs = Side::BOTH.map(|s| sk.leg(s));
    let [Some(ll), Some(rl)] = legs else {
        return Vec::new();
    };
    let mut st = FrameState::new(sk);
    let dt = 1.0 / rate;
    let mut out = Vec::new();
    for (from, to, angle, _) in plan.turn_windows() {
        animator.sample(sk, from - dt, &mut st);
        let before = heading(&st);
        let mut steps = 0;
        let mut slide: f64 = 0.0;
        let mut closest = f64::INFINITY;
        let mut anchor: [Option<(DVec3, DVec3)>; 2] = [None, None];
        let n = ((to - from) / dt).ceil() as usize;
        for i in 0..=n {
            animator.sample(sk, from + i as f64 * dt, &mut st);
            let ankles = [ll.ankle, rl.ankle].map(|j| st.world.pos[j]);
            closest = closest.min((ankles[0].x - ankles[1].x).hypot(ankles[0].z - ankles[1].z));
            for (side, leg) in Side::BOTH.into_iter().zip([&ll, &rl]) {
                let k = side.index();
                if st.walk.feet[k].contact == Contact::Swing {
                    if anchor[k].take().is_some() {
                        steps += 1;
                    }
                    continue;
                }
                let heel = sk.site_world(leg.heel, &st.world);
                let toe = sk.site_world(leg.toe, &st.world);
                let (h0, t0) = *anchor[k].get_or_insert((heel, toe));
                slide = slide.max(h0.distance(heel)).max(t0.distance(toe));
            }
        }
        animator.sample(sk, to + dt, &mut st);
        out.push(TurnReport {
            from,
            to,
            angle: angle.to_degrees(),
            steps,
            // The turn's own sign for a half turn (±180° are the same heading).
            turned: (angle + wrap(heading(&st) - before - angle)).to_degrees(),
            slide_mm: slide * 1000.0,
            closest_ankles_m: closest,
        });
    }
    out
}

/// The turns as a table (empty without any).
pub fn to_text(turns: &[TurnReport]) -> String {
    let mut s = String::new();
    if turns.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "turns on the spot  from s   to s   angle °  steps  turned °  planted slide mm  closest ankles m"
    );
    for r in turns {
        let _ = writeln!(
            s,
            "                 {:6.2} {:6.2}  {:8.1}  {:5}  {:8.2}  {:16.4}  {:16.3}",
            r.from, r.to, r.angle, r.steps, r.turned, r.slide_mm, r.closest_ankles_m
        );
    }
    s
}

/// The turns as a JSON array.
pub fn to_json(turns: &[TurnReport]) -> String {
    let items: Vec<String> = turns
        .iter()
        .map(|r| {
            format!(
                "{{\"from_s\":{:.4},\"to_s\":{:.4},\"angle_deg\":{:.3},\"steps\":{},\"turned_deg\":{:.4},\"slide_mm\":{:.5},\"closest_ankles_m\":{:.4}}}",
                r.from, r.to, r.angle, r.steps, r.turned, r.slide_mm, r.closest_ankles_m
            )
        })
        .collect();
    format!("[{}]", items.join(","))
}
