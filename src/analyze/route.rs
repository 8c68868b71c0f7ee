//! Per-step measures of a walk along a route (`<walk><route>`), on the drawn figure:
//! which foot is inside the turn, its step length and width, the pelvis's heading error
//! against the route and its distance from it, the trunk's lean into the turn and the
//! planted foot's slide.

use std::fmt::Write as _;

use glam::DVec3;

use crate::gait::route::Route;
use crate::gait::Contact;
use crate::hanim::JointName;
use crate::motion::{Animator, FrameState};
use crate::scene::Scene;
use crate::skeleton::Side;

/// One step on a route: from the heel strike of one foot to the next heel strike of the
/// other.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteStep {
    /// Heel strike that ends the step, s.
    pub t: f64,
    /// The foot that lands.
    pub side: Side,
    /// Whether that foot is on the inside of the turn there (the route's curvature
    /// towards its side); `None` where the route is straight (|κ| < 0.01 /m).
    pub inner: Option<bool>,
    /// Step length along the landing foot's own track: half the distance from its previous
    /// plant to this one (its stride), m — on a curve the inner track is shorter by
    /// 1 − κd than the route's and the outer longer (the step from the other foot's plant,
    /// along the route's heading, is the same for both).
    pub length: f64,
    /// Step width: the same across the heading, m.
    pub width: f64,
    /// Largest difference of the pelvis's yaw averaged over the step from the route's
    /// heading, degrees (+ turned left of it).
    pub heading_error: f64,
    /// Largest horizontal distance of the pelvis (root joint) from the route over the
    /// step, m.
    pub lateral: f64,
    /// Mean lean of the trunk line (hip midpoint → shoulder midpoint) over the step,
    /// degrees, + towards the inside of the turn (to the left on a straight).
    pub lean: f64,
    /// Horizontal travel of the landing foot's pivots (heel, then toe tip) over its
    /// stance from this heel strike, mm.
    pub slide_mm: f64,
}

/// The route's arc length nearest to `p` (horizontal), searched around `guess` (m).
pub(super) fn nearest_s(route: &Route, p: DVec3, guess: f64) -> f64 {
    let mut best = (f64::INFINITY, guess);
    let mut s = (guess - 1.0).max(-1.0);
    while s <= guess + 1.0 {
        let o = route.frame(s).origin;
        let d = (o.x - p.x).hypot(o.z - p.z);
        if d < best.0 {
            best = (d, s);
        }
        s += 0.002;
    }
    best.1
}

fn wrap(a: f64) -> f64 {
    a - (a / std::f64::consts::TAU).round() * std::f64::consts::TAU
}

/// The per-step measures of `scene`'s walk along its route, sampled at `rate` Hz; empty
/// without a route.
pub fn route_steps(scene: &Scene, animator: &Animator, rate: f64) -> Vec<RouteStep> {
    let (Some(plan), Some(route)) = (animator.plan(), animator.plan().and_then(|p| p.route()))
    else {
        return Vec::new();
    };
    let sk = &scene.skeleton;
    let joints = [
        JointName::LHip,
        JointName::RHip,
        JointName::LShoulder,
        JointName::RShoulder,
    ]
    .map(|j| sk.index_of(j));
    let (Some(lh), Some(rh), Some(ls), Some(rs)) = (joints[0], joints[1], joints[2], joints[3])
    else {
        return Vec::new();
    };
    let (Some(ll), Some(rl)) = (sk.leg(Side::Left), sk.leg(Side::Right)) else {
        return Vec::new();
    };
    // Heel strikes of both feet within the scene, with each plant (flat-foot ankle).
    let mut strikes: Vec<(f64, Side, DVec3)> = Vec::new();
    for side in Side::BOTH {
        for (t_hs, t_flat) in plan.plants_between(side, 0.0, scene.duration) {
            if t_hs.is_finite() && t_hs >= 0.0 && t_hs <= scene.duration {
                strikes.push((t_hs, side, plan.foot_world(side, t_flat).ankle));
            }
        }
    }
    strikes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    let mut st = FrameState::new(sk);
    let dt = 1.0 / rate;
    let mut guess = 0.0;
    let mut last: [Option<DVec3>; 2] = [None, None];
    for w in strikes.windows(2) {
        let ((t0, s0, p0), (t1, s1, p1)) = (w[0], w[1]);
        last[s0.index()] = Some(p0);
        if s0 == s1 {
            continue;
        }
        let Some(before) = last[s1.index()] else {
            continue;
        };
        let mid = 0.5 * (p0 + p1);
        let sm = nearest_s(route, mid, guess);
        let f = route.frame(sm);
        let left = DVec3::new(f.yaw.cos(), 0.0, -f.yaw.sin());
        let d = p1 - p0;
        let kappa = route.curvature_smoothed(sm);
        let inner = (kappa.abs() >= 0.01).then_some((kappa > 0.0) == (s1 == Side::Left));
        // Over the step: pelvis yaw against the route, distance from it, trunk lean.
        let (mut yaw_sum, mut lean_sum, mut count) = (0.0, 0.0, 0.0);
        let mut lateral: f64 = 0.0;
        let mut g = sm;
        let mut t = t0;
        while t < t1 {
            animator.sample(sk, t, &mut st);
            let pos = &st.world.pos;
            g = nearest_s(route, pos[0], g);
            let fr = route.frame(g);
            let o = fr.origin;
            lateral = lateral.max((pos[0].x - o.x).hypot(pos[0].z - o.z));
            let fwd = st.world.rot[0] * DVec3::Z;
            yaw_sum += wrap(fwd.x.atan2(fwd.z) - fr.yaw);
            let l = DVec3::new(fr.yaw.cos(), 0.0, -fr.yaw.sin());
            let v = 0.5 * (pos[ls] + pos[rs]) - 0.5 * (pos[lh] + pos[rh]);
            lean_sum += v.dot(l).atan2(v.y);
            count += 1.0;
            t += dt;
        }
        guess = g;
        let count = f64::max(count, 1.0);
        // The landing foot's stance: its pivots must not move.
        let leg = if s1 == Side::Left { &ll } else { &rl };
        let (mut heel, mut toe): (Option<DVec3>, Option<DVec3>) = (None, None);
        let mut slide: f64 = 0.0;
        let mut t = t1;
        loop {
            animator.sample(sk, t, &mut st);
            let contact = st.walk.feet[s1.index()].contact;
            if contact == Contact::Swing || t > scene.duration {
                break;
            }
            let hp = sk.site_world(leg.heel, &st.world);
            let tp = sk.site_world(leg.toe, &st.world);
            let mut hold = |a: &mut Option<DVec3>, p: DVec3| {
                let q = *a.get_or_insert(p);
                slide = slide.max((p.x - q.x).hypot(p.z - q.z));
            };
            match contact {
                Contact::Heel => hold(&mut heel, hp),
                Contact::Flat => {
                    hold(&mut heel, hp);
                    hold(&mut toe, tp);
                }
                _ => hold(&mut toe, tp),
            }
            t += dt;
        }
        let sign = if kappa < 0.0 { -1.0 } else { 1.0 };
        out.push(RouteStep {
            t: t1,
            side: s1,
            inner,
            length: 0.5 * (p1 - before).length(),
            width: d.dot(left).abs(),
            heading_error: (yaw_sum / count).to_degrees(),
            lateral,
            lean: sign * (lean_sum / count).to_degrees(),
            slide_mm: slide * 1000.0,
        });
    }
    out
}

/// The steps as text lines (a table), for `strider analyze`.
pub fn to_text(steps: &[RouteStep]) -> String {
    let mut s = String::new();
    if steps.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "route steps        t s    foot   side    length m  width m  heading °  off route m  lean °  slide mm"
    );
    for r in steps {
        let _ =
            writeln!(
            s,
            "                 {:6.2}  {:5}  {:6}  {:8.4}  {:7.4}  {:9.2}  {:11.4}  {:6.2}  {:8.4}",
            r.t,
            if r.side == Side::Left { "left" } else { "right" },
            match r.inner {
                Some(true) => "inner",
                Some(false) => "outer",
                None => "-",
            },
            r.length,
            r.width,
            r.heading_error,
            r.lateral,
            r.lean,
            r.slide_mm
        );
    }
    s
}

/// The steps as a JSON array.
pub fn to_json(steps: &[RouteStep]) -> String {
    let items: Vec<String> = steps
        .iter()
        .map(|r| {
            format!(
                "{{\"t_s\":{:.4},\"foot\":\"{}\",\"inner\":{},\"length_m\":{:.5},\"width_m\":{:.5},\"heading_error_deg\":{:.4},\"off_route_m\":{:.5},\"lean_deg\":{:.4},\"slide_mm\":{:.5}}}",
                r.t,
                if r.side == Side::Left { "left" } else { "right" },
                r.inner.map_or("null".to_string(), |b| b.to_string()),
                r.length,
                r.width,
                r.heading_error,
                r.lateral,
                r.lean,
                r.slide_mm
            )
        })
        .collect();
    format!("[{}]", items.join(","))
}
