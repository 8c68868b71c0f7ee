//! Per-clip overlay data: the trajectory, contact and HUD samples and the footprints a
//! clip's frames draw, sampled from the walk plan once before the frames.

use std::ops::Range;

use glam::DVec3;

use crate::gait::plan::Contact;
use crate::gait::WalkPlan;
use crate::motion::Animator;
use crate::render::hud::HudCurves;
use crate::render::{legs_of, ClipData, Footprint, Samples, TrailPath};
use crate::scene::{Hud, Scene, Trail};
use crate::skeleton::Side;

/// Step of the trajectory and contact samples, s (a 60 Hz grid, finer for faster clips).
fn sample_step(fps: f64) -> f64 {
    (1.0 / fps).min(1.0 / 60.0)
}

/// Knee flexion of `side` at `t` from the plan's targets, degrees: the law of cosines on
/// the hip–ankle distance (what the leg's IK solves exactly).
fn knee_flexion(plan: &WalkPlan, side: Side, t: f64) -> f64 {
    let hip = plan.hip(side, &plan.pelvis_world(t));
    let d = hip.distance(plan.foot_world(side, t).ankle);
    let rig = plan.rig(side);
    let (a, b) = (rig.upper_length(), rig.lower_length());
    let inner = ((a * a + b * b - d * d) / (2.0 * a * b))
        .clamp(-1.0, 1.0)
        .acos();
    180.0 - inner.to_degrees()
}

/// The curve HUD's values at the sample positions `window` (those its window reaches in
/// the clip's frames), and an axis that fits one cycle of the walk's steady stretch (its
/// fastest and most flexed part), so it does not depend on the frames rendered.
fn hud_curves(plan: &WalkPlan, s: &Samples, hud: Hud, window: Range<usize>) -> HudCurves {
    let n = s.pelvis.len();
    let speed = |pts: &[DVec3], k: usize| -> f64 {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        if b == a {
            return 0.0;
        }
        pts[a].distance(pts[b]) / ((b - a) as f64 * s.dt)
    };
    let values: Vec<[f64; 2]> = match hud {
        Hud::None => return HudCurves::default(),
        Hud::AnkleSpeed => window
            .clone()
            .map(|k| [speed(&s.left, k), speed(&s.right, k)])
            .collect(),
        Hud::Knee => window
            .clone()
            .map(|k| {
                let t = s.time(k);
                [
                    knee_flexion(plan, Side::Left, t),
                    knee_flexion(plan, Side::Right, t),
                ]
            })
            .collect(),
    };
    let p = plan.params();
    let (s0, _) = plan.steady_span();
    let t0 = if s0.is_finite() { s0 } else { plan.origin() };
    let steps = 200;
    let dt = p.t_cycle / steps as f64;
    let peak = (0..=steps)
        .map(|i| {
            let t = t0 + i as f64 * dt;
            match hud {
                Hud::AnkleSpeed => Side::BOTH
                    .iter()
                    .map(|&side| {
                        let a = plan.foot_world(side, t - 0.5 * s.dt).ankle;
                        let b = plan.foot_world(side, t + 0.5 * s.dt).ankle;
                        a.distance(b) / s.dt
                    })
                    .fold(0.0f64, f64::max),
                _ => Side::BOTH
                    .iter()
                    .map(|&side| knee_flexion(plan, side, t))
                    .fold(0.0f64, f64::max),
            }
        })
        .fold(0.0f64, f64::max);
    let (axis_max, grid_step) = HudCurves::axis_for(peak);
    HudCurves {
        first: window.start,
        values,
        axis_max,
        grid_step,
    }
}

/// Builds the per-clip render data for a range of frames of `scene`.
/// `times` are the scene times of the range's first and last frames, s.
pub(crate) fn clip_data(scene: &Scene, animator: &Animator, times: (f64, f64)) -> ClipData {
    let sk = &scene.skeleton;
    let legs = legs_of(sk);
    let hip_width = match legs {
        [Some(l), Some(r)] => (sk.rest()[l.hip] - sk.rest()[r.hip]).length(),
        _ => 0.0,
    }
    .max(0.05 * sk.height());
    let mut clip = ClipData {
        legs,
        hip_width,
        ..ClipData::default()
    };
    let Some(plan) = animator.plan() else {
        return clip;
    };
    if let (crate::scene::View::Top, Some(route)) = (scene.camera.view, plan.route()) {
        // Every 5 cm (the line drops steps under 2 px when drawn).
        let n = (route.length() / 0.05).ceil().max(1.0) as usize;
        clip.route = (0..=n)
            .map(|i| route.frame(route.length() * i as f64 / n as f64).origin)
            .collect();
    }
    let fps = scene.fps;
    let (t_a, t_b) = times;
    let o = &scene.overlay;
    let mut back: f64 = 0.0;
    let mut fwd: f64 = 0.0;
    let mut want = false;
    match o.trail {
        Trail::None => {}
        Trail::Seconds(s) => {
            back = back.max(s);
            want = true;
        }
        // The whole path is sampled on its own, thinned with age (`TrailPath`).
        Trail::All => {
            clip.path = TrailPath::new(sample_step(fps), times, |t| {
                [
                    plan.foot_world(Side::Left, t).ankle,
                    plan.foot_world(Side::Right, t).ankle,
                    plan.pelvis_world(t).position,
                ]
            });
        }
    }
    if o.phase_strip || o.hud != Hud::None {
        back = back.max(0.5 * o.phase_window);
        fwd = fwd.max(0.5 * o.phase_window);
        want = true;
    }
    if want {
        let dt = sample_step(fps);
        // One sample more at either end than any frame of the range reads: the HUD's
        // ankle speed is a central difference, which would turn one-sided at the ends and
        // make a frame depend on the range it was rendered in.
        let k0 = ((t_a - back) / dt).floor() as i64 - 1;
        let k1 = ((t_b + fwd) / dt).ceil() as i64 + 1;
        let n = (k1 - k0 + 1).max(0) as usize;
        let mut s = Samples {
            first: k0,
            dt,
            left: Vec::with_capacity(n),
            right: Vec::with_capacity(n),
            pelvis: Vec::with_capacity(n),
            stance: Vec::with_capacity(n),
        };
        for k in k0..=k1 {
            let t = k as f64 * dt;
            let l = plan.foot_world(Side::Left, t);
            let r = plan.foot_world(Side::Right, t);
            s.left.push(l.ankle);
            s.right.push(r.ankle);
            s.pelvis.push(plan.pelvis_world(t).position);
            s.stance
                .push([l.contact != Contact::Swing, r.contact != Contact::Swing]);
        }
        let half = 0.5 * o.phase_window;
        let window = s.range(t_a - half, t_b + half);
        clip.hud = hud_curves(plan, &s, o.hud, window);
        clip.samples = s;
    }
    if scene.look.footprints {
        // The print of the foot of `side` as it is at `at`, shown from `t` on (when it is
        // flat there).
        let print = |side: Side, t: f64, at: f64| -> Option<Footprint> {
            let [heel, _, toe] = plan.foot_points(side);
            let foot = plan.foot_world(side, at);
            let (Contact::Flat, Some(q)) = (foot.contact, foot.rotation) else {
                return None;
            };
            let flat = |v: DVec3| DVec3::new(v.x, 0.0, v.z);
            Some(Footprint {
                t,
                side,
                heel: flat(foot.ankle + q * heel),
                toe: flat(foot.ankle + q * toe),
            })
        };
        for side in Side::BOTH {
            // Every plant from the one the foot stands on at t = 0 to the last one that has
            // begun (a standing position before a start shows from the first frame).
            for (t_hs, t_flat) in plan.plants_between(side, 0.0, t_b) {
                // A turn on the spot moves a standing foot: its print is where it stood at
                // the clip's start (the turns' steps add their own below).
                let at = if plan.has_turns() && !t_hs.is_finite() {
                    0.0
                } else {
                    t_flat
                };
                clip.footprints.extend(print(side, t_hs, at));
            }
        }
        // Each turning step's, just after its touch down.
        for (t_down, side) in plan.turn_plants() {
            if t_down <= t_b {
                clip.footprints.extend(print(side, t_down, t_down + 1e-6));
            }
        }
        clip.footprints.sort_by(|a, b| a.t.total_cmp(&b.t));
    }
    clip
}
