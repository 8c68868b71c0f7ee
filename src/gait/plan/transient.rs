//! A start from standing and a stop: where the walk is not the steady pattern, the plan
//! overrides it. Each transition has a window of time; in it the pelvis's forward travel
//! follows a distance curve through its positions at the heel strikes, its height a table
//! of the constraint height smoothed in time (cross-faded with the steady series at an end
//! that does not hold), and the swings that touch it are built one by one. The footsteps
//! themselves come from the [`Timeline`](crate::gait::transition::Timeline) (see `steps`).
//!
//! Times in scene seconds, lengths in metres.

use std::collections::{BTreeMap, BTreeSet};

use super::steps::PLANT_LEAD;
use super::swing::SwingPath;
use super::{smoothstep, PlanError, WalkPlan};
use crate::curves::DistanceCurve;
use crate::gait::transition::SETTLE;
use crate::skeleton::Side;

/// The pelvis's forward travel `D(t)` (m, from the rest position) over a transition.
#[derive(Debug, Clone)]
struct Travel {
    curve: DistanceCurve,
    /// The curve also holds before its first key (standing before a start) …
    hold_before: bool,
    /// … and after its last (standing after a stop).
    hold_after: bool,
}

/// The pelvis height over a transition, sampled every `dt` from `t0` (m), and how it joins
/// the steady series at either end.
#[derive(Debug, Clone)]
struct HeightTable {
    t0: f64,
    dt: f64,
    y: Vec<f64>,
    hold_before: bool,
    hold_after: bool,
    /// Length of the cross-fade with the steady series at an end that does not hold, s.
    blend: f64,
}

impl HeightTable {
    fn end(&self) -> f64 {
        self.t0 + self.dt * (self.y.len() - 1) as f64
    }

    /// The table's height at `t` and its weight against the steady series (1 = table).
    fn eval(&self, t: f64) -> Option<(f64, f64)> {
        let (t1, n) = (self.end(), self.y.len());
        if (t < self.t0 && !self.hold_before) || (t > t1 && !self.hold_after) {
            return None;
        }
        let x = ((t - self.t0) / self.dt).clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n - 2);
        let u = x - i as f64;
        // Catmull–Rom through the samples: the height stays C¹ between them.
        let at = |j: isize| self.y[(j.max(0) as usize).min(n - 1)];
        let (p0, p1, p2, p3) = (
            at(i as isize - 1),
            at(i as isize),
            at(i as isize + 1),
            at(i as isize + 2),
        );
        let y = 0.5
            * (2.0 * p1
                + (p2 - p0) * u
                + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u * u
                + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u * u * u);
        let mut w: f64 = 1.0;
        if !self.hold_before {
            w = w.min(smoothstep((t - self.t0) / self.blend));
        }
        if !self.hold_after {
            w = w.min(smoothstep((t1 - t) / self.blend));
        }
        Some((y, w))
    }
}

/// A window of time in which the walk is not the steady pattern, s.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    from: f64,
    to: f64,
    hold_before: bool,
    hold_after: bool,
}

/// The overrides of the steady walk around a start and a stop.
#[derive(Debug, Clone)]
pub(super) struct Transient {
    windows: Vec<Window>,
    travel: Vec<Travel>,
    heights: Vec<HeightTable>,
    /// Swings built for the steps of the transitions, by side and cycle.
    swings: [BTreeMap<i64, SwingPath>; 2],
    /// The cycles whose swings are built for the transitions, by side (known before they
    /// are built, so the stance before each is the same while building and after).
    custom: [BTreeSet<i64>; 2],
    /// The steady walking between the transitions, s: outside every window and every
    /// swing built for one.
    steady: (f64, f64),
}

impl Transient {
    /// The pelvis's forward travel at `t` (m from rest) where a transition's travel curve
    /// is in force.
    pub(super) fn travel_at(&self, t: f64) -> Option<f64> {
        self.travel
            .iter()
            .find(|c| {
                let (a, b) = (c.curve.start(), c.curve.end());
                (t >= a || c.hold_before) && (t <= b || c.hold_after)
            })
            .map(|c| c.curve.distance(t))
    }

    /// A transition's pelvis height at `t` (m) and its weight against the steady series
    /// (1 = the table's), where one is in force.
    pub(super) fn height_at(&self, t: f64) -> Option<(f64, f64)> {
        self.heights.iter().find_map(|table| table.eval(t))
    }

    /// The swing built for a transition that leaves the plant of cycle `k` of `side`.
    pub(super) fn swing(&self, side: Side, k: i64) -> Option<&SwingPath> {
        self.swings[side.index()].get(&k)
    }

    /// Whether the swing leaving the plant of cycle `k` of `side` is one of the
    /// transitions' (so is the pre-swing roll of that stance).
    pub(super) fn is_custom(&self, side: Side, k: i64) -> bool {
        self.custom[side.index()].contains(&k)
    }

    /// The steady walking between the transitions, s (see [`WalkPlan::steady_span`]).
    pub(super) fn steady(&self) -> (f64, f64) {
        self.steady
    }
}

impl WalkPlan {
    /// The pelvis's forward travel at the heel strike of step `j` (m from rest): the hip
    /// of the leading leg `PLANT_LEAD` of the step just taken behind its ankle.
    fn travel_at_step(&self, j: i64) -> f64 {
        let lead = PLANT_LEAD * self.params.step_length * self.timeline.step_fraction(j);
        self.plant_z(j) - self.root_rest.z - self.legs[0].hip_from_root.z - lead
    }

    /// Builds the overrides of the transitions (the steady pattern is already built).
    pub(super) fn build_transient(&mut self) -> Result<(), PlanError> {
        let tl = self.timeline;
        let p = self.params;
        let tc = p.t_cycle;
        let mut windows = Vec::new();
        let mut travel_keys: Vec<Vec<(f64, f64)>> = Vec::new();
        // Travel keys are computed with the transitions in force (the step table).
        self.transient = Some(Transient {
            windows: Vec::new(),
            travel: Vec::new(),
            heights: Vec::new(),
            swings: [BTreeMap::new(), BTreeMap::new()],
            custom: [BTreeSet::new(), BTreeSet::new()],
            steady: (f64::NEG_INFINITY, f64::INFINITY),
        });
        let start_keys = |plan: &WalkPlan, s: f64, to_step: i64| -> Vec<(f64, f64)> {
            let mut keys = vec![(s - 1.0, 0.0), (s, 0.0)];
            keys.extend((0..=to_step).map(|j| (tl.step_time(j), plan.travel_at_step(j))));
            keys
        };
        let stop_keys = |plan: &WalkPlan, from_step: i64, jc: i64| -> Vec<(f64, f64)> {
            let mut keys: Vec<(f64, f64)> = (from_step..=jc)
                .map(|j| (tl.step_time(j), plan.travel_at_step(j)))
                .collect();
            // Standing still over both feet: where the pelvis stood at rest over its ankles.
            let rest = plan.plant_z(jc) - plan.stand_z();
            let settle = tl.step_time(jc) + SETTLE * tc;
            keys.push((settle, rest));
            keys.push((settle + 1.0, rest));
            keys
        };
        // The start: standing → steady by step 3 (the travel is linear from there, every
        // step full length, the rhythm whole); the window ends a cycle later, which is
        // where the height table has faded into the steady series. The stop: steady up to
        // step js − 2; its window opens with a cycle's fade from the series before that.
        let start = tl.start_at.map(|s| {
            let w = Window {
                from: s - tc,
                to: tl.step_time(4) + tc,
                hold_before: true,
                hold_after: false,
            };
            (s, w)
        });
        let stop = tl.stop_step.zip(tl.closing_step()).map(|(js, jc)| {
            let w = Window {
                from: tl.step_time(js - 3) - tc,
                to: tl.step_time(jc) + SETTLE * tc + tc,
                hold_before: false,
                hold_after: true,
            };
            (js, jc, w)
        });
        match (start, stop) {
            (Some((s, ws)), Some((js, jc, wp))) if wp.from < ws.to => {
                // Too close for a steady stretch between: one window over both.
                windows.push(Window {
                    from: ws.from,
                    to: wp.to,
                    hold_before: true,
                    hold_after: true,
                });
                let mut keys = start_keys(self, s, js - 1);
                keys.extend(stop_keys(self, js, jc));
                travel_keys.push(keys);
            }
            (start, stop) => {
                if let Some((s, ws)) = start {
                    windows.push(ws);
                    travel_keys.push(start_keys(self, s, 4));
                }
                if let Some((js, jc, wp)) = stop {
                    windows.push(wp);
                    travel_keys.push(stop_keys(self, js - 3, jc));
                }
            }
        }
        let mut travel = Vec::new();
        for (keys, w) in travel_keys.iter_mut().zip(&windows) {
            // Guard the monotone curve against a figure whose rest ankles are ahead of its
            // hips (the pelvis never moves backwards; at worst it pauses).
            for i in 1..keys.len() {
                keys[i].1 = keys[i].1.max(keys[i - 1].1);
            }
            travel.push(Travel {
                curve: DistanceCurve::new(keys)?,
                hold_before: w.hold_before,
                hold_after: w.hold_after,
            });
        }
        if let Some(tr) = self.transient.as_mut() {
            tr.travel = travel;
            tr.windows = windows.clone();
        }
        // The pelvis height over each window, now that the footsteps and travel are set.
        let heights: Vec<HeightTable> = windows.iter().map(|w| self.height_table(w)).collect();
        if let Some(tr) = self.transient.as_mut() {
            tr.heights = heights;
        }
        // The swings whose time or end points fall in a window.
        if let Some(tr) = self.transient.as_mut() {
            for w in &windows {
                if w.hold_before {
                    tr.steady.0 = tr.steady.0.max(w.to);
                }
                if w.hold_after {
                    tr.steady.1 = tr.steady.1.min(w.from);
                }
            }
        }
        // The swings whose time or end points fall in a window: listed first, then built.
        let mut to_build: Vec<(Side, i64, f64, f64, Window)> = Vec::new();
        for side in Side::BOTH {
            let first = self.first_heel_strike(side);
            for w in &windows {
                let mut k0 = ((w.from - first) / tc).floor() as i64 - 2;
                let mut k1 = ((w.to - first) / tc).ceil() as i64 + 1;
                if w.hold_before {
                    k0 = k0.max(-1);
                }
                if let Some(kf) = self.final_cycle(side) {
                    k1 = k1.min(kf - 1);
                }
                for k in k0..=k1 {
                    let t_to = first + k as f64 * tc + p.t_stance;
                    let t_hs = first + (k + 1) as f64 * tc;
                    let touches =
                        (w.hold_before || t_hs >= w.from) && (w.hold_after || t_to <= w.to);
                    if touches && !self.is_standing(side, k + 1) {
                        to_build.push((side, k, t_to, t_hs, *w));
                    }
                }
            }
        }
        if let Some(tr) = self.transient.as_mut() {
            for &(side, k, ..) in &to_build {
                tr.custom[side.index()].insert(k);
            }
        }
        for (side, k, t_to, t_hs, w) in to_build {
            if self
                .transient
                .as_ref()
                .is_some_and(|tr| tr.swings[side.index()].contains_key(&k))
            {
                continue;
            }
            let sw = self.build_swing(side, k)?;
            if let Some(tr) = self.transient.as_mut() {
                tr.swings[side.index()].insert(k, sw);
                if w.hold_before {
                    tr.steady.0 = tr.steady.0.max(t_hs);
                }
                if w.hold_after {
                    // From the stance before the swing on: its pre-swing roll is a
                    // transition's too.
                    tr.steady.1 = tr.steady.1.min(t_to - p.t_stance);
                }
            }
        }
        Ok(())
    }

    /// The constraint height of [`WalkPlan::pelvis_raw`] over a window, smoothed in time
    /// like the steady series (a Gaussian of σ = t_cycle / 40, about the same low-pass as
    /// its fourteen harmonics), then lowered locally wherever the smoothing rose above it, so
    /// every leg target stays reachable.
    fn height_table(&self, w: &Window) -> HeightTable {
        let tc = self.params.t_cycle;
        let dt = tc / 256.0;
        let sigma = tc / 40.0;
        let reach = (3.0 * sigma / dt).ceil() as usize;
        // Pad by the kernel so the ends are smoothed from real samples.
        let t0 = w.from - reach as f64 * dt;
        let n = ((w.to - w.from) / dt).ceil() as usize + 1 + 2 * reach;
        let mut raw: Vec<f64> = (0..n)
            .map(|i| self.pelvis_raw(t0 + i as f64 * dt).position.y)
            .collect();
        // A standing start holds the figure exactly still until `start-at`: the height is
        // smoothed as if the motion after it were mirrored before it (so it leaves with zero
        // velocity), and held before it. `start-at` is a sample: the window opens a whole
        // number of samples before it.
        let pivot = match (w.hold_before, self.timeline.start_at) {
            (true, Some(s)) => Some((((s - t0) / dt).round() as usize).min(n - 1)),
            _ => None,
        };
        let mirror = |v: &mut [f64]| {
            if let Some(is) = pivot {
                for i in 0..is {
                    if let Some(&m) = v.get(2 * is - i) {
                        v[i] = m;
                    }
                }
            }
        };
        mirror(&mut raw);
        let kernel: Vec<f64> = {
            let k: Vec<f64> = (0..=2 * reach)
                .map(|i| {
                    let x = (i as f64 - reach as f64) * dt / sigma;
                    (-0.5 * x * x).exp()
                })
                .collect();
            let sum: f64 = k.iter().sum();
            k.into_iter().map(|v| v / sum).collect()
        };
        let smooth = |v: &[f64]| -> Vec<f64> {
            (0..v.len())
                .map(|i| {
                    kernel
                        .iter()
                        .enumerate()
                        .map(|(j, kv)| {
                            let idx = (i + j).saturating_sub(reach).min(v.len() - 1);
                            kv * v[idx]
                        })
                        .sum()
                })
                .collect()
        };
        let mut y = smooth(&raw);
        for _ in 0..12 {
            let excess: Vec<f64> = y.iter().zip(&raw).map(|(a, b)| (a - b).max(0.0)).collect();
            if excess.iter().fold(0.0f64, |m, &e| m.max(e)) < 1e-7 {
                break;
            }
            // Spread each excess over the kernel's reach before smoothing it, so the
            // correction covers the excess where it occurs.
            let mut spread: Vec<f64> = (0..n)
                .map(|i| {
                    let a = i.saturating_sub(reach);
                    let b = (i + reach).min(n - 1);
                    excess[a..=b].iter().fold(0.0f64, |m, &e| m.max(e))
                })
                .collect();
            mirror(&mut spread);
            let lower = smooth(&spread);
            for (v, d) in y.iter_mut().zip(&lower) {
                *v -= 1.05 * d + 1e-8;
            }
        }
        if let Some(is) = pivot {
            let hold = y[is];
            y[..is].fill(hold);
        }
        HeightTable {
            t0: w.from,
            dt,
            y: y[reach..n - reach].to_vec(),
            hold_before: w.hold_before,
            hold_after: w.hold_after,
            blend: tc,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testkit::{plan_of, times, LONG, START_STOP, STEADY};
    use super::super::{PelvisTarget, WalkSample};
    use super::*;
    use glam::DVec3;

    /// The plan's own steady pattern: the same walk with the overrides taken away.
    fn without_transitions(plan: &WalkPlan) -> WalkPlan {
        let mut steady = plan.clone();
        steady.transient = None;
        steady
    }

    fn horizontal(q: &PelvisTarget) -> [f64; 4] {
        [q.position.x, q.position.z, q.yaw, q.list]
    }

    #[test]
    fn the_figure_stands_still_until_start_at() {
        for xml in [START_STOP, LONG] {
            let plan = plan_of(xml);
            let tl = plan.timeline;
            let s = tl.start_at.expect("a standing start");
            let dt = plan.params.t_cycle / 256.0;
            let window = plan.transient.as_ref().expect("transitions").windows[0];
            let (q0, feet) = (
                plan.pelvis(-5.0),
                Side::BOTH.map(|side| plan.foot(side, -5.0)),
            );
            assert_eq!(
                (q0.yaw, q0.list),
                (0.0, 0.0),
                "no gait rhythm while standing"
            );
            for t in times(-5.0, s, 5000) {
                let q = plan.pelvis(t);
                // Feet, forward position, sway and rotations: exactly still.
                assert_eq!(horizontal(&q), horizontal(&q0), "t = {t}");
                for side in Side::BOTH {
                    assert_eq!(plan.foot(side, t), feet[side.index()], "{side:?} t = {t}");
                }
                // The height: exactly still before the start's window; in it, the table's
                // Catmull–Rom sum rounds by an ulp or two, and in its last sample before
                // `start-at` it already leans on the first moving sample (< 1 µm).
                let dy = (q.position.y - q0.position.y).abs();
                if t < window.from {
                    assert_eq!(dy, 0.0, "t = {t}");
                } else if t < s - dt {
                    assert!(dy <= 4.5e-16, "t = {t}: {dy}");
                } else {
                    assert!(dy < 1e-6, "t = {t}: {dy}");
                }
            }
            // And then it moves off.
            let later = plan.pelvis(s + 0.05);
            assert!(later.position.z > q0.position.z + 1e-5);
            assert!(plan.activity(s + 0.05) > 0.0 && plan.activity(s) == 0.0);
        }
    }

    #[test]
    fn the_figure_stands_still_once_the_stop_has_settled() {
        for xml in [START_STOP, LONG] {
            let plan = plan_of(xml);
            let tl = plan.timeline;
            let tc = plan.params.t_cycle;
            let settle = tl.step_time(tl.closing_step().expect("a stop")) + SETTLE * tc;
            let windows = &plan.transient.as_ref().expect("transitions").windows;
            let end = windows[windows.len() - 1].to;
            let (q1, feet) = (
                plan.pelvis(100.0),
                Side::BOTH.map(|side| plan.foot(side, 100.0)),
            );
            assert_eq!(
                (q1.yaw, q1.list),
                (0.0, 0.0),
                "no gait rhythm while standing"
            );
            for t in times(settle, 100.0, 20000) {
                let q = plan.pelvis(t);
                assert_eq!(horizontal(&q), horizontal(&q1), "t = {t}");
                for side in Side::BOTH {
                    assert_eq!(plan.foot(side, t), feet[side.index()], "{side:?} t = {t}");
                }
                // The height settles over the smoothing's reach (~0.3 s) after the pelvis
                // has stopped, and holds from the window's end.
                let dy = (q.position.y - q1.position.y).abs();
                let allowed = if t >= end { 2e-16 } else { 5e-5 };
                assert!(dy <= allowed, "t = {t}: {dy}");
            }
            // Before settling it was still moving.
            let before = plan.pelvis(settle - 0.2);
            assert!(before.position.z < q1.position.z - 1e-4);
        }
    }

    #[test]
    fn outside_the_windows_the_walk_is_the_steady_pattern_bit_for_bit() {
        let plan = plan_of(LONG);
        let steady = without_transitions(&plan);
        let (a, b) = plan.steady_span();
        let tc = plan.params.t_cycle;
        assert!(
            b - a > 3.0 * tc,
            "a steady stretch of several cycles: [{a}, {b}]"
        );
        let (mut s, mut s_steady) = (WalkSample::default(), WalkSample::default());
        // From one height-table sample into the span: the start's table reaches that far
        // past its window, with a cross-fade weight below 1e-4 (a few nm).
        for t in times(a, b, 4000) {
            plan.sample(t, &mut s);
            steady.sample(t, &mut s_steady);
            if t < a + tc / 256.0 {
                assert!((s.pelvis.position.y - s_steady.pelvis.position.y).abs() < 1e-7);
                continue;
            }
            assert_eq!(s.pelvis, s_steady.pelvis, "t = {t}");
            assert_eq!(s.feet, s_steady.feet, "t = {t}");
            for side in Side::BOTH {
                let (x, y) = (&s.legs[side.index()], &s_steady.legs[side.index()]);
                assert_eq!(
                    (x.root_rot, x.mid_rot, x.end_rot),
                    (y.root_rot, y.mid_rot, y.end_rot)
                );
            }
        }
        // Inside the windows it is not.
        for t in [
            0.0,
            plan.timeline.start_at.unwrap_or(0.0) + 0.3,
            b + 2.0 * tc,
        ] {
            assert_ne!(plan.pelvis(t), steady.pelvis(t), "t = {t}");
        }
    }

    #[test]
    fn the_steady_stretch_is_the_walk_without_transitions_moved_by_the_offset() {
        // The same walk steady from the start: its time runs from the other's origin, and its
        // steps sit `offset` behind. (Equal to rounding: the origin and the offset are added
        // in a different order, and the height series is fitted at shifted times.)
        let plan = plan_of(LONG);
        let plain = plan_of(STEADY);
        let (o, dz) = (plan.timeline.origin, plan.offset);
        let shift = DVec3::new(0.0, 0.0, dz);
        let (a, b) = plan.steady_span();
        // (Not exactly at the ends: they are heel strikes, which `t − o` may round across.)
        for t in times(a + plan.params.t_cycle / 256.0, b - 1e-9, 2000) {
            let (q, r) = (plan.pelvis(t), plain.pelvis(t - o));
            let d = (q.position - (r.position + shift)).length();
            assert!(d < 1e-9, "t = {t}: {d} m");
            assert!((q.yaw - r.yaw).abs() < 1e-12 && (q.list - r.list).abs() < 1e-12);
            for side in Side::BOTH {
                let (f, g) = (plan.foot(side, t), plain.foot(side, t - o));
                assert_eq!(f.contact, g.contact, "{side:?} t = {t}");
                assert!(
                    (f.ankle - (g.ankle + shift)).length() < 1e-9,
                    "{side:?} t = {t}"
                );
            }
        }
    }

    #[test]
    fn a_start_that_runs_into_a_stop_has_no_steady_stretch_and_one_window() {
        let plan = plan_of(START_STOP);
        let (a, b) = plan.steady_span();
        assert!(a >= b, "[{a}, {b}]");
        let tr = plan.transient.as_ref().expect("transitions");
        assert_eq!(tr.windows.len(), 1);
        assert!(tr.windows[0].hold_before && tr.windows[0].hold_after);
        // A walk with both but far apart has a window for each, holding at its outer end.
        let plan = plan_of(LONG);
        let w = &plan.transient.as_ref().expect("transitions").windows;
        assert_eq!(w.len(), 2);
        assert!(w[0].hold_before && !w[0].hold_after && !w[1].hold_before && w[1].hold_after);
        assert!(plan.steady_span().0 >= w[0].to && plan.steady_span().1 <= w[1].from);
    }
}
