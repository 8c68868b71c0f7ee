//! Rasterisation: a posed figure seen through a camera → pixels.
//!
//! tiny-skia is confined to this module, to the charts of [`crate::plot`] (which draw with
//! it directly), and to the [`tiny_skia::Pixmap`] a whole frame is painted into and handed
//! to the encoders ([`crate::pipeline`], [`crate::encode`]); a streamed frame leaves here
//! as plain RGBA rows ([`Renderer::draw_bands`]). A frame is first recorded into a
//! [`DisplayList`] of raster operations, then painted band by band ([`display_list`]) —
//! shapes straight from their distance fields (limbs, trails, grid lines, discs, rectangles),
//! polygons (the perspective ground, checker squares, mesh triangles) by exact area
//! coverage ([`poly`]). It is painted in layers over the
//! background (premultiplied: over an opaque background its bytes are plain RGBA; over a
//! translucent one [`crate::frame::FrameSource`] converts them to straight alpha):
//!
//! 1. the ground (plane, grid or checker lines anchored in the world) — [`ground`];
//! 2. footprints and soft contact shadows, lying in the ground plane;
//! 3. the figure: shaded capsules sorted back to front by depth (painter's algorithm;
//!    pixels a nearer limb covers are skipped, with the same result), far-side limbs
//!    darker, optional joint markers;
//! 4. overlays: ankle and pelvis trajectories, the frame/time label, the gait-phase strip
//!    and the curve HUD — [`overlay`], [`hud`].
//!
//! Everything per clip (trajectory samples, footprints, leg indices) is computed once in a
//! [`ClipData`]; a frame only reads it ([`FrameInput`]), so rendering stays a pure function
//! of the frame.
//!
//! The submodules depend on each other one way, from the bottom up (no import circle;
//! `tools/module_cycles.py src/render` checks it):
//!
//! * [`band`] (the strips of pixels everything paints into), [`input`] (what a frame is
//!   drawn from), and pixel arithmetic and colours, which depend on nothing here;
//! * the raster primitives — rectangle fills, discs and ellipses, capsules and polylines,
//!   glyph blits — which paint into a band;
//! * the [`display_list`], which records operations and dispatches each to a primitive;
//! * [`text`] layout, the shared overlay marks, the figure, the [`ground`], the [`hud`]
//!   and the [`overlay`]s (which call the HUD), each recording into a display list;
//! * this module's [`Renderer`], which records a frame with all of them and rasterises it.

pub mod band;
pub(crate) mod capsule;
pub(crate) mod colour;
pub mod display_list;
pub(crate) mod figure;
pub(crate) mod fill;
pub(crate) mod glyph;
pub mod ground;
pub mod hud;
pub mod input;
pub(crate) mod marks;
pub mod overlay;
pub(crate) mod pixel;
pub(crate) mod poly;
pub(crate) mod shapes;
pub mod text;

use tiny_skia::Pixmap;

pub use self::band::BAND_ROWS;
pub use self::display_list::DisplayList;
pub use self::input::{ClipData, Footprint, FrameInput, Samples, TrailPath};

use self::colour::color;
use self::display_list::RasterScratch;
use self::figure::Figure;
use self::marks::OverlayScratch;
use crate::skeleton::{Leg, Side, Skeleton};

/// Draws frames; owns reusable scratch buffers so a frame allocates almost nothing.
#[derive(Default)]
pub struct Renderer {
    /// The figure's primitives and their painting order.
    figure: Figure,
    /// Scratch for the overlays: polyline points, label text, and the text renderer with
    /// its glyph cache (which lives as long as the renderer).
    overlay: OverlayScratch,
    /// Scratch for rasterising display lists (line buffers, the capsules' occlusion plan).
    raster: RasterScratch,
    /// The frame being drawn, recorded (kept for its allocations).
    list: DisplayList,
    /// A band (with margins), for streamed frames.
    band: Vec<u8>,
}

impl Renderer {
    /// A renderer with empty scratch buffers.
    pub fn new() -> Renderer {
        Renderer::default()
    }

    /// Draws one frame into `pixmap` (which must have the image's size): records it, then
    /// rasterises it band by band (see [`display_list`]).
    pub fn draw(&mut self, pixmap: &mut Pixmap, f: &FrameInput<'_>) {
        let mut list = std::mem::take(&mut self.list);
        self.record(&mut list, f);
        list.raster_pixmap(pixmap, &mut self.raster);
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
        list.set_size(f.image.width, f.image.height);
        // The background only where the ground will not paint over it.
        list.clear_rows(ground::opaque_from(f), color(f.image.background, 1.0));
        ground::draw_ground(list, f);
        if f.look.footprints {
            ground::draw_footprints(list, f);
        }
        if f.look.shadow {
            ground::draw_shadows(list, f);
        }
        self.figure.collect(f);
        self.figure.paint(list, f);
        overlay::draw_overlays(&mut self.overlay, list, f);
    }
}

/// Warnings about how the scene's frames will be drawn, decided once before any frame: a
/// ground grid too dense for the image is drawn coarser (see [`ground::GridStep`]).
pub(crate) fn scene_warnings(scene: &crate::scene::Scene) -> Vec<String> {
    // The figure file's own warnings (joints carried along) come first.
    let mut warnings = scene.figure_warnings.clone();
    warnings.extend(ground_warnings(scene));
    warnings
}

/// The ground-grid part of [`scene_warnings`].
fn ground_warnings(scene: &crate::scene::Scene) -> Vec<String> {
    let look = &scene.look;
    if look.ground == crate::scene::GroundStyle::None {
        return Vec::new();
    }
    let cam = crate::camera::Camera::new(&scene.camera, &scene.image, None);
    let step = ground::GridStep::of(
        &cam,
        look.grid,
        f64::from(scene.image.width),
        f64::from(scene.image.height),
    );
    if step.is_reduced() {
        vec![format!(
            "{}: warning: <look grid=\"{}\"> lines would be denser than {} px apart or more than {} across the visible ground at this camera; the ground grid is drawn every {} m instead",
            scene.source,
            step.asked,
            ground::MIN_GRID_PIXELS,
            ground::MAX_GRID_LINES,
            step.drawn
        )]
    } else {
        Vec::new()
    }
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
    fn a_thinned_trail_is_the_same_whatever_range_it_is_rendered_in() {
        // Five minutes in, the 60 Hz grid is past the trail's whole stretch (2 × 4096
        // samples): the trail is thinned, by a rule of the frame's time alone.
        let xml = r#"<scene fps="30" duration="310"><walk/>
            <overlay trail="all" hud="knee"/><image width="160" height="120"/></scene>"#;
        let s = scene::parse(xml.as_bytes(), std::path::Path::new("s.xml"), ".".as_ref())
            .expect("scene");
        let frame = 9000;
        let render = |range: std::ops::Range<usize>| {
            let src = FrameSource::for_range(&s, range).expect("scene");
            assert!(!src.clip().path.is_empty());
            let mut scratch = src.scratch().expect("scratch");
            src.render(frame, &mut scratch)
                .expect("frame")
                .data()
                .to_vec()
        };
        let one = render(frame..frame + 1);
        assert!(one == render(frame - 10..frame + 1), "a short range");
        assert!(one == render(0..frame + 5), "from the start");
        let mut none = s.clone();
        none.overlay.trail = Trail::None;
        let src = FrameSource::for_range(&none, frame..frame + 1).expect("scene");
        let mut scratch = src.scratch().expect("scratch");
        let px = src
            .render(frame, &mut scratch)
            .expect("frame")
            .data()
            .to_vec();
        assert!(differing(&one, &px) > 50, "the thinned trail is drawn");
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
