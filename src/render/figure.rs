//! The figure: its bones as shaded capsules (or its own mesh triangles), the head and the
//! joint markers, in image pixels through the camera, sorted back to front by depth
//! (painter's algorithm) and recorded into the display list. Far-side limbs are darker,
//! parts nearer the camera than the pelvis a little brighter.

use glam::DVec3;
use tiny_skia::Color;

use super::capsule;
use super::colour::{color, smoothstep, tint_shaded};
use super::display_list::DisplayList;
use super::input::FrameInput;
use crate::camera::Projected;
use crate::hanim::JointName;
use crate::scene::LookSpec;
use crate::skeleton::Side;

/// What a bone is, for its thickness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Torso,
    Pelvis,
    Neck,
    Clavicle,
    Thigh,
    Shank,
    UpperArm,
    Forearm,
    Foot,
    Hand,
    Small,
}

impl Part {
    /// Radius as a fraction of body height.
    fn radius(self) -> f64 {
        match self {
            Part::Torso => 0.062,
            Part::Pelvis => 0.045,
            Part::Neck => 0.026,
            Part::Clavicle => 0.03,
            Part::Thigh => 0.040,
            Part::Shank => 0.030,
            Part::UpperArm => 0.027,
            Part::Forearm => 0.022,
            Part::Foot => 0.018,
            Part::Hand => 0.020,
            Part::Small => 0.008,
        }
    }
}

/// Which side a primitive belongs to, for colouring far-side limbs darker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tone {
    Centre,
    Left,
    Right,
}

fn classify(child: JointName) -> (Part, Tone) {
    use JointName as J;
    let tone = match child.as_str().as_bytes() {
        [b'l', b'_', ..] => Tone::Left,
        [b'r', b'_', ..] => Tone::Right,
        _ => Tone::Centre,
    };
    let part = match child {
        J::LHip | J::RHip => Part::Pelvis,
        J::LKnee | J::RKnee => Part::Thigh,
        J::LAnkle | J::RAnkle => Part::Shank,
        J::LShoulder | J::RShoulder => Part::Clavicle,
        J::LElbow | J::RElbow => Part::UpperArm,
        J::LWrist | J::RWrist => Part::Forearm,
        J::Skullbase => Part::Neck,
        J::Sacroiliac => Part::Pelvis,
        J::LSubtalar | J::RSubtalar | J::LMidtarsal | J::RMidtarsal => Part::Small,
        J::LMetatarsal | J::RMetatarsal => Part::Small,
        _ if tone == Tone::Centre && child.as_str().starts_with('v') => Part::Torso,
        J::LSternoclavicular
        | J::RSternoclavicular
        | J::LAcromioclavicular
        | J::RAcromioclavicular => Part::Clavicle,
        _ => Part::Small,
    };
    (part, tone)
}

#[derive(Debug, Clone, Copy)]
enum Prim {
    /// A limb from `a` to `b`; `marker` is the joint at `b`, drawn right after it.
    Capsule {
        a: Projected,
        b: Projected,
        radius_m: f64,
        tone: Tone,
        marker: bool,
    },
    /// The head.
    Head { c: Projected, radius_m: f64 },
    /// A flat-shaded triangle of a segment mesh; `shade` is its brightness.
    Triangle { p: [Projected; 3], shade: f32 },
}

impl Prim {
    fn depth(&self) -> f64 {
        match self {
            Prim::Capsule { a, b, .. } => 0.5 * (a.depth + b.depth),
            Prim::Head { c, .. } => c.depth,
            Prim::Triangle { p, .. } => (p[0].depth + p[1].depth + p[2].depth) / 3.0,
        }
    }
}

/// Light comes from the upper left of the image (unit vector towards the light, pixels,
/// +y down).
const LIGHT: (f32, f32) = (-0.6, -0.8);

/// The figure's primitives of a frame and their painting order, kept between frames for
/// their allocations.
#[derive(Debug, Default)]
pub(crate) struct Figure {
    prims: Vec<Prim>,
    order: Vec<usize>,
}

impl Figure {
    /// Collects the figure's primitives for frame `f`: capsules along its bones (or its
    /// mesh triangles when the look asks for them and it has some), the feet, head and
    /// hands.
    pub(crate) fn collect(&mut self, f: &FrameInput<'_>) {
        let (camera, skeleton, world) = (f.camera, f.skeleton, f.world);
        self.prims.clear();
        if f.look.mesh && !skeleton.meshes().is_empty() {
            self.collect_meshes(f);
            return;
        }
        let h = skeleton.height();
        let names = skeleton.names();
        let markers = f.look.joints;
        // The chest: between the shoulders. Bones that end at a shoulder or the skull base
        // start there, and the torso runs up to it, so a low-articulation spine (LOA1 hangs
        // the shoulders straight off vl5) still draws as a body rather than a fan of bars.
        let shoulders = [JointName::LShoulder, JointName::RShoulder].map(|j| skeleton.index_of(j));
        let chest = match shoulders {
            [Some(l), Some(r)] => {
                Some((0.5 * (world.pos[l] + world.pos[r]), skeleton.parents()[l]))
            }
            _ => None,
        };
        if let Some((c, Some(p))) = chest {
            self.prims.push(Prim::Capsule {
                a: camera.project(world.pos[p]),
                b: camera.project(c),
                radius_m: Part::Torso.radius() * h,
                tone: Tone::Centre,
                marker: false,
            });
        }
        for (i, parent) in skeleton.parents().iter().enumerate() {
            let Some(p) = *parent else { continue };
            let (part, tone) = classify(names[i]);
            // The root→sacroiliac offset is inside the pelvis; drawing it would add a blob.
            if names[i] == JointName::Sacroiliac {
                continue;
            }
            let from_chest = matches!(
                names[i],
                JointName::LShoulder | JointName::RShoulder | JointName::Skullbase
            ) && chest.is_some_and(|(_, sp)| sp == Some(p));
            let start = match chest {
                Some((c, _)) if from_chest => c,
                _ => world.pos[p],
            };
            // Markers on the joints that read in a walk: hips, knees, ankles, shoulders,
            // elbows, wrists.
            let marker = markers && tone != Tone::Centre && part != Part::Small;
            self.prims.push(Prim::Capsule {
                a: camera.project(start),
                b: camera.project(world.pos[i]),
                radius_m: part.radius() * h,
                tone,
                marker,
            });
        }
        for side in Side::BOTH {
            if let Some(leg) = f.clip.legs[side.index()] {
                let tone = if side == Side::Left {
                    Tone::Left
                } else {
                    Tone::Right
                };
                let ankle = world.pos[leg.ankle];
                let heel = skeleton.site_world(leg.heel, world);
                let toe = skeleton.site_world(leg.toe, world);
                // The foot: a sole from heel to toe plus the instep from ankle to the ball.
                let r = Part::Foot.radius() * h;
                let lift = world.rot[leg.ankle] * DVec3::new(0.0, r, 0.0);
                let ball = world.pos[leg.ankle]
                    + world.rot[leg.ankle] * (leg.ball - skeleton.rest()[leg.ankle]);
                for (a, b) in [(heel + lift, toe + lift), (ankle, ball + lift)] {
                    self.prims.push(Prim::Capsule {
                        a: camera.project(a),
                        b: camera.project(b),
                        radius_m: r,
                        tone,
                        marker: false,
                    });
                }
            }
        }
        if let Some(sb) = skeleton.index_of(JointName::Skullbase) {
            let c =
                world.pos[sb] + world.rot[sb] * DVec3::new(0.0, 0.075 * h / 1.75, 0.015 * h / 1.75);
            self.prims.push(Prim::Head {
                c: camera.project(c),
                radius_m: 0.062 * h,
            });
        }
        for (side, wrist) in [
            (Tone::Left, JointName::LWrist),
            (Tone::Right, JointName::RWrist),
        ] {
            if let Some(w) = skeleton.index_of(wrist) {
                let c = world.pos[w] + world.rot[w] * DVec3::new(0.0, -0.045 * h, 0.0);
                self.prims.push(Prim::Capsule {
                    a: camera.project(world.pos[w]),
                    b: camera.project(c),
                    radius_m: Part::Hand.radius() * h,
                    tone: side,
                    marker: false,
                });
            }
        }
    }

    /// Brightness of each side: the side farther from the camera is darker, blending
    /// smoothly with how far apart the hips are in depth (a front view shades neither side,
    /// so a turning pelvis never flips colours between frames).
    fn side_shades(&self, f: &FrameInput<'_>) -> [f32; 2] {
        let legs = &f.clip.legs;
        let (Some(l), Some(r)) = (legs[0], legs[1]) else {
            return [1.0, 1.0];
        };
        let dl = f.camera.to_camera(f.world.pos[l.hip]).z;
        let dr = f.camera.to_camera(f.world.pos[r.hip]).z;
        let far = 1.0 - (1.0 - f.look.far_shade) * smoothstep((dl - dr).abs() / f.clip.hip_width);
        let far = far as f32;
        if dl > dr {
            [far, 1.0]
        } else {
            [1.0, far]
        }
    }

    /// The figure's own geometry: every triangle moved rigidly with its joint, flat-shaded
    /// by a light from the camera's upper left (two-sided: files wind both ways), to be
    /// painted back to front with the rest.
    fn collect_meshes(&mut self, f: &FrameInput<'_>) {
        let (camera, skeleton, world) = (f.camera, f.skeleton, f.world);
        let rest = skeleton.rest();
        let fwd = camera.forward();
        let light = (-fwd + DVec3::Y * 0.8 + fwd.cross(DVec3::Y) * 0.4).normalize_or(DVec3::Y);
        for m in skeleton.meshes() {
            let (pos, rot, origin) = (world.pos[m.joint], world.rot[m.joint], rest[m.joint]);
            for t in &m.triangles {
                let w = t.map(|i| pos + rot * (m.vertices[i as usize] - origin));
                let n = (w[1] - w[0]).cross(w[2] - w[0]).normalize_or_zero();
                let shade = (0.45 + 0.55 * n.dot(light).abs()) as f32;
                self.prims.push(Prim::Triangle {
                    p: w.map(|v| camera.project(v)),
                    shade,
                });
            }
        }
    }

    /// Records the collected primitives into `list`, back to front, each shaded by its side
    /// and depth.
    pub(crate) fn paint(&mut self, list: &mut DisplayList, f: &FrameInput<'_>) {
        self.order.clear();
        self.order.extend(0..self.prims.len());
        let prims = &self.prims;
        // Far first; ties broken by index so the order is total and deterministic.
        self.order.sort_by(|&a, &b| {
            prims[b]
                .depth()
                .total_cmp(&prims[a].depth())
                .then(a.cmp(&b))
        });
        let shades = self.side_shades(f);
        // Parts nearer the camera than the pelvis are a little brighter, farther ones a
        // little darker: an arm in front of the torso separates from it.
        let root_depth = f.camera.to_camera(f.world.pos[0]).z;
        let reach = 0.5 * f.clip.hip_width.max(1e-3);
        let depth_shade =
            |d: f64| (1.0 + 0.12 * ((root_depth - d) / reach).clamp(-1.0, 1.0)) as f32;
        let look = f.look;
        let ui = f.image.height as f32 / 480.0;
        for k in 0..self.order.len() {
            let prim = self.prims[self.order[k]];
            match prim {
                Prim::Capsule {
                    a,
                    b,
                    radius_m,
                    tone,
                    marker,
                } => {
                    let shade = match tone {
                        Tone::Centre => 1.0,
                        Tone::Left => shades[0],
                        Tone::Right => shades[1],
                    } * depth_shade(prim.depth());
                    let ra = (radius_m as f32 * a.px_per_m).max(0.5);
                    let rb = (radius_m as f32 * b.px_per_m).max(0.5);
                    limb(list, look, (a.x, a.y, ra), (b.x, b.y, rb), shade);
                    if marker {
                        let r = (0.35 * rb).clamp(1.5 * ui, 6.0 * ui);
                        joint_marker(list, look, b.x, b.y, r, shade);
                    }
                }
                Prim::Head { c, radius_m } => {
                    let r = (radius_m as f32 * c.px_per_m).max(0.5);
                    head(list, look, c.x, c.y, r);
                }
                Prim::Triangle { p, shade } => {
                    // Grown by 0.3 px on every side: where two triangles share an edge,
                    // each covers part of the edge pixels and the background would show
                    // through the seam (as a 0.6 px outline in the same colour closed it
                    // when triangles were tiny-skia paths).
                    if let Some(t) = grown(p.map(|q| (q.x, q.y)), SEAM) {
                        list.triangle(t, color(look.body, shade));
                    }
                }
            }
        }
    }
}

/// How far each mesh triangle is grown to close the seams between neighbours, pixels.
const SEAM: f32 = 0.3;

/// The triangle `p` (pixels) grown by `d` on every side: each edge moved out by `d` along
/// its normal, each corner to where the moved edges meet — at most 4 `d` from it, reached
/// at a 29° corner (a stroke's miter limit of 4); sharper corners move less, so a sliver
/// does not grow a spike. `None` for a triangle without area (seen edge-on, or with a
/// non-finite point), which covers nothing.
fn grown(p: [(f32, f32); 3], d: f32) -> Option<[(f32, f32); 3]> {
    let area2 = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
    // (NaN fails the comparison too.)
    if area2.abs().partial_cmp(&1e-6) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    // Outward unit normal of edge i (from p[i] to p[i + 1]): the side away from the
    // opposite corner, whichever way the triangle winds.
    let normal = |i: usize| {
        let (a, b) = (p[i], p[(i + 1) % 3]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = ex.hypot(ey).max(1e-9);
        let s = area2.signum();
        (s * ey / len, -s * ex / len)
    };
    let n = [normal(0), normal(1), normal(2)];
    let mut out = p;
    for (i, q) in out.iter_mut().enumerate() {
        // Corner i joins edge i − 1 (into it) and edge i (out of it).
        let (n1, n2) = (n[(i + 2) % 3], n[i]);
        let cos = n1.0 * n2.0 + n1.1 * n2.1;
        // The moved edges meet at d (n1 + n2) / (1 + cos), |…| = d √(2 / (1 + cos)).
        let k = d / (1.0 + cos).max(2.0 / 16.0);
        *q = (q.0 + k * (n1.0 + n2.0), q.1 + k * (n1.1 + n2.1));
    }
    Some(out)
}

/// A limb: a capsule from `a` to `b` (x, y, radius in pixels; the radii differ under
/// perspective), shaded across the limb with light from the upper left.
fn limb(
    list: &mut DisplayList,
    look: &LookSpec,
    a: (f32, f32, f32),
    b: (f32, f32, f32),
    shade: f32,
) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt();
    let (ux, uy) = if len > 1e-3 {
        (dx / len, dy / len)
    } else {
        (1.0, 0.0)
    };
    let rgb = |c: Color| [c.red() * 255.0, c.green() * 255.0, c.blue() * 255.0];
    let base = rgb(color(look.body, shade));
    let mut s = capsule::Shade {
        lit: base,
        dark: base,
        light: (0.0, 0.0),
    };
    if look.shading {
        // The shade follows the offset from the bone axis along the light direction:
        // across the limb that is the light's perpendicular component (a limb pointing
        // at the light is lit evenly, never flipping sides), and the round ends are lit
        // along the bone as well.
        s.light = LIGHT;
        s.lit = rgb(tint_shaded(look.body, shade, 0.3));
        s.dark = rgb(color(look.body, shade * 0.6));
    }
    let _ = (ux, uy);
    list.capsule(a, b, &s);
}

/// The head: a disc with a soft highlight towards the light.
fn head(list: &mut DisplayList, look: &LookSpec, x: f32, y: f32, r: f32) {
    if look.shading {
        list.shaded_disc(
            (x, y, r),
            (0.45 * LIGHT.0, 0.45 * LIGHT.1),
            tint_shaded(look.body, 1.0, 0.3),
            color(look.body, 0.7),
        );
    } else {
        list.disc(x, y, r, color(look.body, 1.0));
    }
}

/// A joint marker: a light dot with a dark rim.
fn joint_marker(list: &mut DisplayList, look: &LookSpec, x: f32, y: f32, r: f32, shade: f32) {
    list.disc(x, y, r, color(look.joint_color, 1.0));
    list.ring(x, y, r, 1.2, color(look.body, 0.55 * shade));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::band::Band;
    use crate::render::poly::{fill, pixel_bounds, PolyScratch};

    /// Paints triangles in white over black (16 × 16), each grown by `d`; the red channel.
    fn paint(tris: &[[(f32, f32); 3]], d: f32) -> Vec<u8> {
        let mut img = vec![0u8; 16 * 16 * 4];
        for px in img.chunks_exact_mut(4) {
            px[3] = 255;
        }
        let mut band = Band::new(&mut img, 16, 16, 0).expect("band");
        let mut scratch = PolyScratch::default();
        for &t in tris {
            let t = if d > 0.0 {
                grown(t, d).expect("area")
            } else {
                t
            };
            let b = pixel_bounds(t.into_iter(), 16, 16).expect("inside");
            fill(
                &mut band,
                &t,
                std::slice::from_ref(&(0..3)),
                b,
                Color::WHITE,
                &mut scratch,
            );
        }
        img.chunks(4).map(|p| p[0]).collect()
    }

    #[test]
    fn grown_triangles_close_the_seam_between_neighbours() {
        // A square cut along its diagonal: painted as they are, the diagonal's pixels show
        // the background through both halves (a quarter of it); grown by SEAM, a fiftieth.
        let a = [(2.0, 2.0), (14.0, 2.0), (14.0, 14.0)];
        let b = [(2.0, 2.0), (14.0, 14.0), (2.0, 14.0)];
        let diagonal = |img: &[u8]| (3..13).map(|i| img[i * 16 + i]).min().unwrap_or(0);
        let plain = diagonal(&paint(&[a, b], 0.0));
        let closed = diagonal(&paint(&[a, b], SEAM));
        assert!(plain < 200, "the seam shows: {plain}");
        assert!(closed >= 245, "the seam is closed: {closed}");
    }

    #[test]
    fn growing_moves_every_edge_out_by_the_distance() {
        let t = [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)];
        for t in [t, [t[0], t[2], t[1]]] {
            let g = grown(t, 0.5).expect("area");
            // The right-angle corner moves by (−0.5, −0.5); the legs stay parallel.
            let corner = g.iter().find(|p| p.0 < 0.0 && p.1 < 0.0).expect("corner");
            assert!((corner.0 + 0.5).abs() < 1e-5 && (corner.1 + 0.5).abs() < 1e-5);
            // The hypotenuse x + y = 10 moves out to x + y = 10 + 0.5 √2.
            let far = g.iter().map(|p| p.0 + p.1).fold(f32::MIN, f32::max);
            assert!((far - (10.0 + 0.5 * 2f32.sqrt())).abs() < 1e-4, "{far}");
        }
        assert!(grown([(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)], 0.3).is_none());
        assert!(grown([(0.0, f32::NAN), (1.0, 0.0), (0.0, 1.0)], 0.3).is_none());
    }
}
