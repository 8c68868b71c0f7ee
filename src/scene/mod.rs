//! Scene files: loading, validation and resolution into a [`Scene`] with no optional
//! defaults left. The format is documented in `docs/scene-format.md`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;

mod colour;
pub mod ground;
mod limits;
pub mod look;

pub use colour::Rgba;
pub use ground::GroundSpec;
pub use limits::{FPS_RANGE, MAX_COORD, MAX_DURATION, MAX_FRAMES, MAX_PIXELS, MAX_SIDE};
pub use look::{GroundStyle, Hud, LookSpec, OverlaySpec, Trail};

use crate::figure::{self, FigureError};
use crate::gait::route::{Route, RouteError};
use crate::gait::{self, GaitError, GaitParams, WalkAttributes};
use crate::skeleton::Skeleton;
use crate::xml::{self, Element, FileError, Loc, XmlError, XmlLimits};

pub mod script;
pub mod validate;

pub use script::{Script, ScriptGoal, ScriptKeyframes, ScriptPath};

/// Which way the camera looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Orthographic, from the figure's right side (looking along +X), walking left→right.
    Side,
    /// Orthographic, from in front (looking along −Z).
    Front,
    /// Orthographic, from above (looking down −Y), +Z up the image.
    Top,
    /// Perspective three-quarter view from front-right and slightly above.
    ThreeQuarter,
}

/// Where the perspective camera's eye is, resolved at load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Eye {
    /// At this point (world, m); a following camera moves it with the pelvis's horizontal
    /// travel, like the target.
    At(DVec3),
    /// This offset (world, m) from the target, wherever the target is: the default
    /// three-quarter eye, front-right of the figure and a little above, scaled with its
    /// height (`(−2.6, 0.9, 3.2) × height / 1.75`).
    FromTarget(DVec3),
}

/// How big the orthographic views draw the world, resolved at load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Framing {
    /// `scale`: pixels per metre at the reference image height of 480 px (scaled with the
    /// image height).
    Scale(f64),
    /// The default: a figure this tall (m) fills 62 % of the image height.
    FitFigure(f64),
}

/// The camera, fully resolved at load: no defaults are left for the frame to work out.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSpec {
    /// View direction.
    pub view: View,
    /// Follow the pelvis (smoothed over one gait cycle) instead of staying fixed. Along a
    /// route a side or front view also turns with the walker's heading (smoothed over the
    /// same cycle), keeping the walk in profile or face on; top and three-quarter views
    /// keep their direction.
    pub follow: bool,
    /// Point the camera looks at (world, m); a following camera adds the pelvis's
    /// horizontal travel. Default: 0.48 × the figure's height above the origin.
    pub target: DVec3,
    /// Eye of the perspective (three-quarter) view.
    pub eye: Eye,
    /// Scale of the orthographic views.
    pub framing: Framing,
    /// Perspective vertical field of view, degrees (1–170, default 40).
    pub fov: f64,
}

/// Output image settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageSpec {
    /// Width, pixels (1..=8192).
    pub width: u32,
    /// Height, pixels (1..=8192).
    pub height: u32,
    /// Background colour, sRGB with straight alpha. Below alpha 255 the frames keep the
    /// alpha: PNG, APNG and contact sheets store it, a GIF makes pixels under alpha 128
    /// transparent, and an MP4 (no alpha) is refused before any frame is drawn.
    pub background: Rgba,
}

/// The walk, resolved at load: the gait laws applied to the `<walk>` attributes for this
/// figure (see [`crate::gait::resolve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WalkSpec {
    /// The walk's parameters (seconds, metres, radians).
    pub params: GaitParams,
    /// Where the element is, for errors found when the walk is planned.
    pub loc: Option<Loc>,
    /// The `<route>` the walk follows, built at load (`None`: straight along +Z).
    pub route: Option<Arc<Route>>,
    /// Velocity keys (`<speed>` children), in increasing time; empty for one speed.
    pub speeds: Vec<gait::SpeedKey>,
    /// Where each `<speed>` is, by index into `speeds`.
    pub speed_locs: Vec<Loc>,
    /// Turns on the spot (`<turn>` children), in increasing time; empty for none.
    pub turns: Vec<gait::TurnKey>,
    /// Where each `<turn>` is, by index into `turns`.
    pub turn_locs: Vec<Loc>,
}

/// A fully resolved scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Where the scene came from (a path or `<built-in>`), for messages.
    pub source: String,
    /// Frames per second.
    pub fps: f64,
    /// Length, seconds.
    pub duration: f64,
    /// Number of frames: frame i is at time i / fps, for i in 0..frame_count.
    pub frame_count: usize,
    /// The figure.
    pub skeleton: Arc<Skeleton>,
    /// The walk, if any.
    pub walk: Option<WalkSpec>,
    /// The camera.
    pub camera: CameraSpec,
    /// Output image.
    pub image: ImageSpec,
    /// Explicit motion curves: `<path>`, `<keyframes>`, `<goal>` (empty when none).
    pub script: Script,
    /// How the figure and ground look (`<look>`).
    pub look: LookSpec,
    /// Overlays (`<overlay>`); none without the element.
    pub overlay: OverlaySpec,
    /// Warnings from reading the figure file (`FILE:LINE:COL: warning: …`; see
    /// [`figure::RawFigure::warnings`]), printed with the scene's other warnings.
    pub figure_warnings: Vec<String>,
    /// The ground the walk goes over (`<ground>`); flat without the element.
    pub ground: GroundSpec,
}

/// Errors loading a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// A syntax or value error at a position.
    #[error(transparent)]
    Xml(#[from] XmlError),
    /// The `<walk>` asks for a walk the gait laws cannot produce.
    #[error("{loc}: <walk>: {source}")]
    Walk {
        /// The `<walk>` element.
        loc: Loc,
        /// Why.
        source: GaitError,
    },
    /// The figure the scene names could not be loaded.
    #[error("{loc}: figure: {source}")]
    Figure {
        /// The `<figure>` element.
        loc: Loc,
        /// Why.
        source: FigureError,
    },
}

/// An XML Schema (XSD 1.0) of the scene format: every element and attribute the loader
/// accepts, with its type and, where the loader has one, its range. Editors use it to
/// complete and check scenes (`strider schema` prints it). It checks the form of each
/// value; what needs several values together (the walk's gait laws, `duration × fps`, a
/// figure file's joints) is the loader's.
pub const SCHEMA: &str = include_str!("scene.xsd");

/// The built-in default scene: a 1.75 m figure walking at 1.3 m/s for 10 s at 30 fps,
/// seen from the side by a following camera, 640×480.
pub const DEFAULT_SCENE: &str = r##"<scene fps="30" duration="10">
  <figure height="1.75"/>
  <walk velocity="1.3"/>
  <camera view="side" follow="true"/>
  <image width="640" height="480" background="#f4f1ea"/>
  <look shading="gradient" ground="grid" shadow="true" footprints="true"/>
  <overlay trail="1.5" label="true" phase-strip="true"/>
</scene>
"##;

/// Loads a scene file; relative figure paths resolve against the scene's directory.
///
/// A `<figure src>` must resolve (symbolic links followed) to a file inside the scene's
/// directory tree: a scene from an untrusted source cannot make strider read, or quote in
/// an error, a file elsewhere. [`load_with`] allows more directories.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_with(path, &[])
}

/// As [`load`], with `figure_dirs` also allowed to hold the scene's figure file.
pub fn load_with(path: &Path, figure_dirs: &[PathBuf]) -> Result<Scene, SceneError> {
    let bytes = xml::read_limited(path, XmlLimits::SCENE.max_bytes)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_within(&bytes, path, &base, figure_dirs)
}

/// The files a scene file reads: the scene itself, then the figure file its
/// `<figure src="…">` names (resolved against the scene's directory, as [`load`] does), if
/// any. For a command line that must not write over its inputs.
pub fn input_files(path: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let bytes = xml::read_limited(path, XmlLimits::SCENE.max_bytes)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let root = xml::parse_document(&bytes, path, XmlLimits::SCENE)?;
    let mut files = vec![path.to_path_buf()];
    if let Some(src) = root
        .single_child("figure")?
        .and_then(|figure| figure.attr("src"))
    {
        files.push(base.join(src.value.trim()));
    }
    Ok(files)
}

/// The built-in default scene.
pub fn builtin() -> Scene {
    // The built-in scene is a constant this crate tests; failing to parse it is a bug.
    parse(
        DEFAULT_SCENE.as_bytes(),
        Path::new("<built-in scene>"),
        Path::new("."),
    )
    .expect("the built-in scene is valid")
}

/// Parses scene XML. `file` names it in messages; `base` resolves relative paths.
pub fn parse(src: &[u8], file: &Path, base: &Path) -> Result<Scene, SceneError> {
    parse_within(src, file, base, &[])
}

/// As [`parse`], with `figure_dirs` also allowed to hold the figure file (besides `base`'s
/// tree).
pub fn parse_within(
    src: &[u8],
    file: &Path,
    base: &Path,
    figure_dirs: &[PathBuf],
) -> Result<Scene, SceneError> {
    let root = xml::parse_document(src, file, XmlLimits::SCENE)?;
    let (fps, duration, frames) = parse_root(&root)?;
    let (skeleton, figure_warnings) =
        parse_figure(root.single_child("figure")?, base, figure_dirs, &root)?;
    let skeleton = Arc::new(skeleton);
    let walk = parse_walk_spec(root.single_child("walk")?, skeleton.height())?;
    let camera = parse_camera(root.single_child("camera")?, skeleton.height())?;
    let image = parse_image(root.single_child("image")?)?;
    let script = script::parse_script(&root, &skeleton)?;
    let look = look::parse_look(root.single_child("look")?)?;
    let overlay = look::parse_overlay(root.single_child("overlay")?)?;
    let ground_el = root.single_child("ground")?;
    let ground = ground::parse_ground(ground_el)?;
    if let (Some(el), Some(w)) = (ground_el, &walk) {
        // Terrain moves the one-speed straight walk onto the surface; along a route or
        // through speed changes it is not built yet, so the pair is refused rather than
        // walked on flat ground.
        if !ground.terrain.is_flat()
            && (w.route.is_some() || !w.speeds.is_empty() || !w.turns.is_empty())
        {
            return Err(el
                .error(
                    "a <ground> with ramps or stairs cannot be combined with a <route>, <speed> keys or <turn>s (terrain is walked straight at one speed); remove one of them",
                )
                .into());
        }
    }
    Ok(Scene {
        source: file.display().to_string(),
        fps,
        duration,
        frame_count: frames as usize,
        skeleton,
        walk,
        camera,
        image,
        script,
        look,
        overlay,
        figure_warnings,
        ground,
    })
}

/// The root element: its name, attributes and children, and the clip's length (fps,
/// duration s, frame count).
fn parse_root(root: &Element) -> Result<(f64, f64, f64), XmlError> {
    if root.name != "scene" {
        return Err(root.error(format!(
            "the root element is <{}>; a scene file starts with <scene>",
            root.name
        )));
    }
    root.check_attrs(&["fps", "duration"])?;
    root.check_children(&[
        "figure",
        "walk",
        "camera",
        "image",
        "look",
        "overlay",
        "ground",
        "path",
        "keyframes",
        "goal",
    ])?;
    let fps = root
        .f64_in("fps", FPS_RANGE.0, FPS_RANGE.1, "frames/s")?
        .unwrap_or(30.0);
    let duration = root
        .positive("duration", MAX_DURATION, "s")?
        .unwrap_or(10.0);
    let frames = (duration * fps).round();
    if frames < 1.0 || frames > MAX_FRAMES as f64 {
        return Err(root.error(format!(
            "duration × fps = {frames} frames; valid: 1 to {MAX_FRAMES} frames"
        )));
    }
    Ok((fps, duration, frames))
}

/// The `<walk>`, if any, resolved for a figure `height` m tall.
fn parse_walk_spec(el: Option<&Element>, height: f64) -> Result<Option<WalkSpec>, SceneError> {
    let Some(el) = el else {
        return Ok(None);
    };
    let attrs = parse_walk(el)?;
    let params = gait::resolve(&attrs, height).map_err(|source| SceneError::Walk {
        loc: el.loc.clone(),
        source,
    })?;
    let (speeds, speed_locs) = parse_speed_keys(el, &attrs, &params, height)?;
    // A route's tightest curve is checked against the longest step the walk takes on it.
    let longest_step = speeds
        .iter()
        .map(|k| k.params.step_length)
        .fold(params.step_length, f64::max);
    let route = match el.single_child("route")? {
        Some(r) => Some(Arc::new(parse_route(r, longest_step)?)),
        None => None,
    };
    let (turns, turn_locs) = parse_turn_keys(el)?;
    if let Some(at) = turn_locs.first() {
        // A turn on the spot is planned on the straight one-speed walk's standing
        // stretches; along a route or through speed changes it is not built, so the pair is
        // refused rather than ignored.
        if route.is_some() || !speeds.is_empty() {
            return Err(XmlError {
                loc: at.clone(),
                message: "<turn> cannot be combined with <route> or <speed> keys (a turn on the spot is taken while standing before or after a straight walk); remove one of them".into(),
            }
            .into());
        }
    }
    Ok(Some(WalkSpec {
        params,
        loc: Some(el.loc.clone()),
        route,
        speeds,
        speed_locs,
        turns,
        turn_locs,
    }))
}

/// The `<turn t angle>` children of a `<walk>`: times in increasing order (s), angles in
/// degrees (positive turns to the figure's left), converted to radians.
fn parse_turn_keys(el: &Element) -> Result<(Vec<gait::TurnKey>, Vec<Loc>), SceneError> {
    let mut keys: Vec<gait::TurnKey> = Vec::new();
    let mut locs = Vec::new();
    for key in el.children_named("turn") {
        key.check_attrs(&["t", "angle"])?;
        key.check_children(&[])?;
        let t_loc = key.required("t")?.loc.clone();
        let t = key
            .f64_in("t", 0.0, MAX_DURATION, "s")?
            .ok_or_else(|| key.error("<turn> needs `t`"))?;
        let a_loc = key.required("angle")?.loc.clone();
        let angle = key
            .f64_in("angle", -gait::MAX_TURN_DEG, gait::MAX_TURN_DEG, "degrees")?
            .ok_or_else(|| key.error("<turn> needs `angle`"))?;
        if angle.abs() < gait::MIN_TURN_DEG {
            return Err(XmlError {
                loc: a_loc,
                message: format!(
                    "<turn> angle = {angle}° is too small to step for; valid: {}° to {}° either way (positive turns left)",
                    gait::MIN_TURN_DEG,
                    gait::MAX_TURN_DEG
                ),
            }
            .into());
        }
        if let Some(prev) = keys.last() {
            if t <= prev.t {
                return Err(XmlError {
                    loc: t_loc,
                    message: format!(
                        "<turn> t = {t} s is not after the previous turn's t = {} s; valid: turns in increasing time",
                        prev.t
                    ),
                }
                .into());
            }
        }
        keys.push(gait::TurnKey {
            t,
            angle: angle.to_radians(),
        });
        locs.push(key.loc.clone());
    }
    Ok((keys, locs))
}

/// A `<route tension="…"><point x="…" z="…"/>…</route>` for a walk with steps of
/// `step_length` m; errors name the point (or the route) they are about.
fn parse_route(el: &Element, step_length: f64) -> Result<Route, XmlError> {
    el.check_attrs(&["tension"])?;
    el.check_children(&["point"])?;
    let tension = el.f64_in("tension", -1e300, 1e300, "")?.unwrap_or(0.0);
    let mut points = Vec::new();
    let mut locs = Vec::new();
    for p in el.children_named("point") {
        p.check_attrs(&["x", "z"])?;
        p.check_children(&[])?;
        let coord = |name: &str| -> Result<f64, XmlError> {
            p.required(name)?;
            Ok(p.f64_in(name, -MAX_COORD, MAX_COORD, "m")?.unwrap_or(0.0))
        };
        points.push(glam::DVec2::new(coord("x")?, coord("z")?));
        locs.push(p.loc.clone());
    }
    Route::new(&points, tension, step_length).map_err(|e| {
        let loc = match &e {
            RouteError::Coincident { index, .. } | RouteError::TooTight { index, .. } => {
                locs.get(*index).cloned().unwrap_or(el.loc.clone())
            }
            RouteError::Tension { .. } => {
                el.attr("tension").map_or(el.loc.clone(), |a| a.loc.clone())
            }
            _ => el.loc.clone(),
        };
        let message = match &e {
            RouteError::Tension { .. } => format!(
                "<route>: `tension` = {} is out of range; valid: {} to {}",
                el.attr("tension").map_or("", |a| a.value.trim()),
                gait::route::TENSION_RANGE.0,
                gait::route::TENSION_RANGE.1
            ),
            RouteError::Coincident { .. } | RouteError::TooTight { .. } => format!("<point>: {e}"),
            _ => format!("<route>: {e}"),
        };
        XmlError { loc, message }
    })
}

/// The `<speed t="…" velocity="…"/>` children of a `<walk>`: times in increasing order,
/// after a standing start's `start-at` and before `stop-at`, each velocity within the
/// walk's range and resolved by the laws (the timing against the start and stop steps is
/// checked when the walk is planned, which names the element too).
fn parse_speed_keys(
    el: &Element,
    attrs: &WalkAttributes,
    params: &GaitParams,
    height: f64,
) -> Result<(Vec<gait::SpeedKey>, Vec<Loc>), SceneError> {
    let mut keys: Vec<gait::SpeedKey> = Vec::new();
    let mut locs = Vec::new();
    for key in el.children_named("speed") {
        key.check_attrs(&["t", "velocity"])?;
        key.check_children(&[])?;
        let t = key.required("t")?;
        let t_loc = t.loc.clone();
        let t = key
            .f64_in("t", 0.0, MAX_DURATION, "s")?
            .ok_or_else(|| key.error("<speed> needs `t`"))?;
        key.required("velocity")?;
        let velocity = key
            .f64_in("velocity", MIN_WALK.velocity, 5.0, "m/s")?
            .ok_or_else(|| key.error("<speed> needs `velocity`"))?;
        let fail = |message: String| {
            SceneError::from(XmlError {
                loc: t_loc.clone(),
                message,
            })
        };
        if let Some(prev) = keys.last() {
            if t <= prev.t {
                return Err(fail(format!(
                    "<speed> t = {t} s is not after the previous key's t = {} s; valid: speed keys in increasing time, t > {} s",
                    prev.t, prev.t
                )));
            }
        }
        if let Some(s) = params.start_at {
            if t <= s {
                return Err(fail(format!(
                    "<speed> t = {t} s is during the standing start (start-at = {s} s); valid: t > {s} s, after the starting steps"
                )));
            }
        }
        if let Some(s) = params.stop_at {
            if t >= s {
                return Err(fail(format!(
                    "<speed> t = {t} s is at or after stop-at = {s} s; valid: t < {s} s, before the stop"
                )));
            }
        }
        let key_attrs = WalkAttributes {
            velocity: Some(velocity),
            step_length: None,
            step_frequency: None,
            double_support: None,
            start_at: None,
            stop_at: None,
            ..attrs.clone()
        };
        let key_params =
            gait::GaitParams::resolve(&key_attrs, height).map_err(|source| SceneError::Walk {
                loc: key.loc.clone(),
                source,
            })?;
        keys.push(gait::SpeedKey {
            t,
            velocity,
            params: key_params,
        });
        locs.push(key.loc.clone());
    }
    Ok((keys, locs))
}

/// The scene's figure, with the warnings its file gave.
fn parse_figure(
    el: Option<&Element>,
    base: &Path,
    figure_dirs: &[PathBuf],
    root: &Element,
) -> Result<(Skeleton, Vec<String>), SceneError> {
    let Some(el) = el else {
        return figure::builtin_skeleton(1.75)
            .map(|sk| (sk, Vec::new()))
            .map_err(|source| SceneError::Figure {
                loc: root.loc.clone(),
                source,
            });
    };
    el.check_attrs(&["height", "src"])?;
    el.check_children(&[])?;
    let height = el.f64_in(
        "height",
        figure::HEIGHT_RANGE.0,
        figure::HEIGHT_RANGE.1,
        "m",
    )?;
    let wrap = |source| SceneError::Figure {
        loc: el.loc.clone(),
        source,
    };
    match el.attr("src") {
        None => figure::builtin_skeleton(height.unwrap_or(1.75))
            .map(|sk| (sk, Vec::new()))
            .map_err(wrap),
        Some(src) => {
            let path: PathBuf = base.join(src.value.trim());
            confine(&path, src, base, figure_dirs)?;
            let raw = figure::load_file(&path).map_err(wrap)?;
            let sk = raw
                .build(height, &path.display().to_string())
                .map_err(wrap)?;
            Ok((sk, raw.warnings))
        }
    }
}

/// Checks that the figure file `path` (named by the attribute `src`) lies inside `base` or
/// one of `figure_dirs`, with every symbolic link followed.
fn confine(
    path: &Path,
    src: &xml::Attr,
    base: &Path,
    figure_dirs: &[PathBuf],
) -> Result<(), XmlError> {
    let err = |why: String| XmlError {
        loc: src.loc.clone(),
        message: format!(
            "`src` = `{}` {why}; a scene's figure must be a file inside the scene's directory{}",
            xml::truncate(src.value.trim(), 80),
            if figure_dirs.is_empty() {
                String::new()
            } else {
                " or a directory allowed for figures".to_string()
            }
        ),
    };
    // A missing file is the figure loader's error (it names the path); only an existing
    // file outside is refused here, before anything of it is read.
    let Ok(file) = path.canonicalize() else {
        return Ok(());
    };
    let dir = |d: &Path| {
        let d = if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        };
        d.canonicalize().ok()
    };
    let inside = std::iter::once(base)
        .chain(figure_dirs.iter().map(PathBuf::as_path))
        .filter_map(dir)
        .any(|d| file.starts_with(&d));
    if inside {
        Ok(())
    } else {
        Err(err("resolves outside the scene's directory".to_string()))
    }
}

/// The smallest `<walk>` values accepted (m/s, m, steps/min, s): slower, shorter or rarer
/// steps are standing, not walking.
pub const MIN_WALK: WalkMinimum = WalkMinimum {
    velocity: 0.1,
    step_length: 0.1,
    step_frequency: 20.0,
    double_support: 0.01,
};

/// See [`MIN_WALK`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkMinimum {
    /// Velocity, m/s.
    pub velocity: f64,
    /// Step length, m.
    pub step_length: f64,
    /// Step frequency, steps/min.
    pub step_frequency: f64,
    /// Double-support time, s.
    pub double_support: f64,
}

fn parse_walk(el: &Element) -> Result<WalkAttributes, XmlError> {
    el.check_attrs(&[
        "velocity",
        "step-length",
        "step-frequency",
        "double-support",
        "pelvic-rotation",
        "pelvic-tilt",
        "lateral-displacement",
        "start",
        "start-at",
        "stop-at",
    ])?;
    el.check_children(&["route", "speed", "turn"])?;
    let standing = el.choice("start", &["steady", "standing"])? == Some("standing");
    let start_at = el.f64_in("start-at", 0.0, MAX_DURATION, "s")?;
    if let (Some(_), false) = (start_at, standing) {
        let at = el
            .attr("start-at")
            .map(|a| a.loc.clone())
            .unwrap_or(el.loc.clone());
        return Err(XmlError {
            loc: at,
            message:
                "`start-at` needs start=\"standing\" (a steady walk is under way from frame 0)"
                    .to_string(),
        });
    }
    Ok(WalkAttributes {
        // Lower bounds where a walk stops being one (a subnormal `velocity="1e-320"`
        // rendered; `step-frequency="1e-320"` failed deep in the plan without naming it).
        velocity: el.f64_in("velocity", MIN_WALK.velocity, 5.0, "m/s")?,
        step_length: el.f64_in("step-length", MIN_WALK.step_length, 3.0, "m")?,
        // The 182 steps/min ceiling is checked where the laws are applied, so the message
        // can state it with the other parameters.
        step_frequency: el.f64_in(
            "step-frequency",
            MIN_WALK.step_frequency,
            1000.0,
            "steps/min",
        )?,
        double_support: el.f64_in("double-support", MIN_WALK.double_support, 10.0, "s")?,
        pelvic_rotation: el.f64_in("pelvic-rotation", 0.0, 30.0, "degrees")?,
        pelvic_tilt: el.f64_in("pelvic-tilt", 0.0, 30.0, "degrees")?,
        lateral_displacement: el.f64_in("lateral-displacement", 0.0, 0.3, "m")?,
        start_at: standing.then_some(start_at.unwrap_or(0.0)),
        stop_at: el.f64_in("stop-at", 0.0, MAX_DURATION, "s")?,
    })
}

fn parse_vec3(el: &Element, name: &str) -> Result<Option<DVec3>, XmlError> {
    let Some(a) = el.attr(name) else {
        return Ok(None);
    };
    let v = xml::parse_vec::<3>(a)?;
    if v.iter().any(|c| c.abs() > MAX_COORD) {
        return Err(XmlError {
            loc: a.loc.clone(),
            message: format!(
                "`{name}` = `{}` is out of range; valid: each coordinate -{MAX_COORD} to {MAX_COORD} m",
                xml::truncate(a.value.trim(), 60)
            ),
        });
    }
    Ok(Some(DVec3::from_array(v)))
}

fn parse_camera(el: Option<&Element>, figure_height: f64) -> Result<CameraSpec, XmlError> {
    let mut view = View::Side;
    let (mut follow, mut target, mut position, mut scale, mut fov) = (true, None, None, None, 40.0);
    if let Some(el) = el {
        el.check_attrs(&["view", "follow", "target", "position", "scale", "fov"])?;
        el.check_children(&[])?;
        if let Some(v) = el.choice("view", &["side", "front", "top", "three-quarter"])? {
            view = match v {
                "side" => View::Side,
                "front" => View::Front,
                "top" => View::Top,
                _ => View::ThreeQuarter,
            };
        }
        follow = el.bool("follow")?.unwrap_or(true);
        target = parse_vec3(el, "target")?;
        position = parse_vec3(el, "position")?;
        scale = el.positive("scale", 100_000.0, "pixels per metre")?;
        fov = el.f64_in("fov", 1.0, 170.0, "degrees")?.unwrap_or(40.0);
    }
    Ok(CameraSpec {
        view,
        follow,
        target: target.unwrap_or(DVec3::new(0.0, 0.48 * figure_height, 0.0)),
        eye: match position {
            Some(p) => Eye::At(p),
            None => Eye::FromTarget(DVec3::new(-2.6, 0.9, 3.2) * figure_height / 1.75),
        },
        framing: match scale {
            Some(s) => Framing::Scale(s),
            None => Framing::FitFigure(figure_height),
        },
        fov,
    })
}

fn parse_image(el: Option<&Element>) -> Result<ImageSpec, XmlError> {
    let mut img = ImageSpec {
        width: 640,
        height: 480,
        background: Rgba::rgb(0xf4, 0xf1, 0xea),
    };
    let Some(el) = el else {
        return Ok(img);
    };
    el.check_attrs(&["width", "height", "background"])?;
    el.check_children(&[])?;
    let side = |name: &str| -> Result<Option<u32>, XmlError> {
        match el.f64_in(name, 1.0, MAX_SIDE as f64, "pixels")? {
            Some(v) if v.fract() != 0.0 => {
                Err(el.error(format!("`{name}` = {v} must be a whole number of pixels")))
            }
            Some(v) => Ok(Some(v as u32)),
            None => Ok(None),
        }
    };
    img.width = side("width")?.unwrap_or(img.width);
    img.height = side("height")?.unwrap_or(img.height);
    if u64::from(img.width) * u64::from(img.height) > MAX_PIXELS {
        return Err(el.error(format!(
            "{}×{} pixels exceeds the limit of {MAX_PIXELS} pixels per frame",
            img.width, img.height
        )));
    }
    if let Some(a) = el.attr("background") {
        let c = Rgba::parse(&a.value).ok_or_else(|| XmlError {
            loc: a.loc.clone(),
            message: format!(
                "`background` = `{}` is not a colour; valid: #rrggbb, #rrggbbaa (alpha 00 \
                 transparent to ff opaque) or #rgb",
                xml::truncate(&a.value, 40)
            ),
        })?;
        img.background = c;
    }
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(s: &str) -> Result<Scene, SceneError> {
        parse(s.as_bytes(), Path::new("s.xml"), Path::new("."))
    }

    #[test]
    fn builtin_scene_is_valid() {
        let s = builtin();
        assert_eq!(s.frame_count, 300);
        assert_eq!((s.image.width, s.image.height), (640, 480));
        assert_eq!(s.walk.as_ref().map(|w| w.params.velocity), Some(1.3));
    }

    #[test]
    fn misspelled_attribute_is_an_error_naming_it() {
        let e = parse_str("<scene>\n  <walk velocty=\"1.3\"/>\n</scene>")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.xml:2:9:"), "{e}");
        assert!(
            e.contains("velocty") && e.contains("did you mean `velocity`"),
            "{e}"
        );
    }

    #[test]
    fn values_out_of_range_name_the_range() {
        let e = parse_str("<scene fps=\"0\"/>").unwrap_err().to_string();
        assert!(e.contains("valid: 1 to 1000"), "{e}");
        let e = parse_str("<scene duration=\"1e9\"/>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("out of range"), "{e}");
        let e = parse_str("<scene><image width=\"1000000\"/></scene>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("8192"), "{e}");
        let e = parse_str("<scene><walk velocity=\"-1\"/></scene>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("valid: 0.1 to 5 m/s"), "{e}");
        // Subnormal values are no walk either, and the message names the parameter.
        for (attr, range) in [
            ("velocity", "0.1 to 5 m/s"),
            ("step-frequency", "20 to 1000 steps/min"),
            ("step-length", "0.1 to 3 m"),
            ("double-support", "0.01 to 10 s"),
        ] {
            let e = parse_str(&format!("<scene><walk {attr}=\"1e-320\"/></scene>"))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&format!("`{attr}` = 1e-320")) && e.contains(range),
                "{e}"
            );
        }
        let e = parse_str("<scene><image background=\"red\"/></scene>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("#rrggbb"), "{e}");
    }

    #[test]
    fn a_background_keeps_its_alpha() {
        let s = parse_str("<scene><image background=\"#ffffff00\"/></scene>").expect("scene");
        assert_eq!(
            s.image.background,
            Rgba {
                r: 255,
                g: 255,
                b: 255,
                a: 0
            }
        );
        let s = parse_str("<scene><image background=\"#10203080\"/></scene>").expect("scene");
        assert_eq!(s.image.background.a, 0x80);
        let s = parse_str("<scene><image background=\"#102030\"/></scene>").expect("scene");
        assert_eq!(s.image.background.a, 255);
    }

    #[test]
    fn missing_figure_file_names_the_path() {
        let e = parse_str("<scene><figure src=\"nope/missing.xml\"/></scene>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope/missing.xml"), "{e}");
    }
}
