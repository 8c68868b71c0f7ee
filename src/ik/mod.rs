//! Analytical inverse kinematics for 7-DOF S–R–S limbs (hip–knee–ankle, shoulder–elbow–wrist).
//!
//! Written from the mathematics of Tolani, Goswami & Badler (2000) as summarised in the
//! project's IK notes — not from IKAN's code.
//!
//! # Spaces
//! * **Model space**: the H-Anim humanoid frame at rest (+Y up, +Z forward, +X the figure's
//!   left, metres). [`LimbRig::new`] takes rest joint centres there.
//! * **Limb frame**: the root joint's *parent* frame (pelvis for a hip, upper torso for a
//!   shoulder) with its origin at the root joint's centre. At rest it is aligned with model
//!   space. Every goal and every output of [`LimbRig::solve`] is in this frame. From model
//!   space: `p_limb = parent_world_rot⁻¹ * (p_model − root_world_pos)`.
//!
//! # Rotations
//! H-Anim style: each local rotation is relative to the rest pose, in its parent's frame, and
//! `world_rot[child] = world_rot[parent] * local[child]`,
//! `world_pos[child] = world_pos[parent] + world_rot[parent] * (rest[child] − rest[parent])`.
//! [`LimbRig::forward`] implements exactly this rule.
//!
//! # Swivel angle ψ
//! With the goal direction `n`, reference axis `a`: `u = normalize(a − (a·n) n)`, `v = n × u`,
//! and the mid joint is at `c + r (cos ψ u + sin ψ v)` on its circle. When `n` is within
//! ~1e-6 rad of ±`a`, the rig's secondary axis is used instead; for ψ continuity along goal
//! paths through the reference axis, set [`LimbGoal::transport_frame`], which carries the
//! previous solve's `u` over to the new `n` (parallel transport).

// `!(x > y)` is deliberate throughout: it is also true when x is NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod error;
mod limits;

pub use error::IkError;

pub use limits::{
    trig_range_intervals, JointLimits, LimbLimits, SwivelIntervals, TrigMat, MAX_INTERVALS,
};

use glam::{DMat3, DQuat, DVec3};
use std::f64::consts::{PI, TAU};

/// Absolute tolerance (metres) under which a goal counts as reached.
pub const REACH_TOLERANCE: f64 = 1e-9;

/// Rest bend of a limb under which it counts as straight (0.5°, radians): its bend axis
/// then comes from the rig's hint, not from geometry that is a rounding away from a line.
pub const STRAIGHT_REST: f64 = PI / 360.0;

/// Sampling step of the swivel search for aim and direction goals under end-joint limits,
/// radians (0.5°).
pub const END_SEARCH_STEP: f64 = PI / 360.0;

/// The part of the lower segment the position target refers to, precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Chain {
    /// mid → target point at rest (limb frame, m).
    w: DVec3,
    l2: f64,
    w_par: DVec3,
    w_perp: DVec3,
    k_x_wperp: DVec3,
    rho: f64,
    phi: f64,
    dmin: f64,
    dmax: f64,
    in_plane: bool,
}

impl Chain {
    fn new(u0: DVec3, k: DVec3, w: DVec3, l1: f64) -> Chain {
        let l2 = w.length();
        let w_par = k * w.dot(k);
        let w_perp = w - w_par;
        let k_x_wperp = k.cross(w_perp);
        let a = u0.dot(w_perp);
        let b = u0.dot(k_x_wperp);
        let in_plane = w_par.length() <= 1e-12 * l2;
        let (rho, phi, dmin, dmax);
        if in_plane {
            rho = l1 * l2;
            phi = b.atan2(a);
            dmin = (l1 - l2).abs();
            dmax = l1 + l2;
        } else {
            rho = a.hypot(b);
            phi = b.atan2(a);
            let s = l1 * l1 + l2 * l2;
            dmin = (s - 2.0 * rho).max(0.0).sqrt();
            dmax = (s + 2.0 * rho).sqrt();
        }
        Chain {
            w,
            l2,
            w_par,
            w_perp,
            k_x_wperp,
            rho,
            phi,
            dmin,
            dmax,
            in_plane,
        }
    }

    /// R(k, δ) w.
    fn rotated(&self, delta: f64) -> DVec3 {
        let (s, c) = delta.sin_cos();
        self.w_par + self.w_perp * c + self.k_x_wperp * s
    }
}

/// An S–R–S limb: rest geometry, revolute axis, swivel reference, optional limits and soft reach.
///
/// Immutable after building; [`LimbRig::solve`] takes `&self`, so one rig serves many threads.
#[derive(Debug, Clone, PartialEq)]
pub struct LimbRig {
    l1: f64,
    l2: f64,
    /// root → mid at rest (limb frame, m).
    u0: DVec3,
    /// mid → end at rest (limb frame, m).
    w0: DVec3,
    /// Revolute axis at rest (unit, limb frame); positive rotation = more flexion.
    k: DVec3,
    rest_flexion: f64,
    end_chain: Chain,
    /// Default site: rest position (model space) and its chain.
    site: Option<(DVec3, Chain)>,
    root_rest: DVec3,
    end_rest: DVec3,
    reference: DVec3,
    secondary: DVec3,
    limits: LimbLimits,
    soft_ratio: Option<f64>,
}

/// Where the position goal applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The end joint's centre goes to this point (limb frame, m).
    End(DVec3),
    /// The rig's default site (see [`LimbRig::with_site`]; the end joint if none) goes to this
    /// point (limb frame, m).
    Site(DVec3),
    /// A site on the end segment, given by its rest position `rest` (model space, m), goes to
    /// `goal` (limb frame, m).
    SiteAt {
        /// Rest position of the site, model space, metres.
        rest: DVec3,
        /// Goal for the site, limb frame, metres.
        goal: DVec3,
    },
}

/// What the end segment's orientation should be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndOrientation {
    /// The end joint keeps its rest local rotation (identity): the end segment moves rigidly
    /// with the lower segment. A site target is then reached by the rigid lower+end segment.
    Rigid,
    /// Full orientation of the end segment: its world rotation relative to rest, expressed in
    /// the limb frame (e.g. `DQuat::IDENTITY` = foot as at rest, flat). The distal spherical
    /// joint is solved exactly; a site target then fixes the end joint at `goal − q·(site − end)`.
    Full(DQuat),
    /// Point `axis` of the end segment (rest direction, model space, unit or not) from the end
    /// joint at `target` (limb frame, m), with the minimal rotation from the rigid pose.
    /// Requires [`Target::End`]. With end-joint limits applied, ψ is searched (see
    /// [`EndOrientation::Direction`]).
    Aim {
        /// Axis of the end segment at rest (model space).
        axis: DVec3,
        /// Point to aim at, limb frame, metres.
        target: DVec3,
    },
    /// A partial orientation: point `axis` of the end segment (rest direction, model space,
    /// unit or not) along `direction` (limb frame), leaving the twist about it free — e.g.
    /// only the sole normal, up, for a foot that may turn. The end joint takes the minimal
    /// rotation from the rigid pose. Requires [`Target::End`]; a zero `axis` or `direction`
    /// is [`IkError::BadDirection`].
    ///
    /// With end-joint limits applied, the end rotation depends on ψ in no closed form, so
    /// ψ is found by a 1-D search: the feasible set of the root and mid limits is sampled
    /// every [`END_SEARCH_STEP`] and its boundaries refined by bisection to 1e-10 rad; ψ is
    /// then the preferred one if feasible, else the nearest feasible (feasible pieces
    /// narrower than a step may be missed).
    Direction {
        /// Axis of the end segment at rest (model space).
        axis: DVec3,
        /// Direction it should point along, limb frame.
        direction: DVec3,
    },
}

/// How the swivel angle ψ is chosen (before joint limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swivel {
    /// This ψ, radians.
    Angle(f64),
    /// The mid joint goes toward this pole point (limb frame, m): ψ = atan2(p⊥·v, p⊥·u). Falls
    /// back to the previous ψ when the pole is on the goal axis.
    Pole(DVec3),
    /// The previous solve's ψ (`out.swivel`), for continuity over time.
    Previous,
}

/// One IK request. All positions in the limb frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbGoal {
    /// Position goal.
    pub target: Target,
    /// Orientation goal of the end segment.
    pub orientation: EndOrientation,
    /// Preferred swivel.
    pub swivel: Swivel,
    /// Apply the rig's joint limits (if any) when choosing ψ.
    pub apply_limits: bool,
    /// Transport the previous solve's swivel reference (`out.frame_u`) to the new goal
    /// direction instead of recomputing it from the reference axis: ψ then stays continuous
    /// along any continuous goal path, including through the reference axis.
    pub transport_frame: bool,
}

impl LimbGoal {
    /// Position goal for the end joint with explicit ψ, rigid end, limits applied, no transport.
    pub fn position(end: DVec3, psi: f64) -> Self {
        LimbGoal {
            target: Target::End(end),
            orientation: EndOrientation::Rigid,
            swivel: Swivel::Angle(psi),
            apply_limits: true,
            transport_frame: false,
        }
    }
}

/// Result of a solve, written into a caller-owned value (no allocation).
///
/// Positions are in the limb frame (origin at the root joint), metres. Rotations follow the
/// H-Anim rule; [`LimbRig::forward`] of the three local rotations reproduces `mid`/`end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbSolution {
    /// The position goal was met within [`REACH_TOLERANCE`].
    pub reached: bool,
    /// Distance from the achieved target point (end or site) to the goal, metres
    /// (saturates at `f64::MAX`).
    pub miss: f64,
    /// Geometric angle between upper (root→mid) and lower (mid→end) segments, radians,
    /// 0 = straight, π = fully folded.
    pub flexion: f64,
    /// Swivel angle used, radians in (−π, π].
    pub swivel: f64,
    /// Mid joint centre (knee/elbow), limb frame, m.
    pub mid: DVec3,
    /// End joint centre (ankle/wrist), limb frame, m.
    pub end: DVec3,
    /// Achieved target point (end or site), limb frame, m.
    pub site: DVec3,
    /// Unit vector from the root–goal axis toward the mid joint (`cos ψ u + sin ψ v`), limb
    /// frame; defined even when the limb is straight.
    pub bend_dir: DVec3,
    /// Root joint local rotation relative to rest, in the limb frame.
    pub root_rot: DQuat,
    /// Mid joint local rotation relative to rest, in the root's frame: a rotation about the
    /// rig's revolute axis ([`LimbRig::revolute_axis`]) by `flexion_angle − rest flexion`.
    pub mid_rot: DQuat,
    /// End joint local rotation relative to rest, in the mid's frame.
    pub end_rot: DQuat,
    /// All joints are within the rig's limits (true when the rig has none or
    /// `apply_limits` is false and nothing is violated).
    pub limits_ok: bool,
    /// Feasible ψ intervals found (full circle when limits were not applied).
    pub feasible: SwivelIntervals,
    /// Unit goal direction `n` used (limb frame).
    pub frame_n: DVec3,
    /// Swivel reference `u` used (unit, ⟂ `frame_n`, limb frame).
    pub frame_u: DVec3,
    /// `frame_n`/`frame_u`/`swivel` hold a previous solve.
    pub frame_valid: bool,
}

impl Default for LimbSolution {
    fn default() -> Self {
        LimbSolution {
            reached: false,
            miss: 0.0,
            flexion: 0.0,
            swivel: 0.0,
            mid: DVec3::ZERO,
            end: DVec3::ZERO,
            site: DVec3::ZERO,
            bend_dir: DVec3::Z,
            root_rot: DQuat::IDENTITY,
            mid_rot: DQuat::IDENTITY,
            end_rot: DQuat::IDENTITY,
            limits_ok: true,
            feasible: SwivelIntervals::new(),
            frame_n: DVec3::NEG_Y,
            frame_u: DVec3::Z,
            frame_valid: false,
        }
    }
}

fn finite(v: DVec3, what: &'static str) -> Result<DVec3, IkError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(IkError::NonFinite(what))
    }
}

/// Length and direction of `v` without overflow or underflow; direction `None` for zero.
fn robust_len_dir(v: DVec3) -> (f64, Option<DVec3>) {
    // Fast path: no overflow or underflow possible.
    let l2 = v.length_squared();
    if l2 > 1e-200 && l2 < 1e200 {
        let l = l2.sqrt();
        return (l, Some(v / l));
    }
    let m = v.abs().max_element();
    if !(m > 0.0) || !m.is_finite() {
        return (if m.is_finite() { 0.0 } else { f64::INFINITY }, None);
    }
    let s = v / m;
    let l = s.length();
    (m * l, Some(s / l))
}

/// Soft reach (ik.md): `s(d) = d` for `d <= d_a`, else `d_a + d_s (1 − e^{−(d − d_a)/d_s})` with
/// `d_s = l − d_a`. Monotone, C¹, `s(d) <= d`, `s < l` for finite d. Metres.
pub fn soft_reach(d: f64, d_a: f64, l: f64) -> f64 {
    if d <= d_a {
        return d;
    }
    let ds = l - d_a;
    if !(ds > 0.0) {
        return d.min(l);
    }
    d_a + ds * -(-(d - d_a) / ds).exp_m1()
}

fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

impl LimbRig {
    /// Builds a rig from rest joint centres (model space, metres) and a bend hint: the
    /// direction (model space) in which the mid joint moves away from the root–end line when
    /// the limb bends — `+Z` for knees (knee goes forward), `−Z` for elbows of hanging arms.
    ///
    /// When the rest limb is bent (more than 1e-6 rad) the revolute axis is the normal of the
    /// rest plane, signed so that bending toward the hint is positive flexion (a rest limb bent
    /// against the hint gets a negative signed rest flexion); when it is straight the axis is
    /// `normalize(hint⊥ × upper)` (knee: +X). The swivel reference axis defaults to `+Z`.
    pub fn new(root: DVec3, mid: DVec3, end: DVec3, bend_hint: DVec3) -> Result<LimbRig, IkError> {
        finite(root, "root")?;
        finite(mid, "mid")?;
        finite(end, "end")?;
        finite(bend_hint, "bend_hint")?;
        let u0 = mid - root;
        let w0 = end - mid;
        let l1 = u0.length();
        let l2 = w0.length();
        if !(l1 > 1e-9) || !l1.is_finite() {
            return Err(IkError::ZeroLength("upper"));
        }
        if !(l2 > 1e-9) || !l2.is_finite() {
            return Err(IkError::ZeroLength("lower"));
        }
        let uh = u0 / l1;
        let hint_perp = bend_hint - uh * bend_hint.dot(uh);
        let k_hint = hint_perp.cross(uh);
        let cross = u0.cross(w0);
        let geo = cross.length().atan2(u0.dot(w0));
        // A rest bend under STRAIGHT_REST is a straight limb whose file rounded its centres:
        // its geometric axis is noise (sideways as likely as forward), so the hint's is used.
        let (k, rest_flexion) = if geo > STRAIGHT_REST && geo < PI - 1e-6 {
            let kg = cross.normalize();
            if kg.dot(k_hint) < 0.0 {
                (-kg, -geo)
            } else {
                (kg, geo)
            }
        } else {
            if !(k_hint.length() > 1e-9 * bend_hint.length().max(1e-300)) {
                return Err(IkError::BadDirection("bend_hint"));
            }
            // Straight (or folded, or nearly straight): the hint's axis, and the rest
            // flexion measured about it (w0 may lie a rounding off the plane ⟂ k; the
            // chain carries that as an offset).
            let k = k_hint.normalize();
            let (up, wp) = (u0 - k * u0.dot(k), w0 - k * w0.dot(k));
            let signed = k.dot(up.cross(wp)).atan2(up.dot(wp));
            (k, if geo > PI / 2.0 { PI } else { signed })
        };
        let end_chain = Chain::new(u0, k, w0, l1);
        Ok(LimbRig {
            l1,
            l2,
            u0,
            w0,
            k,
            rest_flexion,
            end_chain,
            site: None,
            root_rest: root,
            end_rest: end,
            reference: DVec3::Z,
            secondary: DVec3::Y,
            limits: LimbLimits::default(),
            soft_ratio: None,
        })
    }

    /// Sets the default site (rest position, model space, m), e.g. heel, toe or hand tip.
    pub fn with_site(mut self, site_rest: DVec3) -> Result<LimbRig, IkError> {
        finite(site_rest, "site")?;
        let chain = self.chain_for(site_rest)?;
        self.site = Some((site_rest, chain));
        Ok(self)
    }

    /// Sets the swivel reference axis `a` (limb frame; ψ = 0 puts the mid joint nearest to it)
    /// and the secondary axis used when the goal is parallel to `a` (`None`: `+Y`, or `+Z` if
    /// `a` is along Y).
    pub fn with_reference(
        mut self,
        axis: DVec3,
        secondary: Option<DVec3>,
    ) -> Result<LimbRig, IkError> {
        let (_, a) = robust_len_dir(finite(axis, "reference axis")?);
        let a = a.ok_or(IkError::BadDirection("reference axis"))?;
        let sec = match secondary {
            Some(s) => finite(s, "secondary axis")?,
            None if a.y.abs() > 0.9 => DVec3::Z,
            None => DVec3::Y,
        };
        let (_, s) = robust_len_dir(sec - a * sec.dot(a));
        let s = s.ok_or(IkError::BadDirection("secondary axis"))?;
        self.reference = a;
        self.secondary = s;
        Ok(self)
    }

    /// Sets joint limits (validated).
    pub fn with_limits(mut self, limits: LimbLimits) -> Result<LimbRig, IkError> {
        for (name, l) in [
            ("root", limits.root),
            ("mid", limits.mid),
            ("end", limits.end),
        ] {
            if let Some(l) = l {
                l.validate(name)?;
            }
        }
        self.limits = limits;
        Ok(self)
    }

    /// Enables soft reach starting at `ratio` of the maximum reach (`d_a = ratio · reach`).
    pub fn with_soft_reach(mut self, ratio: f64) -> Result<LimbRig, IkError> {
        if !(ratio > 0.0 && ratio < 1.0) {
            return Err(IkError::InvalidSoftReach(ratio));
        }
        self.soft_ratio = Some(ratio);
        Ok(self)
    }

    /// Upper segment length L1 (root→mid), metres.
    pub fn upper_length(&self) -> f64 {
        self.l1
    }

    /// Lower segment length L2 (mid→end), metres.
    pub fn lower_length(&self) -> f64 {
        self.l2
    }

    /// Signed rest flexion, radians (geometric angle, negative if bent against the hint).
    pub fn rest_flexion(&self) -> f64 {
        self.rest_flexion
    }

    /// Unit revolute axis at rest (limb frame = the root's frame at rest); the mid joint's local
    /// rotation is always about this axis.
    pub fn revolute_axis(&self) -> DVec3 {
        self.k
    }

    /// Root→mid vector at rest, metres (limb frame).
    pub fn rest_upper(&self) -> DVec3 {
        self.u0
    }

    /// Mid→end vector at rest, metres (limb frame).
    pub fn rest_lower(&self) -> DVec3 {
        self.w0
    }

    /// The joint limits.
    pub fn limits(&self) -> &LimbLimits {
        &self.limits
    }

    fn chain_for(&self, site_rest: DVec3) -> Result<Chain, IkError> {
        self.site_offset(site_rest)?;
        let w = site_rest - (self.root_rest + self.u0);
        if !(w.length() > 1e-9) {
            return Err(IkError::ZeroLength("site"));
        }
        Ok(Chain::new(self.u0, self.k, w, self.l1))
    }

    /// Forward kinematics with the H-Anim rule: local rotations (root in the limb frame, mid in
    /// the root's frame, end in the mid's frame) → `(mid, end, end_world_rot)` in the limb frame.
    pub fn forward(&self, root: DQuat, mid: DQuat, end: DQuat) -> (DVec3, DVec3, DQuat) {
        let pm = root * self.u0;
        let qm = root * mid;
        (pm, pm + qm * self.w0, qm * end)
    }

    /// Offset from the end joint to a site (rest, model space).
    fn site_offset(&self, rest: DVec3) -> Result<DVec3, IkError> {
        let o = rest - self.end_rest;
        if o.is_finite() && o.length() <= 1e3 * (self.l1 + self.l2) {
            Ok(o)
        } else {
            Err(IkError::BadSite)
        }
    }

    /// Solves `goal`, writing into `out`. `out`'s previous content is used for
    /// [`Swivel::Previous`], pole fallbacks, d = 0 and frame transport.
    ///
    /// Errors only for non-finite inputs or an aim goal without an end target; any finite input
    /// yields finite outputs.
    pub fn solve(&self, goal: &LimbGoal, out: &mut LimbSolution) -> Result<(), IkError> {
        // --- 1. the target point and the chain it belongs to.
        let chain_buf;
        let (chain, t, goal_point, offset) = match (goal.target, goal.orientation) {
            (Target::End(g), _) => (&self.end_chain, finite(g, "goal")?, g, DVec3::ZERO),
            (_, EndOrientation::Aim { .. } | EndOrientation::Direction { .. }) => {
                return Err(IkError::AimNeedsEndTarget)
            }
            (tg, EndOrientation::Full(q)) => {
                if !(q.is_finite() && q.length() > 1e-9) {
                    return Err(IkError::NonFinite("orientation"));
                }
                let (rest, g) = match tg {
                    Target::SiteAt { rest, goal } => (finite(rest, "site")?, goal),
                    Target::Site(g) => (self.site.map_or(self.end_rest, |s| s.0), g),
                    Target::End(g) => (self.end_rest, g),
                };
                finite(g, "goal")?;
                let o = self.site_offset(rest)?;
                (&self.end_chain, g - q.normalize() * o, g, o)
            }
            (Target::Site(g), EndOrientation::Rigid) => {
                finite(g, "goal")?;
                match &self.site {
                    Some((rest, c)) => (c, g, g, self.site_offset(*rest)?),
                    None => (&self.end_chain, g, g, DVec3::ZERO),
                }
            }
            (Target::SiteAt { rest, goal: g }, EndOrientation::Rigid) => {
                finite(rest, "site")?;
                finite(g, "goal")?;
                let o = self.site_offset(rest)?;
                let c = if o.length() <= 1e-12 {
                    &self.end_chain
                } else {
                    chain_buf = self.chain_for(rest)?;
                    &chain_buf
                };
                (c, g, g, o)
            }
        };
        let orient_q = match goal.orientation {
            EndOrientation::Full(q) => {
                if !(q.is_finite() && q.length() > 1e-9) {
                    return Err(IkError::NonFinite("orientation"));
                }
                Some(q.normalize())
            }
            _ => None,
        };
        // Aim and direction goals: the end segment's axis (rest, model space, unit) and where
        // it should point — at a point, or along a direction. An aim with a zero axis leaves
        // the end joint as it is: the rigid end.
        let aim = match goal.orientation {
            EndOrientation::Aim { axis, target } => {
                let axis = finite(axis, "aim axis")?;
                let target = finite(target, "aim target")?;
                robust_len_dir(axis)
                    .1
                    .map(|axis| (axis, Pointing::At(target)))
            }
            EndOrientation::Direction { axis, direction } => {
                let axis = finite(axis, "orientation axis")?;
                let direction = finite(direction, "orientation direction")?;
                let (Some(axis), Some(d)) = (robust_len_dir(axis).1, robust_len_dir(direction).1)
                else {
                    return Err(IkError::BadDirection("the orientation axis and direction"));
                };
                Some((axis, Pointing::Along(d)))
            }
            _ => None,
        };
        let pole = match goal.swivel {
            Swivel::Pole(p) => Some(finite(p, "pole")?),
            Swivel::Angle(a) if !a.is_finite() => return Err(IkError::NonFinite("swivel")),
            _ => None,
        };
        let prev_psi = if out.frame_valid && out.swivel.is_finite() {
            out.swivel
        } else {
            0.0
        };

        // --- 2. distance, direction (with d = 0 fallbacks), soft reach, clamp.
        let (d, dir) = robust_len_dir(t);
        let n = match dir {
            Some(n) => n,
            None => pole
                .and_then(|p| robust_len_dir(p).1)
                .or_else(|| (out.frame_valid && out.frame_n.is_finite()).then_some(out.frame_n))
                .or_else(|| robust_len_dir(self.u0 + chain.w).1)
                .unwrap_or(DVec3::NEG_Y),
        };
        let d_eff = match self.soft_ratio {
            Some(r) => soft_reach(d, r * chain.dmax, chain.dmax),
            None => d,
        };
        let dc = d_eff.clamp(chain.dmin, chain.dmax);

        // --- 3. mid-joint angle δ: |u0 + R(k,δ) w|² = dc², on the flexing branch.
        let l1 = self.l1;
        let delta = if chain.rho > 1e-300 {
            let cosv =
                ((dc * dc - l1 * l1 - chain.l2 * chain.l2) / (2.0 * chain.rho)).clamp(-1.0, 1.0);
            chain.phi + cosv.acos()
        } else {
            0.0
        };
        let s = self.u0 + chain.rotated(delta);

        // --- 4. rest-side frame F0 = [n0, b0, n0 × b0].
        let (slen, sdir) = robust_len_dir(s);
        let n0 = match sdir {
            Some(v) if slen > 1e-12 * (l1 + chain.l2) => v,
            _ => self.k.cross(self.u0 / l1),
        };
        let b0 = {
            let kb = n0.cross(self.k);
            if chain.in_plane {
                kb.normalize_or(self.u0 / l1)
            } else {
                let up = self.u0 - n0 * self.u0.dot(n0);
                let (ul, ud) = robust_len_dir(up);
                match ud {
                    Some(v) if ul > 1e-9 * l1 => v,
                    _ => kb.normalize_or(self.u0 / l1),
                }
            }
        };
        let m0 = n0.cross(b0);

        // --- 5. swivel frame u, v around n.
        let u = self.swivel_u(n, goal.transport_frame, out);
        let v = n.cross(u);

        // --- 6. preferred ψ.
        let pref = match goal.swivel {
            Swivel::Angle(a) => a,
            Swivel::Previous => prev_psi,
            Swivel::Pole(p) => {
                let pp = p - n * p.dot(n);
                let (pl, _) = robust_len_dir(pp);
                if pl > 1e-12 * robust_len_dir(p).0 && pl > 0.0 {
                    let m = pp.abs().max_element();
                    let pp = pp / m;
                    pp.dot(v).atan2(pp.dot(u))
                } else {
                    prev_psi
                }
            }
        };

        // --- 7. limits → feasible intervals → ψ.
        let mid_q = DQuat::from_axis_angle(self.k, delta);
        // R_root(ψ) = [n, b, n × b] · F0ᵀ with b = cos ψ u + sin ψ v: maps n0 → n, b0 → b.
        let f0t = DMat3::from_cols(n0, b0, m0).transpose();
        let root_at = |psi: f64| {
            let (sp, cp) = psi.sin_cos();
            let b = u * cp + v * sp;
            let q = DQuat::from_mat3(&(DMat3::from_cols(n, b, n.cross(b)) * f0t)).normalize();
            (q, b)
        };
        let use_limits = goal.apply_limits
            && (self.limits.root.is_some()
                || self.limits.end.is_some()
                || self.limits.mid.is_some());
        let mut psi = pref;
        if use_limits {
            // R_root(ψ) = n n0ᵀ + cos ψ (u b0ᵀ + v m0ᵀ) + sin ψ (v b0ᵀ − u m0ᵀ).
            let root_tm = TrigMat {
                g: outer(n, n0),
                a: outer(u, b0) + outer(v, m0),
                b: outer(v, b0) - outer(u, m0),
            };
            let mid_m = DMat3::from_quat(mid_q);
            let end_tm = match (orient_q, self.limits.end) {
                (Some(q), Some(_)) => {
                    // R_end(ψ) = R_midᵀ R_root(ψ)ᵀ Q.
                    let qm = DMat3::from_quat(q);
                    let mt = mid_m.transpose();
                    Some(TrigMat {
                        g: mt * root_tm.g.transpose() * qm,
                        a: mt * root_tm.a.transpose() * qm,
                        b: mt * root_tm.b.transpose() * qm,
                    })
                }
                _ => None,
            };
            let root_j = self.limits.root.as_ref().map(|l| (&root_tm, l));
            let end_j = match (&end_tm, self.limits.end.as_ref()) {
                (Some(m), Some(l)) => Some((m, l)),
                _ => None,
            };
            let rigid_end_bad = orient_q.is_none()
                && aim.is_none()
                && self
                    .limits
                    .end
                    .is_some_and(|l| !l.contains_mat(&DMat3::IDENTITY));
            let mid_bad = self.limits.mid.is_some_and(|l| !l.contains_mat(&mid_m));
            if mid_bad || rigid_end_bad {
                out.feasible.clear();
            } else {
                limits::feasible_intervals(root_j, end_j, &mut out.feasible);
                if let (Some(_), Some(end_limits)) = (aim, self.limits.end.as_ref()) {
                    // The aimed end rotation is no trigonometric form in ψ: search.
                    limits::restrict(&mut out.feasible, END_SEARCH_STEP, |psi| {
                        let (root_q, _) = root_at(psi);
                        end_limits.contains(self.end_rot_for(root_q, root_q * mid_q, aim))
                    });
                }
            }
            if let Some(p) = out.feasible.nearest(pref) {
                psi = p;
            }
        } else {
            out.feasible.set_full();
        }

        // --- 8. rotations and forward kinematics.
        let (root_q, b) = root_at(psi);
        let low_q = root_q * mid_q;
        let end_q = match orient_q {
            Some(q) => (low_q.conjugate() * q).normalize(),
            None => self.end_rot_for(root_q, low_q, aim),
        };
        let (mid_p, end_p, end_world) = self.forward(root_q, mid_q, end_q);
        let site_p = end_p + end_world * offset;
        // Saturates at f64::MAX for goals near the f64 range limit.
        let miss = robust_len_dir(
            (site_p - goal_point).clamp(DVec3::splat(-f64::MAX), DVec3::splat(f64::MAX)),
        )
        .0
        .min(f64::MAX);

        let lower = low_q * self.w0;
        let upper = mid_p;
        out.flexion = upper.cross(lower).length().atan2(upper.dot(lower));
        out.reached = miss <= REACH_TOLERANCE;
        out.miss = miss;
        out.swivel = wrap_pi(psi);
        out.mid = mid_p;
        out.end = end_p;
        out.site = site_p;
        out.bend_dir = b;
        out.root_rot = root_q;
        out.mid_rot = mid_q;
        out.end_rot = end_q;
        out.limits_ok = self.limits.root.is_none_or_ok(root_q)
            && self.limits.mid.is_none_or_ok(mid_q)
            && self.limits.end.is_none_or_ok(end_q);
        out.frame_n = n;
        out.frame_u = u;
        out.frame_valid = true;
        Ok(())
    }

    /// Re-orients the end of a solution `sol` of this rig for a full end orientation `q`
    /// (limb frame, world rotation of the end segment relative to rest): sets its end
    /// rotation (and limit check) to what [`solve`](Self::solve) gives for the same
    /// position goal with [`EndOrientation::Full`]`(q)`, whose root and mid rotations do not
    /// depend on the orientation. A non-finite or zero `q` leaves `sol` unchanged.
    pub fn orient_end(&self, q: DQuat, sol: &mut LimbSolution) {
        if !(q.is_finite() && q.length() > 1e-9) {
            return;
        }
        let low_q = sol.root_rot * sol.mid_rot;
        let end_q = (low_q.conjugate() * q.normalize()).normalize();
        sol.end_rot = end_q;
        sol.limits_ok = self.limits.root.is_none_or_ok(sol.root_rot)
            && self.limits.mid.is_none_or_ok(sol.mid_rot)
            && self.limits.end.is_none_or_ok(end_q);
    }

    /// The end joint's local rotation for an aim or direction goal (`aim`: the unit axis
    /// and where it points; `None`: rigid, the identity) when the root and lower segment
    /// have world rotations `root_q` and `low_q` (limb frame): the minimal rotation taking
    /// the axis where it should point (the identity when an aim target is at the end joint).
    fn end_rot_for(&self, root_q: DQuat, low_q: DQuat, aim: Option<(DVec3, Pointing)>) -> DQuat {
        let Some((axis, pointing)) = aim else {
            return DQuat::IDENTITY;
        };
        let want = match pointing {
            Pointing::At(target) => {
                let end_pos = root_q * self.u0 + low_q * self.w0;
                robust_len_dir(target - end_pos).1
            }
            Pointing::Along(d) => Some(d),
        };
        let Some(want) = want else {
            return DQuat::IDENTITY;
        };
        let r = DQuat::from_rotation_arc(low_q * axis, want);
        (low_q.conjugate() * r * low_q).normalize()
    }

    /// The swivel reference `u(n)` (unit, ⟂ n).
    fn swivel_u(&self, n: DVec3, transport: bool, prev: &LimbSolution) -> DVec3 {
        if transport && prev.frame_valid && prev.frame_u.is_finite() {
            let up = prev.frame_u - n * prev.frame_u.dot(n);
            if up.length() > 1e-3 {
                return up.normalize();
            }
        }
        let ap = self.reference - n * self.reference.dot(n);
        let al = ap.length();
        if al > 1e-6 {
            return ap / al;
        }
        let sp = self.secondary - n * self.secondary.dot(n);
        sp.normalize_or(n.any_orthonormal_vector())
    }
}

/// Where an aimed end-segment axis should point (limb frame).
#[derive(Debug, Clone, Copy)]
enum Pointing {
    /// At this point, from the end joint (m).
    At(DVec3),
    /// Along this unit direction.
    Along(DVec3),
}

trait LimitCheck {
    fn is_none_or_ok(&self, q: DQuat) -> bool;
}

impl LimitCheck for Option<JointLimits> {
    fn is_none_or_ok(&self, q: DQuat) -> bool {
        self.as_ref().is_none_or(|l| l.contains(q))
    }
}
