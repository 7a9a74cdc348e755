//! The ROS 1 nodes (feature `ros`): the drive node and the simulator node, on rosrust.

pub mod convert;
pub mod drive_node;
pub mod msgs;
pub mod sim_node;

use crate::error::RosError;

/// Lockstep (`--lockstep` on both nodes): the simulator's tick at each decision instant,
/// a `std_msgs/Header` whose stamp is the instant and whose `seq` counts the maps
/// published so far (the drive node decides once it holds that odometry and that map).
pub const LOCKSTEP_TICK: &str = "vw_lockstep/tick";
/// Lockstep: the drive node's answer to a tick, the command it published on `cmd_vel`
/// stamped with the tick's instant (`geometry_msgs/TwistStamped`).
pub const LOCKSTEP_ANSWER: &str = "vw_lockstep/cmd";

/// A rosrust error as a [`RosError`], with what was being done.
pub(crate) fn ros_err(what: &str, e: impl std::fmt::Display) -> RosError {
    RosError::Ros(format!("{what}: {e}"))
}

/// Connects this process to the ROS master as node `name` (`ROS_MASTER_URI`,
/// `ROS_HOSTNAME` / `ROS_IP` from the environment); Ctrl-C shuts it down.
pub fn init(name: &str) -> crate::Result<()> {
    rosrust::try_init_with_options(name, true).map_err(|e| {
        ros_err(
            &format!(
                "connecting to the ROS master at {} as `{name}` (is roscore running?)",
                std::env::var("ROS_MASTER_URI").unwrap_or_else(|_| "http://localhost:11311".into())
            ),
            e,
        )
    })
}
