//! Errors of the ROS bridge: unusable inputs, bad messages, the simulator, ROS itself.

/// What can go wrong in the node or the simulator bridge.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// A GridMap message that does not follow grid_map's layout.
    #[error("bad GridMap: {0}")]
    BadGridMap(String),
    /// Inputs the policy cannot use (vehicle off the map, nothing observed under it).
    #[error("unusable input: {0}")]
    Unusable(String),
    /// A command or parameter out of range.
    #[error("invalid {field} = {value}: {reason}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// Its value, printed.
        value: String,
        /// What is expected.
        reason: &'static str,
    },
    /// The policy failed to load or act.
    #[error(transparent)]
    Policy(#[from] vw_policy::AgentError),
    /// The simulated environment failed.
    #[error(transparent)]
    Env(#[from] vw_env::EnvError),
    /// The simulator failed.
    #[error(transparent)]
    Sim(#[from] vw_sim::SimError),
    /// The ROS client library failed (connecting to the master, advertising, subscribing).
    #[error("ROS: {0}")]
    Ros(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, RosError>;
