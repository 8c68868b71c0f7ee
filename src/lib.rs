//! strider: realistic human walking from a few locomotion parameters, rendered headless.
pub mod encode;
pub mod hanim;
pub mod render;
