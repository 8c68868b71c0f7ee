//! The per-frame job: frame index → time → motion sample → camera → raster.
//!
//! A [`FrameSource`] holds what is built once per scene (the motion, the per-clip overlay
//! data); [`FrameSource::render_into`] runs one frame from its index alone: the time is
//! `index / fps`, [`Animator::sample`] fills the frame's state once (pelvis, feet, leg
//! solutions, pose, world pose, camera follow point), and that state is handed explicitly
//! to the camera and the renderer. Nothing is left in scratch for a later call to find:
//! a [`Scratch`] is only reused for its allocations.

mod clip;

use std::ops::Range;
use std::time::{Duration, Instant};

use tiny_skia::Pixmap;

use crate::camera::Camera;
use crate::motion::{Animator, FrameState, MotionError};
use crate::render::{ClipData, FrameInput, Renderer};
use crate::scene::Scene;

/// Errors setting up or running the frames of a scene.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The motion could not be built.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// A pixmap of the requested size could not be made.
    #[error("cannot allocate a {0}×{1} frame")]
    Alloc(u32, u32),
}

/// Everything needed to evaluate frames of one scene.
pub struct FrameSource<'a> {
    scene: &'a Scene,
    animator: Animator,
    clip: ClipData,
    /// The motion's warnings, then the frame's (see [`FrameSource::warnings`]).
    warnings: Vec<String>,
}

/// Per-worker scratch: reused across frames so a frame allocates nothing new. Holds no
/// state that outlives a call.
pub struct Scratch {
    state: FrameState,
    renderer: Renderer,
    /// The pixmap [`FrameSource::render`] paints into (made on first use).
    pixmap: Option<Pixmap>,
}

/// CPU time one frame took, by stage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTimes {
    /// Sampling the motion (the pose stage).
    pub pose: Duration,
    /// Recording and rasterising (for [`FrameSource::render_bands`], including the time
    /// its consumer took).
    pub raster: Duration,
}

impl<'a> FrameSource<'a> {
    /// Builds the motion for `scene`, with overlay data for all its frames.
    pub fn new(scene: &'a Scene) -> Result<FrameSource<'a>, FrameError> {
        FrameSource::for_range(scene, 0..scene.frame_count)
    }

    /// Builds the motion for `scene`, with overlay data for frames `range` only.
    pub fn for_range(scene: &'a Scene, range: Range<usize>) -> Result<FrameSource<'a>, FrameError> {
        let animator = Animator::new(scene)?;
        let clip = clip::clip_data(scene, &animator, &range);
        let mut warnings = animator.warnings().to_vec();
        warnings.extend(crate::render::scene_warnings(scene));
        Ok(FrameSource {
            scene,
            animator,
            clip,
            warnings,
        })
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        self.scene
    }

    /// The motion.
    pub fn animator(&self) -> &Animator {
        &self.animator
    }

    /// Warnings about the scene, decided before any frame is drawn: unreachable `<path>`
    /// and `<goal>` targets (`file:line:col: warning: …` with the miss in metres), and
    /// settings the frames draw reduced (a ground grid too dense to see). The render goes
    /// on.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The per-clip render data.
    pub fn clip(&self) -> &ClipData {
        &self.clip
    }

    /// Fresh scratch buffers for one worker (the pixmap is made on first use).
    pub fn scratch(&self) -> Result<Scratch, FrameError> {
        Ok(self.fresh_scratch())
    }

    pub(crate) fn fresh_scratch(&self) -> Scratch {
        Scratch {
            state: FrameState::new(&self.scene.skeleton),
            renderer: Renderer::new(),
            pixmap: None,
        }
    }

    /// A pixmap of the scene's image size.
    pub fn new_pixmap(&self) -> Result<Pixmap, FrameError> {
        let img = &self.scene.image;
        Pixmap::new(img.width, img.height).ok_or(FrameError::Alloc(img.width, img.height))
    }

    /// The motion of frame `index` (time `index / fps`): fills `state` once.
    pub fn sample(&self, index: usize, state: &mut FrameState) {
        let t = index as f64 / self.scene.fps;
        self.animator.sample(&self.scene.skeleton, t, state);
    }

    /// Calls `draw` with the renderer and the frame input of frame `index`, whose motion is
    /// `state` (sampled at `index / fps`).
    fn with_input<R>(
        &self,
        index: usize,
        state: &FrameState,
        renderer: &mut Renderer,
        draw: impl FnOnce(&mut Renderer, &FrameInput<'_>) -> R,
    ) -> R {
        let camera = Camera::new(&self.scene.camera, &self.scene.image, Some(state.follow));
        let input = FrameInput {
            index,
            t: state.t,
            image: &self.scene.image,
            look: &self.scene.look,
            overlay: &self.scene.overlay,
            camera: &camera,
            skeleton: &self.scene.skeleton,
            world: &state.world,
            clip: &self.clip,
        };
        draw(renderer, &input)
    }

    /// Renders frame `index` into `pixmap` (of the image's size): samples its motion, then
    /// rasterises it from that sample.
    pub fn render_into(
        &self,
        index: usize,
        scratch: &mut Scratch,
        pixmap: &mut Pixmap,
    ) -> FrameTimes {
        let start = Instant::now();
        self.sample(index, &mut scratch.state);
        let sampled = Instant::now();
        self.with_input(index, &scratch.state, &mut scratch.renderer, |r, input| {
            r.draw(pixmap, input)
        });
        FrameTimes {
            pose: sampled - start,
            raster: sampled.elapsed(),
        }
    }

    /// Renders frame `index` band by band, calling `emit(y0, rows)` with each band from the
    /// top (see [`Renderer::draw_bands`]); the bands together are the bytes
    /// [`render_into`](Self::render_into) gives. Stops at `emit`'s first error.
    pub fn render_bands<E>(
        &self,
        index: usize,
        scratch: &mut Scratch,
        emit: impl FnMut(u32, &[u8]) -> Result<(), E>,
    ) -> Result<FrameTimes, E> {
        let start = Instant::now();
        self.sample(index, &mut scratch.state);
        let sampled = Instant::now();
        self.with_input(index, &scratch.state, &mut scratch.renderer, |r, input| {
            r.draw_bands(input, emit)
        })?;
        Ok(FrameTimes {
            pose: sampled - start,
            raster: sampled.elapsed(),
        })
    }

    /// Renders frame `index` completely; the pixels are in the returned pixmap (kept in
    /// `scratch` for its allocation).
    pub fn render<'s>(
        &self,
        index: usize,
        scratch: &'s mut Scratch,
    ) -> Result<&'s Pixmap, FrameError> {
        let mut pixmap = match scratch.pixmap.take() {
            Some(p) => p,
            None => self.new_pixmap()?,
        };
        self.render_into(index, scratch, &mut pixmap);
        Ok(scratch.pixmap.insert(pixmap))
    }
}
