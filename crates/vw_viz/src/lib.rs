//! Figures for people: PNG plots of terrain (shaded relief with a colour bar) and what
//! happens on it, line charts of training logs, and grids of crops beside their
//! reconstructions. Fonts are compiled in (DejaVu Sans), so rendering needs no system
//! font libraries and looks the same on every machine.

mod colormap;
mod curves;
mod error;
mod font;
pub mod palette;
mod png;
mod relief;
mod replay_gif;
mod tiles;

pub use colormap::Colormap;
pub use curves::{ChartOptions, Curve, Panel, YAxis, render_chart, save_chart_png};
pub use error::VizError;
pub use relief::{Overlay, ReliefFigure};
pub use replay_gif::{ReplayOptions, ReplayTrack, replay_frames, save_replay_gif};
pub use tiles::{TileOptions, TilePair, render_tile_pairs, save_tile_pairs_png};
