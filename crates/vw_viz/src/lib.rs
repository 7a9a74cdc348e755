//! Figures for people: PNG plots of terrain (shaded relief with a colour bar) and what
//! happens on it. Fonts are compiled in (DejaVu Sans), so rendering needs no system
//! font libraries and looks the same on every machine.

mod colormap;
mod error;
mod font;
mod relief;
mod replay_gif;

pub use colormap::Colormap;
pub use error::VizError;
pub use relief::{Overlay, ReliefFigure};
pub use replay_gif::{ReplayOptions, ReplayTrack, replay_frames, save_replay_gif};
