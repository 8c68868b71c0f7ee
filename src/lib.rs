//! strider: realistic human walking from a few locomotion parameters, rendered headless
//! to video frames.
//!
//! Pipeline, one module per stage, data flowing one way:
//! scene XML ([`scene`]) → skeleton ([`figure`], [`skeleton`]) → motion ([`motion`]) →
//! camera projection (`camera`) → raster (`render`, tiny-skia and the crate's own
//! band rasteriser; both crate-private) → encode ([`encode`]); the
//! per-frame job that runs them for one frame index is [`frame`], the scheduling of a
//! whole render [`pipeline`].
//!
//! # Start here
//!
//! The handful a program needs, re-exported at the crate root:
//!
//! * [`load_scene`] / [`builtin_scene`]: a fully resolved [`Scene`] (figure, walk, camera,
//!   look; defaults resolved at load);
//! * [`FrameSource`]: the motion built once per scene; [`FrameSource::sample`] fills a
//!   [`FrameState`] (the pose of frame `i`, world space), [`FrameSource::render_into`]
//!   paints frame `i` into a caller-owned buffer;
//! * [`run`] with a [`Job`]: a whole clip through an encoder ([`OutputFormat`]: PNG
//!   sequence, APNG, GIF, MP4, contact sheet), cancellable ([`Cancel`]);
//! * [`analyze()`]: cadence, step length, foot slide, joint curves of the walk;
//! * [`check::check_clip`] / [`check::compare_images`]: frames compared with reference
//!   images (golden tests of your own scenes).
//!
//! ```no_run
//! let scene = strider::builtin_scene();
//! let source = strider::FrameSource::new(&scene)?;
//! let mut scratch = source.scratch()?;
//! let frame = source.render(100, &mut scratch)?; // RGBA8, premultiplied, opaque
//! let mut png = Vec::new();
//! strider::encode_png(&strider::encode::Frame::from_pixmap(frame), &mut png)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The command line is the `strider` binary, built with the `cli` feature (on by
//! default); a library user turns it off with `default-features = false` and pulls in
//! no command-line dependencies.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
pub mod analyze;
pub(crate) mod camera;
pub mod check;
pub mod curves;
pub mod encode;
pub mod export;
pub mod figure;
pub mod frame;
pub mod gait;
pub mod hanim;
pub mod ik;
pub mod json;
pub mod motion;
pub mod pipeline;
pub mod plot;
pub(crate) mod render;
pub mod report;
pub mod scene;
pub mod skeleton;
pub mod terrain;
pub mod xml;

pub use analyze::{analyze, GaitReport};
pub use encode::{encode_png, OutputFormat};
pub use frame::{FrameError, FrameSource, FrameTimes, Scratch};
pub use motion::FrameState;
pub use pipeline::{run, Cancel, Job, PipelineError, Stats};
pub use scene::{builtin as builtin_scene, load as load_scene, Scene, SceneError};
