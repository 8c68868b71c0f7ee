//! Rasterisation with tiny-skia: a posed figure seen through a camera → pixels.
//!
//! Only this module sees tiny-skia. Everything is drawn back to front (painter's
//! algorithm on each primitive's mean depth) over an opaque background, so a frame's
//! bytes are plain RGBA.

pub mod text;

use glam::DVec3;
use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::camera::{Camera, Projected};
use crate::hanim::JointName;
use crate::scene::{ImageSpec, Rgba, View};
use crate::skeleton::{Skeleton, WorldPose};

/// What a bone is, for its thickness and colour.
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

/// Colours of the figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    /// The body.
    pub body: Rgba,
    /// Ground line and marks.
    pub ground: Rgba,
}

impl Default for Palette {
    fn default() -> Self {
        Palette {
            body: Rgba::rgb(0x3b, 0x6e, 0xa8),
            ground: Rgba::rgb(0x8a, 0x84, 0x78),
        }
    }
}

enum Prim {
    Capsule {
        a: Projected,
        b: Projected,
        radius_m: f64,
        tone: Tone,
    },
    Disc {
        c: Projected,
        radius_m: f64,
        tone: Tone,
    },
}

impl Prim {
    fn depth(&self) -> f64 {
        match self {
            Prim::Capsule { a, b, .. } => 0.5 * (a.depth + b.depth),
            Prim::Disc { c, .. } => c.depth,
        }
    }
}

/// Draws frames; owns reusable scratch buffers so a frame allocates nothing new.
#[derive(Default)]
pub struct Renderer {
    prims: Vec<Prim>,
    order: Vec<usize>,
    /// Colours.
    pub palette: Palette,
}

fn color(c: Rgba, shade: f32) -> Color {
    let s = |v: u8| (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
    Color::from_rgba(s(c.r), s(c.g), s(c.b), f32::from(c.a) / 255.0).unwrap_or(Color::BLACK)
}

impl Renderer {
    /// A renderer with the default palette.
    pub fn new() -> Renderer {
        Renderer::default()
    }

    /// Draws one frame into `pixmap` (which must have the image's size).
    pub fn draw(
        &mut self,
        pixmap: &mut Pixmap,
        image: &ImageSpec,
        camera: &Camera,
        skeleton: &Skeleton,
        world: &WorldPose,
    ) {
        pixmap.fill(color(image.background, 1.0));
        self.draw_ground(pixmap, camera, skeleton.height());
        self.collect(camera, skeleton, world);
        self.paint(pixmap, camera);
    }

    fn draw_ground(&self, pixmap: &mut Pixmap, camera: &Camera, height: f64) {
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        paint.set_color(color(self.palette.ground, 1.0));
        let target = camera.target();
        match camera.view() {
            View::Side | View::Front | View::ThreeQuarter => {
                // A ground line, with tick marks every 0.5 m so motion along the ground
                // reads even under a following camera.
                let span = 6.0 * height;
                let axis = if camera.view() == View::Front {
                    DVec3::X
                } else {
                    DVec3::Z
                };
                let start = target - axis * span;
                let end = target + axis * span;
                let a = camera.project(DVec3::new(start.x, 0.0, start.z));
                let b = camera.project(DVec3::new(end.x, 0.0, end.z));
                let mut pb = PathBuilder::new();
                pb.move_to(a.x, a.y);
                pb.line_to(b.x, b.y);
                let stroke = Stroke {
                    width: 1.5,
                    ..Stroke::default()
                };
                if let Some(path) = pb.finish() {
                    pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
                }
                let along = target.dot(axis);
                let first = ((along - span) / 0.5).ceil() as i64;
                let last = ((along + span) / 0.5).floor() as i64;
                let mut pb = PathBuilder::new();
                for k in first..=last {
                    let s = k as f64 * 0.5;
                    let p = axis * s + DVec3::new(0.0, 0.0, 0.0);
                    let base = DVec3::new(
                        if axis == DVec3::X { p.x } else { target.x },
                        0.0,
                        if axis == DVec3::Z { p.z } else { target.z },
                    );
                    let a = camera.project(base);
                    let len = if k % 2 == 0 { 8.0 } else { 4.0 };
                    pb.move_to(a.x, a.y);
                    pb.line_to(a.x, a.y + len);
                }
                if let Some(path) = pb.finish() {
                    pixmap.stroke_path(
                        &path,
                        &paint,
                        &Stroke {
                            width: 1.0,
                            ..Stroke::default()
                        },
                        Transform::identity(),
                        None,
                    );
                }
            }
            View::Top => {}
        }
    }

    fn collect(&mut self, camera: &Camera, skeleton: &Skeleton, world: &WorldPose) {
        self.prims.clear();
        let h = skeleton.height();
        let names = skeleton.names();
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
            self.prims.push(Prim::Capsule {
                a: camera.project(start),
                b: camera.project(world.pos[i]),
                radius_m: part.radius() * h,
                tone,
            });
        }
        for side in crate::skeleton::Side::BOTH {
            if let Some(leg) = skeleton.leg(side) {
                let tone = if side == crate::skeleton::Side::Left {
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
                    });
                }
            }
        }
        if let Some(sb) = skeleton.index_of(JointName::Skullbase) {
            let c =
                world.pos[sb] + world.rot[sb] * DVec3::new(0.0, 0.075 * h / 1.75, 0.015 * h / 1.75);
            self.prims.push(Prim::Disc {
                c: camera.project(c),
                radius_m: 0.062 * h,
                tone: Tone::Centre,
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
                });
            }
        }
    }

    fn paint(&mut self, pixmap: &mut Pixmap, camera: &Camera) {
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
        let near_side = match camera.view() {
            View::Side | View::ThreeQuarter => Tone::Right,
            View::Front | View::Top => Tone::Centre,
        };
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        for &k in &self.order {
            let shade = |tone: Tone| match tone {
                Tone::Centre => 1.0,
                t if t == near_side || near_side == Tone::Centre => 1.0,
                _ => 0.72,
            };
            match &self.prims[k] {
                Prim::Capsule {
                    a,
                    b,
                    radius_m,
                    tone,
                } => {
                    paint.set_color(color(self.palette.body, shade(*tone)));
                    let width = 2.0 * (*radius_m as f32) * 0.5 * (a.px_per_m + b.px_per_m);
                    let mut pb = PathBuilder::new();
                    pb.move_to(a.x, a.y);
                    pb.line_to(b.x + 1e-3, b.y);
                    if let Some(path) = pb.finish() {
                        let stroke = Stroke {
                            width: width.max(1.0),
                            line_cap: LineCap::Round,
                            ..Stroke::default()
                        };
                        pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
                    }
                }
                Prim::Disc { c, radius_m, tone } => {
                    paint.set_color(color(self.palette.body, shade(*tone)));
                    let r = (*radius_m as f32) * c.px_per_m;
                    if let Some(path) = PathBuilder::from_circle(c.x, c.y, r.max(0.5)) {
                        pixmap.fill_path(
                            &path,
                            &paint,
                            FillRule::Winding,
                            Transform::identity(),
                            None,
                        );
                    }
                }
            }
        }
    }
}
