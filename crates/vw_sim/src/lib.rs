//! Vertiwheel's vehicle simulator: the V4W rock crawler on heightmap terrain, on rapier3d.
//!
//! - [`VehicleModel`]: the vehicle as data (TOML, validated; the V4W is bundled).
//! - [`TerrainColliderConfig`]: the terrain as a rapier triangle mesh (or heightfield),
//!   resampled to 2 cm for the wheels and 4 cm for the chassis box.
//! - [`Simulator`]: spawn on the terrain (settled, tilted to the slope), step with
//!   [`DriveCommand`]s at the control rate, read [`VehicleState`].
//! - Low-level control (PID speed, rate-limited steering servo) in [`controller`].
//! - Faults (NaN, explosions) are [`SimFault`] values, never panics.
//! - [`CommandScript`]: scripted drives; [`scenario`]: canned physics scenarios used by
//!   the tests, the fidelity check and the benchmarks.
//!
//! Frame: x forward, y left, z up; metres, kilograms, seconds, radians.

mod config;
pub mod controller;
mod error;
mod fault;
pub mod scenario;
mod script;
mod sim;
mod state;
mod surface;
mod surface_dispatcher;
mod terrain_collider;
mod vehicle;
mod vehicle_model;

pub use config::{SimConfig, SimProfile};
pub use controller::{ControllerConfig, SpeedController, SpeedPidConfig, SteeringServo};
pub use error::{Result, SimError};
pub use fault::{FaultConfig, SimFault};
pub use script::{CommandScript, Segment};
pub use sim::Simulator;
pub use state::{BodyPose, DriveCommand, VehicleState};
pub use surface::TerrainSurface;
pub use surface_dispatcher::SurfaceDispatcher;
pub use terrain_collider::{TerrainColliderConfig, TerrainShape};
pub use vehicle_model::{
    AxleModel, ChassisModel, Corner, DriveModel, GeometryModel, STANDARD_GRAVITY, SteeringModel,
    SuspensionModel, V4W_TOML, VehicleModel, WheelModel, WheelShape,
};
