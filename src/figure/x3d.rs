//! X3D H-Anim humanoid import.

use super::{FigureError, RawFigure};
use crate::xml::Element;

/// Parses an `<X3D>` document (or a bare `<HAnimHumanoid>`) into a raw figure.
pub fn parse_x3d(root: &Element) -> Result<RawFigure, FigureError> {
    Err(root
        .error("X3D humanoid import is not available in this build yet")
        .into())
}
