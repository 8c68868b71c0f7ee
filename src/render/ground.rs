//! The ground plane (y = 0): its fill, grid or checker lines anchored in the world and
//! projected through the camera (so they scroll exactly with a following camera, in every
//! view), footprints and soft contact shadows.
//!
//! An orthographic side or front camera sees the plane edge-on: the ground is then a band
//! below the horizon line with a "ruler" of the grid cells along it, and shadows and prints
//! keep a small height so they still read.

use glam::DVec3;
use tiny_skia::Transform;

use super::colour::{color, shaded, smoothstep};
use super::display_list::DisplayList;
use super::input::FrameInput;
use crate::camera::Camera;
use crate::scene::GroundStyle;

/// True when the camera looks along the ground (orthographic side and front views).
fn edge_on(camera: &Camera) -> bool {
    !camera.is_perspective() && camera.forward().y.abs() < 1e-6
}

/// The first image row from which the ground paints every pixel with an opaque colour, or
/// the image height: the background need not be filled below it. The edge-on band (its
/// rows wholly below the horizon) and the top view's plane (the whole image) cover whole
/// rows.
pub(crate) fn opaque_from(f: &FrameInput<'_>) -> u32 {
    let look = f.look;
    let cam = f.camera;
    let h = f.image.height;
    if look.ground == GroundStyle::None || look.ground_color.a != 255 || !f.terrain.is_flat() {
        return h;
    }
    if !cam.is_perspective() && !edge_on(cam) {
        return 0;
    }
    if !edge_on(cam) {
        return h;
    }
    let target = cam.target();
    let horizon = cam.project(DVec3::new(target.x, 0.0, target.z)).y;
    // The band is `[top, h)`: rows from ⌈top⌉ on are wholly inside it.
    let top = horizon.max(0.0).ceil();
    if horizon.is_finite() && top < h as f32 {
        top as u32
    } else {
        h
    }
}

/// Closest two grid lines (or checker edges) may come on screen, pixels: denser lines are
/// one blur, so the grid is drawn coarser instead (see [`GridStep`]).
pub(crate) const MIN_GRID_PIXELS: f64 = 3.0;

/// Most grid lines drawn across one direction of the visible ground (and so at most this
/// squared over two checker cells): bounds the work of a frame by the image, whatever the
/// world's scale.
pub(crate) const MAX_GRID_LINES: f64 = 400.0;

/// The grid spacing a frame draws, m: the scene's `grid`, or — where its lines would be
/// denser than [`MIN_GRID_PIXELS`] or more than [`MAX_GRID_LINES`] across the visible
/// ground — the smallest `grid × 10ⁿ` that is not (every line drawn is still one of the
/// scene's lines).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GridStep {
    /// The spacing drawn, m.
    pub drawn: f64,
    /// The scene's spacing, m.
    pub asked: f64,
}

impl GridStep {
    /// The step for the visible ground of `cam`: `span` metres across at `px_per_m`
    /// (orthographic), or `span` metres of disc (perspective, `px_per_m` = `None`).
    fn for_view(asked: f64, span: f64, px_per_m: Option<f64>) -> GridStep {
        let mut drawn = asked;
        // Ten times coarser each round; 400 rounds reach any f64 scale (and stop at ∞).
        for n in 1..400 {
            let dense = px_per_m.is_some_and(|px| drawn * px < MIN_GRID_PIXELS);
            let many = span / drawn > MAX_GRID_LINES;
            if !(dense || many) || !drawn.is_finite() {
                break;
            }
            drawn = asked * 10f64.powi(n);
        }
        GridStep { drawn, asked }
    }

    /// The step a frame seen through `cam` on an image `width` × `height` draws.
    pub(crate) fn of(cam: &Camera, asked: f64, width: f64, height: f64) -> GridStep {
        let target = cam.target();
        if edge_on(cam) {
            let px = cam.project(target).px_per_m as f64;
            GridStep::for_view(asked, width / px + 2.0 * asked, Some(px))
        } else if cam.is_perspective() {
            GridStep::for_view(asked, 2.0 * disc_radius(cam, asked), None)
        } else {
            let px = cam.project(target).px_per_m as f64;
            let radius = width.hypot(height) / px / 2.0 + 2.0 * asked;
            GridStep::for_view(asked, 2.0 * radius, Some(px))
        }
    }

    /// Whether the frame draws a coarser grid than the scene asks for.
    pub(crate) fn is_reduced(&self) -> bool {
        self.drawn != self.asked
    }
}

/// Radius of the perspective view's disc of ground around the target, m.
fn disc_radius(cam: &Camera, g: f64) -> f64 {
    (12.0 * g).clamp(4.0, 40.0).max(cam.target().y * 8.0)
}

/// The side view of a terrain that is not flat: its profile along the path (a straight
/// walk's path is +Z) as a solid in the ground colour, outlined in the grid colour, with a
/// tick at every step edge.
fn draw_profile(list: &mut DisplayList, f: &FrameInput<'_>, target: DVec3, h: f32, ui: f32) {
    let cam = f.camera;
    let t = f.terrain;
    let px_per_m = f64::from(cam.project(target).px_per_m);
    let half = f64::from(f.image.width) / px_per_m / 2.0 + 1.0;
    let (a, b) = (target.z - half, target.z + half);
    let at = |s: f64, y: f64| {
        let p = cam.project(DVec3::new(target.x, y, s));
        (p.x, p.y)
    };
    // Vertices at the ends and on both sides of every breakpoint (a riser's two heights).
    let mut pts = vec![at(a, t.height(a, 0.0))];
    for s in t.breaks_between(a, b) {
        pts.push(at(s, t.height(s - 1e-9, 0.0)));
        pts.push(at(s, t.height(s, 0.0)));
    }
    pts.push(at(b, t.height(b, 0.0)));
    let bottom = h + 2.0;
    // The solid: the profile closed below the image, one polygon by exact area coverage.
    let (first, last) = (pts[0].0, pts[pts.len() - 1].0);
    list.contour(
        std::iter::once((first, bottom))
            .chain(pts.iter().copied())
            .chain(std::iter::once((last, bottom))),
    );
    list.fill_contours(color(f.look.ground_color, 1.0));
    // The outline: a 1.5 px line along the profile, drawn from its distance field.
    let grid = f.look.grid_color;
    let rgb = [grid.r, grid.g, grid.b].map(f32::from);
    list.polyline(&pts, 1.5 * ui, rgb, f32::from(grid.a) / 255.0, false);
}

/// The edge-on ground's marks along the image: where its grid lines (spacing `g`, m)
/// cross the ground line under `target` within `half_span` m of it.
struct EdgeOnMarks {
    /// Image x of each crossing and whether it is on a whole metre, in order.
    ticks: Vec<(f32, bool)>,
    /// Image x spans of the checker cells drawn.
    cells: Vec<(f32, f32)>,
}

/// [`EdgeOnMarks`] for `cam`. A view along a world axis crosses the lines across `axis`
/// only (at `k g`; the cell after line `k` drawn for even `k`); a turned one (a side view
/// following a route) crosses both families, and draws a cell where the grid indices of
/// its middle sum to an even number.
fn edge_on_marks(cam: &Camera, target: DVec3, axis: DVec3, g: f64, half_span: f64) -> EdgeOnMarks {
    let whole = |s: f64| (s - s.round()).abs() < 1e-9;
    let right = cam.right();
    let turned = right.x.abs() > 1e-12 && right.z.abs() > 1e-12;
    if !turned {
        let along = target.dot(axis);
        let first = ((along - half_span) / g).floor() as i64;
        let last = ((along + half_span) / g).ceil() as i64;
        let point = |s: f64| {
            let p = if axis == DVec3::Z {
                DVec3::new(target.x, 0.0, s)
            } else {
                DVec3::new(s, 0.0, target.z)
            };
            cam.project(p).x
        };
        return EdgeOnMarks {
            ticks: (first..=last)
                .map(|k| {
                    let s = k as f64 * g;
                    (point(s), whole(s))
                })
                .collect(),
            cells: (first..=last)
                .filter(|k| k.rem_euclid(2) == 0)
                .map(|k| (point(k as f64 * g), point((k + 1) as f64 * g)))
                .collect(),
        };
    }
    // Distances u along `right` from the target at which a line x = k g or z = k g is met.
    let mut us: Vec<(f64, bool)> = Vec::new();
    for (origin, dir) in [(target.x, right.x), (target.z, right.z)] {
        let (lo, hi) = (
            origin - half_span * dir.abs(),
            origin + half_span * dir.abs(),
        );
        for k in (lo / g).floor() as i64..=(hi / g).ceil() as i64 {
            let s = k as f64 * g;
            us.push(((s - origin) / dir, whole(s)));
        }
    }
    us.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ground = DVec3::new(target.x, 0.0, target.z);
    let x_at = |u: f64| cam.project(ground + right * u).x;
    let even = |u: f64| {
        let p = ground + right * u;
        ((p.x / g).floor() as i64 + (p.z / g).floor() as i64).rem_euclid(2) == 0
    };
    EdgeOnMarks {
        ticks: us.iter().map(|&(u, m)| (x_at(u), m)).collect(),
        cells: us
            .windows(2)
            .filter(|p| even(0.5 * (p[0].0 + p[1].0)))
            .map(|p| (x_at(p[0].0), x_at(p[1].0)))
            .collect(),
    }
}

/// Draws the ground plane and its lines.
pub(crate) fn draw_ground(list: &mut DisplayList, f: &FrameInput<'_>) {
    let look = f.look;
    if look.ground == GroundStyle::None {
        return;
    }
    let cam = f.camera;
    let (w, h) = (f.image.width as f32, f.image.height as f32);
    let ui = h / 480.0;
    let step = GridStep::of(cam, look.grid, f64::from(w), f64::from(h));
    let g = step.drawn;
    let target = cam.target();
    if edge_on(cam) {
        // The ground axis that runs across the image, and the visible span along it.
        let across = cam.project(target + DVec3::Z).x - cam.project(target).x;
        let axis = if across.abs() > 1e-3 {
            DVec3::Z
        } else {
            DVec3::X
        };
        if !f.terrain.is_flat() && axis == DVec3::Z {
            // (Before the horizon test: a camera risen with the stairs may have the plane
            // y = 0 below the image while the treads are in it.)
            draw_profile(list, f, target, h, ui);
            return;
        }
        let horizon = cam.project(DVec3::new(target.x, 0.0, target.z)).y;
        if horizon >= h {
            return;
        }
        let top = horizon.max(0.0);
        list.rect_aa(0.0, top, w, h, color(look.ground_color, 1.0));
        let px_per_m = cam.project(target).px_per_m as f64;
        let half_span = f64::from(w) / px_per_m / 2.0 + g;
        let band = (9.0 * ui).round().max(2.0);
        let marks = edge_on_marks(cam, target, axis, g, half_span);
        // Axis-aligned bars with exact area coverage (see [`fill::rect_aa`]): cheaper than
        // one anti-aliased path of them all. Opaque, so where a tick meets the horizon
        // line the overlap looks the same as their union.
        let grid = color(look.grid_color, 1.0);
        match look.ground {
            GroundStyle::Checker => {
                for &(xa, xb) in &marks.cells {
                    list.rect_aa(xa.min(xb), horizon, xa.max(xb), horizon + band, grid);
                }
            }
            _ => {
                // Ticks at every grid line, twice as long at whole metres.
                for &(x, whole) in &marks.ticks {
                    let len = if whole { 2.0 * band } else { band };
                    list.rect_aa(x - 0.5 * ui, horizon, x + 0.5 * ui, horizon + len, grid);
                }
            }
        }
        list.rect_aa(0.0, horizon - 0.5 * ui, w, horizon + ui, grid);
        return;
    }
    // A real plane: the top view sees ground everywhere; the perspective view a disc of
    // ground around the target whose lines fade towards its rim.
    let radius = if cam.is_perspective() {
        // The disc the scene's grid asks for, however coarse the lines drawn on it.
        disc_radius(cam, step.asked)
    } else {
        let px = cam.project(target).px_per_m as f64;
        f64::from(w).hypot(f64::from(h)) / px / 2.0 + 2.0 * step.asked
    };
    let centre = DVec3::new(target.x, 0.0, target.z);
    if cam.is_perspective() {
        // The disc as a 64-gon, its points behind the near plane left out.
        let n = 64;
        list.contour((0..=n).filter_map(|i| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            let p = centre + DVec3::new(a.cos(), 0.0, a.sin()) * radius;
            let c = cam.to_camera(p);
            (c.z >= Camera::NEAR).then(|| {
                let q = cam.project_camera(c);
                (q.x, q.y)
            })
        }));
        list.fill_contours(color(look.ground_color, 1.0));
    } else {
        list.fill(color(look.ground_color, 1.0));
    }
    let first = |c: f64| ((c - radius) / g).ceil() as i64;
    let last = |c: f64| ((c + radius) / g).floor() as i64;
    match look.ground {
        GroundStyle::Checker => {
            for i in first(centre.x) - 1..=last(centre.x) {
                for j in first(centre.z) - 1..=last(centre.z) {
                    if (i + j).rem_euclid(2) != 0 {
                        continue;
                    }
                    let (x, z) = (i as f64 * g, j as f64 * g);
                    let mid = DVec3::new(x + 0.5 * g, 0.0, z + 0.5 * g);
                    if (mid - centre).length() > radius {
                        continue;
                    }
                    let corners = [
                        DVec3::new(x, 0.0, z),
                        DVec3::new(x + g, 0.0, z),
                        DVec3::new(x + g, 0.0, z + g),
                        DVec3::new(x, 0.0, z + g),
                    ];
                    let cs = corners.map(|p| cam.to_camera(p));
                    if cs.iter().any(|c| c.z < Camera::NEAR) && cam.is_perspective() {
                        continue;
                    }
                    list.contour(cs.map(|c| {
                        let q = cam.project_camera(c);
                        (q.x, q.y)
                    }));
                }
            }
            list.fill_contours(shaded(look.grid_color, 1.0, 0.45));
        }
        _ => {
            // Lines of constant x, then of constant z; each spans the disc (or image) and
            // fades with its distance from the centre. Lines `ui` pixels wide from their
            // distance field (as trails are), the ink of a stroke that wide.
            let rgb = [look.grid_color.r, look.grid_color.g, look.grid_color.b].map(f32::from);
            for dir in [0, 1] {
                let c0 = if dir == 0 { centre.x } else { centre.z };
                for k in first(c0)..=last(c0) {
                    let s = k as f64 * g;
                    let d = s - c0;
                    let half = (radius * radius - d * d).max(0.0).sqrt();
                    if half <= 0.0 {
                        continue;
                    }
                    let (a, b) = if dir == 0 {
                        (
                            DVec3::new(s, 0.0, centre.z - half),
                            DVec3::new(s, 0.0, centre.z + half),
                        )
                    } else {
                        (
                            DVec3::new(centre.x - half, 0.0, s),
                            DVec3::new(centre.x + half, 0.0, s),
                        )
                    };
                    let Some((pa, pb_)) = cam.project_segment(a, b) else {
                        continue;
                    };
                    let alpha = if cam.is_perspective() {
                        1.0 - 0.85 * smoothstep(d.abs() / radius)
                    } else {
                        1.0
                    };
                    let (a, b) = ((pa.x, pa.y), (pb_.x, pb_.y));
                    list.polyline(&[a, b], ui, rgb, alpha as f32, false);
                }
            }
        }
    }
    if !f.terrain.is_flat() {
        draw_solids(list, f, centre, radius, g, ui);
    }
}

/// The part of the polygon `poly` (camera space) with z ≥ `near` (Sutherland–Hodgman).
fn clip_near(poly: &[DVec3], near: f64) -> Vec<DVec3> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 2);
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (pin, qin) = (p.z >= near, q.z >= near);
        if pin {
            out.push(p);
        }
        if pin != qin {
            let u = (near - p.z) / (q.z - p.z);
            out.push(p + (q - p) * u);
        }
    }
    out
}

/// Half the width of the ramps and stairs drawn across the path in the top and perspective
/// views, m (the terrain itself is uniform across the path; the drawn solid is a flight of
/// this width, wide enough for any step width).
pub(crate) const SOLID_HALF_WIDTH: f64 = 1.0;

/// The faces of the terrain's solids between path distances `a` and `b` (m): world
/// polygons wound with their right-hand normal into the solid, each with its shade (treads
/// and ramps on top, risers, the walls of the raised and the sunken parts on both sides).
fn solid_faces(t: &crate::terrain::Terrain, a: f64, b: f64) -> Vec<(Vec<DVec3>, f32)> {
    let w = SOLID_HALF_WIDTH;
    // The profile (s, y): ends, and both heights at every breakpoint.
    let mut prof = vec![(a, t.height(a, 0.0))];
    for s in t.breaks_between(a, b) {
        prof.push((s, t.height(s - 1e-9, 0.0)));
        prof.push((s, t.height(s, 0.0)));
    }
    prof.push((b, t.height(b, 0.0)));
    // Faces: world polygon (right-hand normal into the solid) and shade.
    let mut faces: Vec<(Vec<DVec3>, f32)> = Vec::new();
    for p in prof.windows(2) {
        let ((s0, y0), (s1, y1)) = (p[0], p[1]);
        if s1 - s0 > 1e-9 {
            if y0.abs() < 1e-9 && y1.abs() < 1e-9 {
                continue; // the ground plane itself
            }
            // Lit from above: a tread full, a ramp a little darker the steeper it is.
            // (A little darker than the plane, so a tread reads against the ground.)
            let slope = ((y1 - y0) / (s1 - s0)).atan();
            let shade = (0.93 - 0.4 * slope.abs()) as f32;
            faces.push((
                vec![
                    DVec3::new(-w, y0, s0),
                    DVec3::new(w, y0, s0),
                    DVec3::new(w, y1, s1),
                    DVec3::new(-w, y1, s1),
                ],
                shade,
            ));
        } else if (y1 - y0).abs() > 1e-9 {
            faces.push((
                vec![
                    DVec3::new(-w, y0, s0),
                    DVec3::new(w, y0, s0),
                    DVec3::new(w, y1, s0),
                    DVec3::new(-w, y1, s0),
                ],
                0.82,
            ));
        }
    }
    // The walls: between the profile and y = 0, its raised part and its sunken part apart.
    for above in [true, false] {
        let clip = |y: f64| if above { y.max(0.0) } else { y.min(0.0) };
        if !prof
            .iter()
            .any(|&(_, y)| if above { y > 1e-9 } else { y < -1e-9 })
        {
            continue;
        }
        for x in [-w, w] {
            let mut wall: Vec<DVec3> = prof
                .iter()
                .map(|&(s, y)| DVec3::new(x, clip(y), s))
                .collect();
            wall.push(DVec3::new(x, 0.0, b));
            wall.push(DVec3::new(x, 0.0, a));
            // Increasing s then back along y = 0 winds +X: into the solid at x = −w for a
            // raised part, at x = +w for a cut (whose material is outside it).
            if (x > 0.0) == above {
                wall.reverse();
            }
            faces.push((wall, 0.7));
        }
    }
    faces
}

/// Ramps and stairs seen from above or in perspective: each piece of the terrain's profile
/// within `radius` m of `centre` drawn as a slab across the path ([`SOLID_HALF_WIDTH`]
/// either side of x = 0) over the ground plane — ramp planes and treads on top, risers
/// across, the side walls the camera sees — in the ground colour shaded by facing, edges
/// in the grid colour, far faces first. A face is drawn when it faces the camera: each is
/// wound with its right-hand normal into the solid, so its image winds the same way as the
/// ground's own upward face exactly when the camera sees its outside. Below y = 0 (stairs
/// down) the walls are the cut's.
fn draw_solids(
    list: &mut DisplayList,
    f: &FrameInput<'_>,
    centre: DVec3,
    radius: f64,
    g: f64,
    ui: f32,
) {
    let (cam, look) = (f.camera, f.look);
    let faces = solid_faces(f.terrain, centre.z - radius, centre.z + radius);
    // The ground's upward face at the centre, wound into the ground as the faces are: the
    // sign a face seen from outside has in the image.
    let area = |pts: &[(f32, f32)]| -> f32 {
        let n = pts.len();
        (0..n)
            .map(|i| {
                let (p, q) = (pts[i], pts[(i + 1) % n]);
                p.0 * q.1 - q.0 * p.1
            })
            .sum::<f32>()
    };
    // A polygon in the image: clipped to the near plane first in perspective (a wall or
    // landing may reach behind the camera); `None` when nothing of it is in front.
    let project = |poly: &[DVec3]| -> Option<Vec<(f32, f32)>> {
        let cs: Vec<DVec3> = poly.iter().map(|&p| cam.to_camera(p)).collect();
        let cs = if cam.is_perspective() {
            clip_near(&cs, Camera::NEAR)
        } else {
            cs
        };
        (cs.len() >= 3).then(|| {
            cs.iter()
                .map(|&c| {
                    let q = cam.project_camera(c);
                    (q.x, q.y)
                })
                .collect()
        })
    };
    let q = 0.25;
    let reference = [
        DVec3::new(centre.x - q, 0.0, centre.z - q),
        DVec3::new(centre.x + q, 0.0, centre.z - q),
        DVec3::new(centre.x + q, 0.0, centre.z + q),
        DVec3::new(centre.x - q, 0.0, centre.z + q),
    ];
    let Some(front) = project(&reference).map(|r| area(&r).signum()) else {
        return;
    };
    // (camera depth, image polygon, shade, world polygon) of each face seen.
    type Seen<'a> = (f64, Vec<(f32, f32)>, f32, &'a [DVec3]);
    let mut drawn: Vec<Seen> = faces
        .iter()
        .filter_map(|(poly, shade)| {
            let img = project(poly)?;
            let a = area(&img);
            // Edge-on (a riser from straight above) or facing away: not seen.
            (a.abs() > 0.5 && a.signum() == front).then(|| {
                let depth =
                    poly.iter().map(|&p| cam.to_camera(p).z).sum::<f64>() / poly.len() as f64;
                (depth, img, *shade, poly.as_slice())
            })
        })
        .collect();
    drawn.sort_by(|x, y| y.0.total_cmp(&x.0));
    let grid = look.grid_color;
    let rgb = [grid.r, grid.g, grid.b].map(f32::from);
    let alpha = f32::from(grid.a) / 255.0;
    for (_, img, shade, poly) in drawn {
        list.contour(img.iter().copied());
        list.fill_contours(color(look.ground_color, shade));
        if look.ground == GroundStyle::Grid && poly.len() == 4 && poly[0].z < poly[2].z {
            top_grid(list, cam, poly, g, ui, rgb, alpha);
        }
        let mut edge = img.clone();
        edge.push(img[0]);
        list.polyline(&edge, ui, rgb, 0.8 * alpha, false);
    }
}

/// The ground's grid (spacing `g`, m, lines at whole multiples of it as on the plane) on a
/// tread or ramp face `top` (`[(−w, y0, s0), (w, y0, s0), (w, y1, s1), (−w, y1, s1)]`):
/// lines along the path at each x, and across it at each z, on the face's plane.
fn top_grid(
    list: &mut DisplayList,
    cam: &Camera,
    top: &[DVec3],
    g: f64,
    ui: f32,
    rgb: [f32; 3],
    alpha: f32,
) {
    let (p0, p2) = (top[0], top[2]);
    let (w, s0, s1) = (p2.x, p0.z, p2.z);
    let y_at = |z: f64| p0.y + (p2.y - p0.y) * (z - s0) / (s1 - s0);
    let mut line = |a: DVec3, b: DVec3| {
        if let Some((pa, pb)) = cam.project_segment(a, b) {
            list.polyline(&[(pa.x, pa.y), (pb.x, pb.y)], ui, rgb, alpha, false);
        }
    };
    let k0 = (-w / g).ceil() as i64;
    let k1 = (w / g).floor() as i64;
    for k in k0..=k1 {
        let x = k as f64 * g;
        if x.abs() < w - 1e-9 {
            line(DVec3::new(x, p0.y, s0), DVec3::new(x, p2.y, s1));
        }
    }
    let j0 = (s0 / g).ceil() as i64;
    let j1 = (s1 / g).floor() as i64;
    for j in j0..=j1 {
        let z = j as f64 * g;
        if z > s0 + 1e-9 && z < s1 - 1e-9 {
            line(DVec3::new(-w, y_at(z), z), DVec3::new(w, y_at(z), z));
        }
    }
}

/// The affine map taking the unit circle to the image of the ground ellipse centred at
/// `c` (y = 0) with semi-axes `ru` along the unit ground vector `u` and `rv` across it.
/// Under perspective it is the ellipse's tangent-plane approximation at its centre, which
/// is exact to well under a pixel at the sizes of shadows and prints. Edge-on, the ellipse
/// keeps `min_h` pixels of height.
fn ground_ellipse(cam: &Camera, c: DVec3, u: DVec3, ru: f64, rv: f64, min_h: f32) -> Transform {
    let v = DVec3::new(-u.z, 0.0, u.x);
    let pc = cam.project(c);
    let pu = cam.project(c + u * ru);
    let pv = cam.project(c + v * rv);
    let (ux, uy) = (pu.x - pc.x, pu.y - pc.y);
    let (vx, vy) = (pv.x - pc.x, pv.y - pc.y);
    if edge_on(cam) {
        // Seen edge-on the ellipse has no height; give it some (as if seen from slightly
        // above) so shadows and prints read, centred a little below the ground line.
        let half_w = ux.hypot(vx);
        let half_h = min_h.max(0.1 * half_w);
        return Transform::from_row(half_w, 0.0, 0.0, half_h, pc.x, pc.y + 0.35 * half_h);
    }
    Transform::from_row(ux, uy, vx, vy, pc.x, pc.y)
}

/// A soft ellipse: `alpha` at its centre, fading to nothing at its rim.
fn soft_ellipse(list: &mut DisplayList, ts: Transform, col: crate::scene::Rgba, alpha: f32) {
    if alpha <= 0.004 {
        return;
    }
    list.soft_ellipse(&ts, shaded(col, 1.0, alpha));
}

/// The ground's height under world (x, z), m: the terrain's (a straight walk's path
/// distance is z), 0 on flat ground.
fn surface_y(f: &FrameInput<'_>, x: f64, z: f64) -> f64 {
    if f.terrain.is_flat() {
        0.0
    } else {
        f.terrain.height(z, x)
    }
}

/// Contact shadows: a broad one under the body and one under each foot whose opacity
/// falls as the foot lifts (gone by a quarter of the figure's leg length).
pub(crate) fn draw_shadows(list: &mut DisplayList, f: &FrameInput<'_>) {
    let cam = f.camera;
    let h = f.skeleton.height();
    let ui = f.image.height as f32 / 480.0;
    let shadow = crate::scene::Rgba::rgb(0x2a, 0x26, 0x22);
    let a0 = f.look.shadow_opacity as f32;
    let root = f.world.pos[0];
    let ts = ground_ellipse(
        cam,
        DVec3::new(root.x, surface_y(f, root.x, root.z), root.z),
        DVec3::Z,
        0.2 * h,
        0.13 * h,
        4.0 * ui,
    );
    soft_ellipse(list, ts, shadow, 0.6 * a0);
    for leg in f.clip.legs.iter().flatten() {
        let heel = f.skeleton.site_world(leg.heel, f.world);
        let toe = f.skeleton.site_world(leg.toe, f.world);
        let mid = 0.5 * (heel + toe);
        // Heights above the surface under the foot (a tread, a ramp), where the shadow lies.
        let ground = surface_y(f, mid.x, mid.z);
        let lift = (heel.y - surface_y(f, heel.x, heel.z))
            .min(toe.y - surface_y(f, toe.x, toe.z))
            .max(0.0);
        let fade = 1.0 - smoothstep(lift / (0.14 * h));
        let dir = DVec3::new(toe.x - heel.x, 0.0, toe.z - heel.z);
        let len = dir.length();
        let u = if len > 1e-6 { dir / len } else { DVec3::Z };
        // A lifted foot's shadow spreads a little as it fades.
        let spread = 1.0 + 0.5 * (1.0 - fade);
        let ts = ground_ellipse(
            cam,
            DVec3::new(mid.x, ground, mid.z),
            u,
            (0.5 * len + 0.02 * h) * spread,
            0.035 * h * spread,
            3.0 * ui,
        );
        soft_ellipse(list, ts, shadow, a0 * fade as f32);
    }
}

/// Prints of the planted feet up to now: a forefoot and a heel pad per step.
pub(crate) fn draw_footprints(list: &mut DisplayList, f: &FrameInput<'_>) {
    let cam = f.camera;
    let ui = f.image.height as f32 / 480.0;
    let h = f.skeleton.height();
    let col = color(f.look.footprint_color, 1.0);
    let (w, ih) = (f.image.width as f32, f.image.height as f32);
    let n = f.clip.footprints.partition_point(|p| p.t <= f.t);
    for p in &f.clip.footprints[..n] {
        // Cull prints off screen.
        let c = cam.to_camera(p.heel);
        if cam.is_perspective() && c.z < Camera::NEAR {
            continue;
        }
        let q = cam.project_camera(c);
        let m = 0.3 * h as f32 * q.px_per_m;
        if q.x < -m || q.x > w + m || q.y < -m || q.y > ih + m {
            continue;
        }
        let dir = p.toe - p.heel;
        let len = dir.length();
        if len < 1e-6 {
            continue;
        }
        let u = dir / len;
        for (at, ru, rv) in [(0.68, 0.3 * len, 0.024 * h), (0.16, 0.15 * len, 0.019 * h)] {
            let mut c = p.heel + dir * at;
            // On a terrain the print lies on the surface under it (its tread).
            c.y = surface_y(f, c.x, c.z);
            if cam.is_perspective() && cam.to_camera(c).z < Camera::NEAR {
                continue;
            }
            list.ellipse(&ground_ellipse(cam, c, u, ru, rv, 1.5 * ui), col);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{Feature, Terrain};

    #[test]
    fn a_flight_of_stairs_is_treads_risers_and_walls_wound_into_the_solid() {
        let t = Terrain::new(vec![Feature::Stairs {
            start: 2.0,
            riser: 0.17,
            tread: 0.3,
            count: 3,
            up: true,
            landing: 0.3,
        }])
        .expect("terrain");
        let faces = solid_faces(&t, 0.0, 4.0);
        let normal = |p: &[DVec3]| (p[1] - p[0]).cross(p[2] - p[1]);
        // A riser at each step edge, facing back down the flight (its winding's normal
        // +Z: into the step ahead).
        let risers: Vec<_> = faces
            .iter()
            .filter(|(p, _)| normal(p).z.abs() > 1e-9 && normal(p).y.abs() < 1e-9)
            .collect();
        assert_eq!(risers.len(), 3);
        for (k, (p, _)) in risers.iter().enumerate() {
            assert!((p[0].z - (2.0 + 0.3 * k as f64)).abs() < 1e-9, "{p:?}");
            assert!(normal(p).z > 0.0, "{p:?}");
        }
        // Treads (and the top) at each step's height, wound into the solid (normal down);
        // nothing for the ground before the flight.
        let tops: Vec<_> = faces.iter().filter(|(p, _)| normal(p).y < -1e-9).collect();
        assert_eq!(tops.len(), 3);
        for (p, _) in &tops {
            assert!(p.iter().all(|q| q.y > 0.1), "{p:?}");
        }
        // One wall each side for the raised part, none for a sunken one.
        let walls: Vec<_> = faces.iter().filter(|(p, _)| p.len() > 4).collect();
        assert_eq!(walls.len(), 2);
        for (p, _) in walls {
            let x = p[0].x;
            assert!(p.iter().all(|q| q.x == x && q.y >= 0.0));
            // Into the solid: the winding's normal (Newell's x component) −X on the +X side.
            let nx: f64 = (0..p.len())
                .map(|i| {
                    let (a, b) = (p[i], p[(i + 1) % p.len()]);
                    (a.y - b.y) * (a.z + b.z)
                })
                .sum();
            assert!(nx.signum() == -x.signum(), "x = {x}: normal x {nx}");
        }
    }

    #[test]
    fn a_polygon_through_the_near_plane_keeps_its_part_in_front() {
        let sq = [
            DVec3::new(-1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, 3.0),
            DVec3::new(-1.0, 0.0, 3.0),
        ];
        let c = clip_near(&sq, 0.5);
        assert_eq!(c.len(), 4);
        assert!(c.iter().all(|p| p.z >= 0.5 - 1e-12));
        assert_eq!(c.iter().filter(|p| (p.z - 0.5).abs() < 1e-12).count(), 2);
        assert!(clip_near(&sq.map(|p| p - DVec3::Z * 10.0), 0.5).is_empty());
    }

    #[test]
    fn a_grid_is_drawn_as_asked_where_its_lines_can_be_seen() {
        // The default side view: 0.5 m cells, ~105 px apart, ~13 across the image.
        assert_eq!(GridStep::for_view(0.5, 6.6, Some(105.0)).drawn, 0.5);
        assert!(!GridStep::for_view(0.5, 6.6, Some(105.0)).is_reduced());
    }

    #[test]
    fn a_grid_too_dense_or_too_many_is_drawn_coarser_by_powers_of_ten() {
        // 0.05 m at 1 px/m: 0.05 px apart → every 5 m (5 px).
        let s = GridStep::for_view(0.05, 800.0, Some(1.0));
        assert!(s.is_reduced());
        assert!((s.drawn - 5.0).abs() < 1e-9, "{}", s.drawn);
        // A perspective disc of 1.6e6 m: at most MAX_GRID_LINES lines across.
        let s = GridStep::for_view(0.05, 1.6e6, None);
        assert!(1.6e6 / s.drawn <= MAX_GRID_LINES && 1.6e6 / (s.drawn / 10.0) > MAX_GRID_LINES);
        // Any scale terminates with a bounded count.
        for px in [1e-300, 1e-12, 1e-3] {
            let s = GridStep::for_view(0.05, 640.0 / px, Some(px));
            assert!((640.0 / px) / s.drawn <= MAX_GRID_LINES || !s.drawn.is_finite());
            assert!(s.drawn * px >= MIN_GRID_PIXELS || !s.drawn.is_finite());
        }
    }
}
