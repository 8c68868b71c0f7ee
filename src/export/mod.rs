//! Motion export: joint trajectories to other tools' formats.

pub mod csv;
