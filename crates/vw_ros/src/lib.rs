//! Vertiwheel on the V4W's ROS 1 interfaces.
//!
//! Without ROS (the default build): [`gridmap`] decodes a `grid_map_msgs/GridMap` layer
//! in grid_map's storage order, [`fill`] is the rule for unobserved (NaN) cells,
//! [`observe`] resamples the map into the policy's heading-aligned crop, [`drive`] decides
//! each tick's `cmd_vel` or a stop and its reason, [`command`] is the V4W's `cmd_vel`
//! convention, and [`sim`] drives the simulated V4W from `cmd_vel` and produces what the
//! robot publishes. With the `ros` feature, `nodes` puts them on ROS topics through
//! rosrust (message definitions in `msg/`).

pub mod command;
pub mod drive;
mod error;
pub mod fill;
pub mod gridmap;
pub mod observe;
pub mod sim;

#[cfg(feature = "ros")]
pub mod nodes;

pub use error::{Result, RosError};
