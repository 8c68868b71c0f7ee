//! strider: realistic human walking from a few locomotion parameters, rendered headless.
pub mod curves;
pub mod hanim;
