//! Per-step measures of a walk on ramps and stairs (`<ground>`), on the drawn figure: how
//! the foot meets the surface at contact, how high the toe passes over each step edge,
//! and the knee, hip and stance of each cycle.

use std::fmt::Write as _;

use glam::DVec3;

use crate::gait::Contact;
use crate::motion::{Animator, FrameState};
use crate::scene::Scene;
use crate::skeleton::Side;

/// One step on the terrain, measured from its contact to the foot's next contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerrainStep {
    /// Contact time, s (the first sample with the foot down after a swing).
    pub t: f64,
    /// The foot.
    pub side: Side,
    /// Height of the surface under the foot's centre at contact, m.
    pub surface: f64,
    /// The foot's lowest point (heel or toe tip) above the surface under it at contact,
    /// mm (negative: inside the terrain).
    pub contact_mm: f64,
    /// Which point lands first: `"heel"` or `"toe"` (the lower of the two above the
    /// surface under each).
    pub first: &'static str,
    /// Least height of the sole (heel → ball → toe tip) over a step edge under it in the
    /// swing before, m — an edge counts while more than a centimetre inside the sole's
    /// length (`None` when it passed none).
    pub edge_clearance: Option<f64>,
    /// Peak knee flexion over the stance from this contact, degrees.
    pub stance_knee_peak: f64,
    /// Peak knee flexion over the swing before this contact, degrees.
    pub swing_knee_peak: f64,
    /// Peak hip flexion (thigh forward of the vertical) over the cycle, degrees.
    pub hip_flexion_peak: f64,
    /// Stance as a percentage of this foot's cycle (to its next contact; `None` for the
    /// last).
    pub stance_pct: Option<f64>,
}

/// The steps of `scene`'s walk on its terrain, sampled at `rate` Hz; empty on flat ground.
pub fn terrain_steps(scene: &Scene, animator: &Animator, rate: f64) -> Vec<TerrainStep> {
    let t = &scene.ground.terrain;
    if t.is_flat() || animator.plan().is_none() {
        return Vec::new();
    }
    let sk = &scene.skeleton;
    let dt = 1.0 / rate;
    let n = (scene.duration * rate).round() as usize;
    let mut st = FrameState::new(sk);
    let mut out = Vec::new();
    // Per sample and foot: down, heel, toe tip, knee flexion, thigh angle, ball — both
    // feet from one pass over the clip.
    type Row = (bool, DVec3, DVec3, f64, f64, DVec3);
    let legs = Side::BOTH.map(|side| sk.leg(side).map(|l| (side, l)));
    let mut per_foot: [Vec<Row>; 2] = [Vec::with_capacity(n + 1), Vec::with_capacity(n + 1)];
    for i in 0..=n {
        animator.sample(sk, i as f64 * dt, &mut st);
        for (side, leg) in legs.iter().flatten() {
            let p = &st.world.pos;
            let (hip, knee, ankle) = (p[leg.hip], p[leg.knee], p[leg.ankle]);
            let flex = (knee - hip).angle_between(ankle - knee).to_degrees();
            let thigh = knee - hip;
            per_foot[side.index()].push((
                st.walk.feet[side.index()].contact != Contact::Swing,
                sk.site_world(leg.heel, &st.world),
                sk.site_world(leg.toe, &st.world),
                flex,
                thigh.z.atan2(-thigh.y).to_degrees(),
                ankle + st.world.rot[leg.ankle] * (leg.ball - sk.rest()[leg.ankle]),
            ));
        }
    }
    for (side, _) in legs.iter().flatten() {
        let side = *side;
        let rows = &per_foot[side.index()];
        let contacts: Vec<usize> = (1..rows.len())
            .filter(|&i| rows[i].0 && !rows[i - 1].0)
            .collect();
        for (c, &i) in contacts.iter().enumerate() {
            let (_, heel, toe, _, _, _) = rows[i];
            let above = |p: DVec3| p.y - t.height(p.z, p.x);
            let (h, o) = (above(heel), above(toe));
            let mid = 0.5 * (heel + toe);
            // The swing before: from the last sample down before it.
            let lift = (0..i).rev().find(|&k| rows[k].0).map_or(0, |k| k + 1);
            let mut clearance: Option<f64> = None;
            for &(_, heel, toe, _, _, ball) in &rows[lift..i] {
                let sole = [heel, ball, toe];
                let lo = sole.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
                let hi = sole.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
                for e in t.edges() {
                    if e.s < lo + 0.01 || e.s > hi - 0.01 {
                        continue;
                    }
                    for w in sole.windows(2) {
                        let (a, b) = (w[0], w[1]);
                        let (za, zb) = (a.z.min(b.z), a.z.max(b.z));
                        if e.s < za || e.s > zb || zb - za < 1e-9 {
                            continue;
                        }
                        let y = a.y + (b.y - a.y) * (e.s - a.z) / (b.z - a.z);
                        let c = y - e.top;
                        clearance = Some(clearance.map_or(c, |m: f64| m.min(c)));
                    }
                }
            }
            let next = contacts.get(c + 1).copied();
            let end = next.unwrap_or(rows.len());
            let off = (i..end).find(|&k| !rows[k].0).unwrap_or(end);
            let peak = |r: std::ops::Range<usize>, f: fn(&Row) -> f64| {
                rows[r].iter().map(f).fold(f64::NEG_INFINITY, f64::max)
            };
            out.push(TerrainStep {
                t: i as f64 * dt,
                side,
                surface: t.height(mid.z, mid.x),
                contact_mm: h.min(o) * 1000.0,
                first: if o < h { "toe" } else { "heel" },
                edge_clearance: clearance,
                stance_knee_peak: peak(i..off.max(i + 1), |r| r.3),
                swing_knee_peak: peak(lift.min(i)..i.max(lift + 1).min(rows.len()), |r| r.3),
                hip_flexion_peak: peak(lift.min(i)..end, |r| r.4),
                stance_pct: next.map(|j| 100.0 * (off - i) as f64 / (j - i) as f64),
            });
        }
    }
    out.sort_by(|a, b| a.t.total_cmp(&b.t));
    out
}

/// The steps as a table (empty off terrain).
pub fn to_text(steps: &[TerrainStep]) -> String {
    let mut s = String::new();
    if steps.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "terrain steps      t s    foot   surface m  contact mm  first  edge clear cm  knee stance/swing °  hip °  stance %"
    );
    for r in steps {
        let _ = writeln!(
            s,
            "                 {:6.2}  {:5}  {:9.3}  {:10.2}  {:5}  {:>13}  {:8.1} / {:5.1}  {:5.1}  {:>8}",
            r.t,
            if r.side == Side::Left { "left" } else { "right" },
            r.surface,
            r.contact_mm,
            r.first,
            r.edge_clearance
                .map_or("-".to_string(), |c| format!("{:.1}", c * 100.0)),
            r.stance_knee_peak,
            r.swing_knee_peak,
            r.hip_flexion_peak,
            r.stance_pct.map_or("-".to_string(), |p| format!("{p:.1}")),
        );
    }
    s
}

/// The steps as a JSON array.
pub fn to_json(steps: &[TerrainStep]) -> String {
    let num = |v: Option<f64>, k: f64| v.map_or("null".to_string(), |x| format!("{:.4}", x * k));
    let items: Vec<String> = steps
        .iter()
        .map(|r| {
            format!(
                "{{\"t_s\":{:.4},\"foot\":\"{}\",\"surface_m\":{:.4},\"contact_mm\":{:.4},\"first\":\"{}\",\"edge_clearance_m\":{},\"stance_knee_peak_deg\":{:.3},\"swing_knee_peak_deg\":{:.3},\"hip_flexion_peak_deg\":{:.3},\"stance_pct\":{}}}",
                r.t,
                if r.side == Side::Left { "left" } else { "right" },
                r.surface,
                r.contact_mm,
                r.first,
                num(r.edge_clearance, 1.0),
                r.stance_knee_peak,
                r.swing_knee_peak,
                r.hip_flexion_peak,
                num(r.stance_pct, 1.0),
            )
        })
        .collect();
    format!("[{}]", items.join(","))
}
