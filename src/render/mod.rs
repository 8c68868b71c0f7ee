//! Rasterisation: a posed figure seen through a camera → pixels.
//!
//! Only this module sees tiny-skia. A frame is first recorded into a [`DisplayList`] of
//! raster operations, then painted band by band ([`canvas`]) — most shapes straight from
//! their distance fields (limbs, trails, discs, rectangles), the perspective ground and
//! mesh triangles through tiny-skia. It is painted in layers over an opaque background,
//! so its bytes are plain RGBA:
//!
//! 1. the ground (plane, grid or checker lines anchored in the world) — [`ground`];
//! 2. footprints and soft contact shadows, lying in the ground plane;
//! 3. the figure: shaded capsules sorted back to front by depth (painter's algorithm;
//!    pixels a nearer limb covers are skipped, with the same result), far-side limbs
//!    darker, optional joint markers;
//! 4. overlays: ankle and pelvis trajectories, the frame/time label and the gait-phase
//!    strip — [`overlay`].
//!
//! Everything per clip (trajectory samples, footprints, leg indices) is computed once in a
//! [`ClipData`]; a frame only reads it, so rendering stays a pure function of the frame.

pub mod canvas;
pub(crate) mod capsule;
pub(crate) mod fill;
pub mod ground;
pub mod hud;
pub mod overlay;
pub(crate) mod shapes;
pub mod text;

use glam::DVec3;
use tiny_skia::{Color, PathBuilder, Pixmap};

pub use self::canvas::{Band, DisplayList, BAND_ROWS, TINY_MARGIN};

use crate::camera::{Camera, Projected};
use crate::hanim::JointName;
use crate::scene::{ImageSpec, LookSpec, OverlaySpec, Rgba};
use crate::skeleton::{Leg, Side, Skeleton, WorldPose};

pub use self::overlay::{ClipData, Footprint, Samples};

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

/// Everything one frame is drawn from. All borrowed; the renderer keeps no per-clip state.
#[derive(Clone, Copy)]
pub struct FrameInput<'a> {
    /// Frame index (for the label).
    pub index: usize,
    /// Time, s (`index / fps`).
    pub t: f64,
    /// Image settings.
    pub image: &'a ImageSpec,
    /// Figure and ground look.
    pub look: &'a LookSpec,
    /// Overlays.
    pub overlay: &'a OverlaySpec,
    /// The camera for this frame.
    pub camera: &'a Camera,
    /// The figure.
    pub skeleton: &'a Skeleton,
    /// The posed figure, world space.
    pub world: &'a WorldPose,
    /// Per-clip data (trajectories, footprints).
    pub clip: &'a ClipData,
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

/// Draws frames; owns reusable scratch buffers so a frame allocates almost nothing.
#[derive(Default)]
pub struct Renderer {
    prims: Vec<Prim>,
    order: Vec<usize>,
    /// Scratch for overlay polylines (projected points).
    pub(crate) points: Vec<(f32, f32)>,
    /// Scratch for rasterising display lists (line buffers, the capsules' occlusion plan).
    pub(crate) raster: canvas::RasterScratch,
    /// Scratch for the label text.
    pub(crate) label: String,
    /// Text with the bundled font; its glyph cache lives as long as the renderer.
    pub(crate) text: text::TextRenderer,
    /// The frame being drawn, recorded (kept for its allocations).
    list: DisplayList,
    /// A band with margins, for streamed frames and frames with tiny-skia paths.
    band: Vec<u8>,
}

/// An opaque or translucent tiny-skia colour from an sRGB colour scaled by `shade`.
pub(crate) fn color(c: Rgba, shade: f32) -> Color {
    let s = |v: u8| (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
    Color::from_rgba(s(c.r), s(c.g), s(c.b), f32::from(c.a) / 255.0).unwrap_or(Color::BLACK)
}

/// `c` moved towards white by `k` (0–1), alpha `alpha`.
pub(crate) fn tint(c: Rgba, k: f32, alpha: f32) -> Color {
    let s = |v: u8| {
        let v = f32::from(v) / 255.0;
        (v + (1.0 - v) * k).clamp(0.0, 1.0)
    };
    Color::from_rgba(s(c.r), s(c.g), s(c.b), alpha.clamp(0.0, 1.0)).unwrap_or(Color::BLACK)
}

/// `c` scaled by `shade` with alpha `alpha`.
pub(crate) fn shaded(c: Rgba, shade: f32, alpha: f32) -> Color {
    let s = |v: u8| (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
    Color::from_rgba(s(c.r), s(c.g), s(c.b), alpha.clamp(0.0, 1.0)).unwrap_or(Color::BLACK)
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Light comes from the upper left of the image (unit vector towards the light, pixels,
/// +y down).
const LIGHT: (f32, f32) = (-0.6, -0.8);

impl Renderer {
    /// A renderer with empty scratch buffers.
    pub fn new() -> Renderer {
        Renderer::default()
    }

    /// A path builder (the paths of a frame are kept in its display list).
    pub(crate) fn builder(&mut self) -> PathBuilder {
        PathBuilder::new()
    }

    /// Draws one frame into `pixmap` (which must have the image's size): records it, then
    /// rasterises it band by band (see [`canvas`]).
    pub fn draw(&mut self, pixmap: &mut Pixmap, f: &FrameInput<'_>) {
        let mut list = std::mem::take(&mut self.list);
        self.record(&mut list, f);
        list.raster_pixmap(pixmap, &mut self.raster, &mut self.band);
        self.list = list;
    }

    /// Draws one frame band by band, calling `emit(y0, rows)` with each finished band —
    /// rows `[y0, y0 + n)` of the frame, at most [`BAND_ROWS`], the same bytes
    /// [`draw`](Self::draw) would put there — before painting the next, so a band goes
    /// from the raster to its consumer while it is still in cache. Stops at the first
    /// error `emit` returns.
    pub fn draw_bands<E>(
        &mut self,
        f: &FrameInput<'_>,
        mut emit: impl FnMut(u32, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut list = std::mem::take(&mut self.list);
        let mut band = std::mem::take(&mut self.band);
        self.record(&mut list, f);
        let (w, h) = (f.image.width, f.image.height);
        let mut result = Ok(());
        let mut y0 = 0;
        while y0 < h {
            let rows = BAND_ROWS.min(h - y0);
            let data = list.raster_band(&mut band, w, h, y0, rows, &mut self.raster);
            result = emit(y0, data);
            if result.is_err() {
                break;
            }
            y0 += rows;
        }
        self.list = list;
        self.band = band;
        result
    }

    /// Records one frame into `list` (emptied first).
    fn record(&mut self, list: &mut DisplayList, f: &FrameInput<'_>) {
        list.clear();
        // The background only where the ground will not paint over it.
        list.clear_rows(ground::opaque_from(f), color(f.image.background, 1.0));
        ground::draw_ground(self, list, f);
        if f.look.footprints {
            ground::draw_footprints(list, f);
        }
        if f.look.shadow {
            ground::draw_shadows(list, f);
        }
        self.collect(f);
        self.paint(list, f);
        overlay::draw_overlays(self, list, f);
    }

    fn collect(&mut self, f: &FrameInput<'_>) {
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

    fn paint(&mut self, list: &mut DisplayList, f: &FrameInput<'_>) {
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
                    self.capsule(list, look, (a.x, a.y, ra), (b.x, b.y, rb), shade);
                    if marker {
                        let r = (0.35 * rb).clamp(1.5 * ui, 6.0 * ui);
                        self.marker(list, look, b.x, b.y, r, shade);
                    }
                }
                Prim::Head { c, radius_m } => {
                    let r = (radius_m as f32 * c.px_per_m).max(0.5);
                    self.head(list, look, c.x, c.y, r);
                }
                Prim::Triangle { p, shade } => {
                    let c = color(look.body, shade);
                    let mut pb = PathBuilder::new();
                    pb.move_to(p[0].x, p[0].y);
                    pb.line_to(p[1].x, p[1].y);
                    pb.line_to(p[2].x, p[2].y);
                    pb.close();
                    if let Some(path) = pb.finish() {
                        // A hairline in the same colour closes the anti-aliasing seams
                        // between neighbouring triangles.
                        list.fill_path(path.clone(), c);
                        list.stroke_path(path, c, 0.6);
                    }
                }
            }
        }
    }

    /// A limb: a capsule from `a` to `b` (x, y, radius in pixels; the radii differ under
    /// perspective), shaded across the limb with light from the upper left.
    fn capsule(
        &mut self,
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
    fn head(&mut self, list: &mut DisplayList, look: &LookSpec, x: f32, y: f32, r: f32) {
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
    fn marker(
        &mut self,
        list: &mut DisplayList,
        look: &LookSpec,
        x: f32,
        y: f32,
        r: f32,
        shade: f32,
    ) {
        list.disc(x, y, r, color(look.joint_color, 1.0));
        list.ring(x, y, r, 1.2, color(look.body, 0.55 * shade));
    }
}

/// `c` scaled by `shade` then moved towards white by `k`.
fn tint_shaded(c: Rgba, shade: f32, k: f32) -> Color {
    let s = |v: u8| {
        let v = (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
        (v + (1.0 - v) * k).clamp(0.0, 1.0)
    };
    Color::from_rgba(s(c.r), s(c.g), s(c.b), 1.0).unwrap_or(Color::BLACK)
}

/// Leg indices of both sides (computing them looks up site names, so once per clip).
pub fn legs_of(skeleton: &Skeleton) -> [Option<Leg>; 2] {
    [skeleton.leg(Side::Left), skeleton.leg(Side::Right)]
}

#[cfg(test)]
mod tests {
    use crate::pipeline::FrameSource;
    use crate::scene::{self, Trail, View};

    fn small(mut s: scene::Scene) -> scene::Scene {
        s.image.width = 160;
        s.image.height = 120;
        s
    }

    /// Pixels that differ between two frames.
    fn differing(a: &[u8], b: &[u8]) -> usize {
        a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| p != q).count()
    }

    #[test]
    fn every_view_draws_the_figure_and_the_ground() {
        for view in [View::Side, View::Front, View::Top, View::ThreeQuarter] {
            let mut s = small(scene::builtin());
            s.camera.view = view;
            let src = FrameSource::new(&s).expect("scene");
            let mut scratch = src.scratch().expect("scratch");
            let px = src.render(45, &mut scratch).expect("frame").data().to_vec();
            let bg = [0xf4u8, 0xf1, 0xea, 0xff];
            let body = px
                .chunks(4)
                .filter(|p| u16::from(p[2]) > u16::from(p[0]) + 40) // the blue body
                .count();
            let other = px.chunks(4).filter(|p| *p != bg).count();
            assert!(body > 100, "{view:?}: the figure is drawn ({body} px)");
            assert!(other > body + 500, "{view:?}: ground drawn too");
        }
    }

    #[test]
    fn overlays_and_look_options_change_pixels() {
        let base = small(scene::builtin());
        let render = |s: &scene::Scene| {
            let src = FrameSource::new(s).expect("scene");
            let mut scratch = src.scratch().expect("scratch");
            src.render(100, &mut scratch)
                .expect("frame")
                .data()
                .to_vec()
        };
        let reference = render(&base);
        let mut variants = Vec::new();
        let mut s = base.clone();
        s.overlay.trail = Trail::None;
        variants.push(("no trail", s));
        let mut s = base.clone();
        s.overlay.label = false;
        variants.push(("no label", s));
        let mut s = base.clone();
        s.overlay.phase_strip = false;
        variants.push(("no strip", s));
        let mut s = base.clone();
        s.look.shadow = false;
        variants.push(("no shadow", s));
        let mut s = base.clone();
        s.look.shading = false;
        variants.push(("flat", s));
        let mut s = base.clone();
        s.look.joints = true;
        variants.push(("joints", s));
        let mut s = base.clone();
        s.overlay.hud = scene::Hud::AnkleSpeed;
        variants.push(("speed HUD", s));
        let mut s = base.clone();
        s.overlay.hud = scene::Hud::Knee;
        variants.push(("knee HUD", s));
        for (name, v) in &variants {
            let px = render(v);
            assert!(differing(&reference, &px) > 10, "{name} changes nothing");
        }
    }

    #[test]
    fn a_frame_is_the_same_whatever_range_it_is_rendered_in() {
        // `--frames 150..151` must give the bytes of frame 150 of the whole clip: the
        // trajectory samples sit on one global time grid.
        let mut s = small(scene::builtin());
        for trail in [Trail::Seconds(1.5), Trail::All] {
            s.overlay.trail = trail;
            s.look.footprints = true;
            let whole = FrameSource::new(&s).expect("scene");
            let part = FrameSource::for_range(&s, 150..151).expect("scene");
            let mut a = whole.scratch().expect("scratch");
            let mut b = part.scratch().expect("scratch");
            assert!(
                whole.render(150, &mut a).expect("frame").data()
                    == part.render(150, &mut b).expect("frame").data(),
                "{trail:?}"
            );
        }
    }

    #[test]
    fn a_following_camera_scrolls_the_ground_grid() {
        // Same pose phase one gait cycle apart: the figure looks alike, the ground ticks
        // have moved by the distance walked (not a whole number of grid cells).
        let s = small(scene::builtin());
        let src = FrameSource::new(&s).expect("scene");
        let mut scratch = src.scratch().expect("scratch");
        let row = |px: &[u8]| {
            // A row inside the ground band, just under the horizon.
            let y = (0..120usize)
                .find(|&y| px[(y * 160) * 4..(y * 160 + 1) * 4] != [0xf4, 0xf1, 0xea, 0xff])
                .unwrap_or(100);
            px[((y + 3) * 160) * 4..((y + 4) * 160) * 4].to_vec()
        };
        let a = row(src.render(30, &mut scratch).expect("frame").data());
        let b = row(src.render(31, &mut scratch).expect("frame").data());
        assert_ne!(
            a, b,
            "the ticks move with the world under a following camera"
        );
    }
}
