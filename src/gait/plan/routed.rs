//! Walking along a route: the plan's path-space walk warped onto the route
//! ([`crate::gait::route`]) before the legs are solved.
//!
//! * The pelvis at path-space `(d, y, s)` goes to the route frame at `s`: `r(s) + d·n(s) +
//!   y·up`, its yaw gains the heading angle; it is lowered (smoothly, a few mm on a 2 m
//!   radius) where the warp would stretch a stance leg beyond its path-space length (the
//!   outer leg's step is longer than the path's), so every knee keeps at least its planned
//!   flexion and every planted foot stays reachable.
//! * A stance foot is moved, whole (ankle, rotation, contact sites), by one rigid frame —
//!   the route frame at its plant's path-space z — for its whole stance: a planted foot
//!   does not slide, and it is yawed along the local heading. The inner foot's plants come
//!   out closer together than the outer's (arc length at lateral offset d scales by
//!   1 − κd); the step width is kept.
//! * A swing foot is moved by the route frame at an arc length that goes from its take-off
//!   plant's to its landing plant's with the smoothstep of the swing's progress (C¹, still
//!   at both ends), so it lifts off and lands exactly on the plants.
//!
//! Without a route none of this runs: the plan is path space and path space is the world.

use std::sync::Arc;

use glam::DVec3;

use super::steps::Phase;
use super::{smoothstep, FootTarget, PelvisTarget, PlanError, WalkPlan, WalkSample};
use crate::gait::params::GaitParams;
use crate::gait::route::{Route, RouteFrame, MAX_LEAN};
use crate::gait::transition::{Timeline, SETTLE, STOP_STEPS};
use crate::ik::LimbSolution;
use crate::skeleton::{Side, Skeleton};

/// Time step of the pelvis-drop table, s.
const DROP_DT: f64 = 0.01;

/// Reach of the drop's smoothing, s: the drop at `t` covers what any leg needs within
/// this much of `t`.
const DROP_WINDOW: f64 = 0.08;

/// How far the trunk's yaw leads the pelvis's along the route, s (the head leads by
/// [`HEAD_LEAD`]): Courtine and Schieppati 2003 and Arechavaleta et al. 2008 find the head
/// turning into a curve ~0.2 s before the trunk and pelvis.
pub const TRUNK_LEAD: f64 = 0.1;

/// How far the head's yaw leads the pelvis's along the route, s.
pub const HEAD_LEAD: f64 = 0.2;

/// The route and what the plan derives from it once.
#[derive(Debug, Clone)]
pub(super) struct Warp {
    route: Arc<Route>,
    /// Pelvis drop at `t0 + i × DROP_DT`, m (≥ 0).
    drop: Vec<f64>,
    t0: f64,
    /// Path-space pelvis z at the same times (for naming the time of a place on the
    /// route), m.
    pelvis_s: Vec<f64>,
}

impl Warp {
    fn drop_at(&self, t: f64) -> f64 {
        let n = self.drop.len();
        if n == 0 {
            return 0.0;
        }
        let x = ((t - self.t0) / DROP_DT).clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n.saturating_sub(2));
        let u = x - i as f64;
        let j = (i + 1).min(n - 1);
        self.drop[i] + (self.drop[j] - self.drop[i]) * smoothstep(u)
    }
}

/// A foot in path space and what carries it onto the route.
#[derive(Debug, Clone, Copy)]
pub(super) struct PathFoot {
    /// The foot target, path space.
    pub(super) foot: FootTarget,
    /// Whether it is planted (a stance foot keeps its planned leg length on the route).
    pub(super) planted: bool,
    /// Path distance whose route frame moves it, m: its plant's for a stance foot; for a
    /// swing foot from its take-off plant's to its landing plant's by the smoothstep of
    /// the swing's progress.
    pub(super) s: f64,
}

/// The frame `frame` applied to a whole foot target.
fn warp_foot(frame: &RouteFrame, foot: &FootTarget) -> FootTarget {
    FootTarget {
        ankle: frame.apply(foot.ankle),
        rotation: foot.rotation.map(|r| frame.rotation() * r),
        ..*foot
    }
}

impl WalkPlan {
    /// Builds the plan of a walk along `route` (or the straight walk, [`WalkPlan::new`],
    /// without one). The walk starts at the route's first point, heading along it, and
    /// stops at its end: `params.stop_at` is moved earlier where the walk would otherwise
    /// stop beyond the end (or never), so that the figure stands still within a step
    /// before the route's last point. `horizon` (s) is the last time the plan will be
    /// sampled at (the scene's duration): the route's tables cover up to it.
    pub fn with_route(
        skeleton: &Skeleton,
        params: GaitParams,
        route: Option<Arc<Route>>,
        horizon: f64,
    ) -> Result<WalkPlan, PlanError> {
        WalkPlan::with_route_and_speeds(skeleton, params, route, &[], horizon)
    }

    /// [`WalkPlan::with_route`] for a walk whose speed changes at `keys`
    /// ([`WalkPlan::with_speed_keys`]): the walk with its speed changes is planned in path
    /// space and warped onto the route; it stops at the route's end at the last key's
    /// speed.
    pub fn with_route_and_speeds(
        skeleton: &Skeleton,
        params: GaitParams,
        route: Option<Arc<Route>>,
        keys: &[crate::gait::SpeedKey],
        horizon: f64,
    ) -> Result<WalkPlan, PlanError> {
        let Some(route) = route else {
            return WalkPlan::with_speed_keys(skeleton, params, keys);
        };
        let straight = WalkPlan::with_speed_keys(skeleton, params, keys)?;
        let stop_params = straight.stop_on(&route, &params)?;
        let mut plan = if stop_params == params {
            straight
        } else {
            WalkPlan::with_speed_keys(skeleton, stop_params, keys).map_err(|e| match e {
                // The stop the route asks for comes before the last speed change is done.
                PlanError::Speed {
                    earliest_stop: Some(earliest),
                    ..
                } => {
                    let at = stop_params.stop_at.unwrap_or(earliest);
                    let v = keys.last().map_or(params.velocity, |k| k.velocity);
                    PlanError::Route(format!(
                        "the route is {:.2} m long: walking it, the figure would begin its \
                         stop at t = {at:.2} s, before its last speed change (keyed at t = \
                         {} s) is done at {earliest:.2} s; a route about {:.2} m longer, or \
                         an earlier <speed>, lets it stop at the route's end",
                        route.length(),
                        keys.last().map_or(0.0, |k| k.t),
                        (earliest - at) * v + params.step_length
                    ))
                }
                e => e,
            })?
        };
        plan.build_warp(route, horizon);
        Ok(plan)
    }

    /// The walk's parameters `user` (as the scene gives them) with the stop moved to the
    /// route's end (see [`WalkPlan::with_route`]).
    fn stop_on(&self, route: &Route, user: &GaitParams) -> Result<GaitParams, PlanError> {
        // The stop is the last stretch's: its plan, time and distance offsets.
        let (last, tau, delta) = match &self.speed {
            Some(sp) => sp.last(),
            None => (self, 0.0, 0.0),
        };
        let mut p = *user;
        let lp = last.params;
        let l = lp.step_length;
        let origin = last.timeline.origin;
        // Final pelvis = plant of step js − 1 + the stop's steps + the rest pelvis-ankle
        // offset; steady step j sits at j L + plant_z0 + offset (+ delta).
        let rest_offset = last.root_rest.z - last.stand_z();
        let stop_sum: f64 = STOP_STEPS.iter().sum();
        let room =
            route.length() - rest_offset - stop_sum * l - last.plant_z0 - last.offset - delta;
        let js = (room / l).floor() as i64 + 1;
        let first_walking = if lp.start_at.is_some() { 3 } else { 1 };
        if js - 1 < first_walking && self.speed.is_some() {
            return Err(PlanError::Route(format!(
                "the route is {:.2} m long and ends before the walk's last speed change is \
                 done (steps of {l:.3} m from then on); a route of at least {:.2} m is needed, \
                 or an earlier <speed>",
                route.length(),
                route.length() - room + (first_walking as f64) * l
            )));
        }
        if js - 1 < first_walking {
            return Err(PlanError::Route(format!(
                "the route is {:.2} m long, too short for this walk to {}stop on it \
                 (steps of {l:.3} m; a route of at least {:.2} m is needed)",
                route.length(),
                if p.start_at.is_some() {
                    "start and "
                } else {
                    ""
                },
                route.length() - room + (first_walking as f64) * l
            )));
        }
        let at = origin + (js as f64 - 1.5) * lp.t_step + tau;
        let user = p
            .stop_at
            .map(|s| Timeline::new(&lp, lp.start_at, Some(s - tau)).stop_step);
        match user {
            Some(Some(ju)) if ju <= js => {}
            _ => p.stop_at = Some(at),
        }
        Ok(p)
    }

    fn build_warp(&mut self, route: Arc<Route>, horizon: f64) {
        let p = self.params;
        let tl = Timeline::new(&p, p.start_at, p.stop_at);
        let end = tl
            .closing_step()
            .map(|j| tl.step_time(j) + SETTLE * p.t_cycle + 1.0)
            .unwrap_or(horizon)
            .min(horizon + p.t_cycle);
        let t0 = self.timeline.origin.min(0.0) - 2.0 * p.t_cycle;
        let n = (((end - t0) / DROP_DT).ceil().max(1.0) as usize) + 1;
        let mut warp = Warp {
            route,
            drop: Vec::new(),
            t0,
            pelvis_s: Vec::with_capacity(n),
        };
        let mut need = Vec::with_capacity(n);
        for i in 0..n {
            let t = t0 + i as f64 * DROP_DT;
            let path_pelvis = self.pelvis(t);
            warp.pelvis_s.push(path_pelvis.position.z);
            let world_pelvis = self.warp_pelvis(&warp, t, &path_pelvis);
            let mut most: f64 = 0.0;
            for side in Side::BOTH {
                let pf = self.path_foot(side, t, &path_pelvis, &mut LimbSolution::default());
                let foot = warp_foot(&warp.route.frame(pf.s), &pf.foot);
                let want = if pf.planted {
                    // A stance leg keeps its planned length (its knee its flexion).
                    self.hip(side, &path_pelvis).distance(pf.foot.ankle)
                } else {
                    // A swing leg must only reach.
                    self.knee_distance(side, 0.0)
                };
                let v = self.hip(side, &world_pelvis) - foot.ankle;
                if v.length() > want {
                    let h2 = v.x * v.x + v.z * v.z;
                    let dy = (want * want - h2).max(0.0).sqrt();
                    most = most.max(v.y - dy);
                }
            }
            need.push(most);
        }
        // Dilate by the window, then average twice over half of it each: the result is
        // at least the need everywhere and smooth.
        let w = (DROP_WINDOW / DROP_DT).round() as usize;
        let dilated: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(w), (i + w + 1).min(n));
                need[a..b].iter().fold(0.0, |m: f64, &x| m.max(x))
            })
            .collect();
        let avg = |v: &[f64], h: usize| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let (a, b) = (i.saturating_sub(h), (i + h + 1).min(n));
                    v[a..b].iter().sum::<f64>() / (b - a) as f64
                })
                .collect()
        };
        warp.drop = avg(&avg(&dilated, w / 2), w / 2);
        self.warp = Some(Box::new(warp));
    }

    /// The route the walk follows, if any.
    pub fn route(&self) -> Option<&Route> {
        self.warp.as_deref().map(|w| &*w.route)
    }

    /// Warnings about the route (where the figure cannot follow it as asked: a lean past
    /// [`MAX_LEAN`]), each naming the time and by how much. Empty without a route.
    pub fn route_warnings(&self) -> Vec<String> {
        let Some(w) = self.warp.as_deref() else {
            return Vec::new();
        };
        // Each stretch's speed where the walk is at it (one stretch at one speed).
        let stretches = self.steady_stretches();
        let time_at = |s: f64| {
            let i = w.pelvis_s.partition_point(|&z| z < s);
            w.t0 + i as f64 * DROP_DT
        };
        let mut excess: Vec<(f64, f64, f64)> = Vec::new();
        for st in &stretches {
            let v = st.params.velocity;
            for (s, want) in w.route.lean_excess(v) {
                let t = time_at(s);
                let inside = stretches.len() == 1 || (st.from..st.to).contains(&t);
                if inside && !excess.iter().any(|e| e.1 == s) {
                    excess.push((t, s, want));
                }
            }
        }
        excess.sort_by(|a, b| a.0.total_cmp(&b.0));
        excess
            .into_iter()
            .map(|(t, s, want)| {
                let v = self.velocity_at(t);
                format!(
                    "at t = {t:.2} s ({s:.2} m along the route) the route turns so tightly \
                     that walking it at {v} m/s needs a lean of {:.1}°; the figure leans \
                     at most {:.1}° ({:.1}° less)",
                    want.to_degrees(),
                    MAX_LEAN.to_degrees(),
                    (want - MAX_LEAN).to_degrees()
                )
            })
            .collect()
    }

    /// The pelvis at `t` in the world (on the route; [`WalkPlan::pelvis`] without one).
    pub fn pelvis_world(&self, t: f64) -> PelvisTarget {
        if let Some(p) = self.pelvis_turned(t) {
            return p;
        }
        let p = self.pelvis(t);
        match self.warp.as_deref() {
            None => p,
            Some(w) => self.warp_pelvis(w, t, &p),
        }
    }

    /// The foot of `side` at `t` in the world (on the route; [`WalkPlan::foot`] without
    /// one).
    pub fn foot_world(&self, side: Side, t: f64) -> FootTarget {
        if let Some(f) = self.foot_turned(side, t) {
            return f;
        }
        let Some(w) = self.warp.as_deref() else {
            return self.foot(side, t);
        };
        let pf = self.path_foot(side, t, &self.pelvis(t), &mut LimbSolution::default());
        warp_foot(&w.route.frame(pf.s), &pf.foot)
    }

    /// The walking speed at `t`, m/s (the stretch's, blended through a speed change).
    pub fn velocity_at(&self, t: f64) -> f64 {
        match &self.speed {
            Some(sp) => sp.velocity_at(t),
            None => self.params.velocity,
        }
    }

    /// The route's heading angle at the pelvis `lead` seconds after `t`, rad (0 without a
    /// route): the yaw the route adds to the pelvis (`lead` 0), the trunk and the head.
    pub fn heading(&self, t: f64, lead: f64) -> f64 {
        match self.warp.as_deref() {
            None => self.turn_heading(t + lead),
            Some(w) => w.route.frame(self.pelvis(t + lead).position.z).yaw,
        }
    }

    /// The lean into the route's turn at `t`, rad, positive to the figure's left
    /// (`tan θ = v² κ / g` at the current speed, κ averaged over about a step); 0 without
    /// a route.
    pub fn lean(&self, t: f64) -> f64 {
        match self.warp.as_deref() {
            None => 0.0,
            Some(w) => {
                let a = self.activity(t);
                let s = self.pelvis(t).position.z;
                (a * a * w.route.lean(s, self.velocity_at(t)).tan()).atan()
            }
        }
    }

    fn warp_pelvis(&self, w: &Warp, t: f64, p: &PelvisTarget) -> PelvisTarget {
        let f = w.route.frame(p.position.z);
        PelvisTarget {
            position: f.apply(p.position) - DVec3::Y * w.drop_at(t),
            yaw: p.yaw + f.yaw,
            list: p.list,
        }
    }

    /// The foot of `side` at `t` in path space for the path-space pelvis `pelvis` (a swing
    /// leg's solution goes to `sol`), with what carries it onto the route.
    fn path_foot(
        &self,
        side: Side,
        t: f64,
        pelvis: &PelvisTarget,
        sol: &mut LimbSolution,
    ) -> PathFoot {
        match &self.speed {
            Some(sp) => sp.path_foot(side, t, pelvis, sol),
            None => self.own_path_foot(side, t, pelvis, sol),
        }
    }

    /// [`WalkPlan::path_foot`] of this plan's own steady pattern and transitions (no speed
    /// changes).
    pub(super) fn own_path_foot(
        &self,
        side: Side,
        t: f64,
        pelvis: &PelvisTarget,
        sol: &mut LimbSolution,
    ) -> PathFoot {
        match self.phase(side, t) {
            Phase::Stance { k, tau } => PathFoot {
                foot: self.stance_foot_with(side, k, tau, t, || *pelvis),
                planted: true,
                s: self.plant(side, k).z,
            },
            Phase::Swing { k, since } => {
                let (sw, shift) = self.swing_of(side, k);
                let foot = self.swing_target_with(side, sw, since, shift, pelvis, sol);
                let (a, b) = (self.plant(side, k).z, self.plant(side, k + 1).z);
                let u = smoothstep(since / self.params.t_swing);
                PathFoot {
                    foot,
                    planted: false,
                    s: a + (b - a) * u,
                }
            }
        }
    }

    /// [`WalkPlan::sample`] on a route: the path-space pelvis and feet warped onto the
    /// route, then each leg solved once for its world targets.
    pub(super) fn sample_routed(&self, w: &Warp, t: f64, out: &mut WalkSample) {
        out.t = t;
        let path_pelvis = self.pelvis(t);
        let pelvis = self.warp_pelvis(w, t, &path_pelvis);
        out.pelvis = pelvis;
        for side in Side::BOTH {
            let i = side.index();
            let pf = self.path_foot(side, t, &path_pelvis, &mut out.legs[i]);
            let foot = warp_foot(&w.route.frame(pf.s), &pf.foot);
            self.solve_leg(side, &pelvis, &foot, &mut out.legs[i]);
            out.feet[i] = foot;
        }
    }
}
