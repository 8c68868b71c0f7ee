//! strider: realistic human walking from a few locomotion parameters, rendered headless.
pub mod cli;
pub mod hanim;
pub mod ik;
