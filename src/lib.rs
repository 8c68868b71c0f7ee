//! strider: realistic human walking from a few locomotion parameters, rendered headless
//! to video frames.
//!
//! Pipeline, one module per stage, data flowing one way:
//! scene XML ([`scene`]) → skeleton ([`figure`], [`skeleton`]) → motion ([`motion`]) →
//! camera projection ([`camera`]) → raster ([`render`]) → encode ([`encode`]).
pub mod analyze;
pub mod camera;
pub mod cli;
pub mod curves;
pub mod encode;
pub mod export;
pub mod figure;
pub mod frame;
pub mod gait;
pub mod hanim;
pub mod ik;
pub mod motion;
pub mod pipeline;
pub mod plot;
pub mod render;
pub mod scene;
pub mod skeleton;
pub mod xml;
