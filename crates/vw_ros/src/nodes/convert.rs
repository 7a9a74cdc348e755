//! Between the ROS messages and the bridge's plain types.

use rosrust::Time;

use super::msgs::{geometry_msgs, grid_map_msgs, nav_msgs, std_msgs};
use crate::drive::Stamped;
use crate::error::{Result, RosError};
use crate::gridmap::{GridCells, GridMapLayer};
use crate::observe::{VehicleState, euler};

/// Seconds of a ROS time.
pub fn seconds(t: Time) -> f64 {
    t.seconds()
}

/// The ROS time of `s` seconds.
pub fn time(s: f64) -> Time {
    Time::from_nanos((s * 1e9).round() as i64)
}

/// Layer `layer` of a GridMap, with its stamp and frame.
pub fn grid_layer(
    msg: &grid_map_msgs::GridMap,
    layer: &str,
) -> Result<(Stamped<GridMapLayer>, String)> {
    let k = msg.layers.iter().position(|l| l == layer).ok_or_else(|| {
        RosError::BadGridMap(format!("no layer `{layer}` (the map has {:?})", msg.layers))
    })?;
    let data = msg.data.get(k).ok_or_else(|| {
        RosError::BadGridMap(format!(
            "{} layer names but {} data arrays",
            msg.layers.len(),
            msg.data.len()
        ))
    })?;
    let info = &msg.info;
    let p = &info.pose;
    let value = GridMapLayer {
        resolution: info.resolution,
        length_x: info.length_x,
        length_y: info.length_y,
        centre: [p.position.x, p.position.y],
        orientation: [
            p.orientation.x,
            p.orientation.y,
            p.orientation.z,
            p.orientation.w,
        ],
        dims: data
            .layout
            .dim
            .iter()
            .map(|d| (d.label.clone(), d.size, d.stride))
            .collect(),
        data_offset: data.layout.data_offset,
        data: data.data.clone(),
        outer_start_index: msg.outer_start_index,
        inner_start_index: msg.inner_start_index,
    };
    Ok((
        Stamped {
            stamp: seconds(info.header.stamp),
            value,
        },
        info.header.frame_id.clone(),
    ))
}

/// A GridMap message of one layer `layer`.
pub fn grid_message(
    layer: &GridMapLayer,
    name: &str,
    stamp: f64,
    frame: &str,
) -> grid_map_msgs::GridMap {
    let mut msg = grid_map_msgs::GridMap::default();
    msg.info.header.stamp = time(stamp);
    msg.info.header.frame_id = frame.into();
    msg.info.resolution = layer.resolution;
    msg.info.length_x = layer.length_x;
    msg.info.length_y = layer.length_y;
    msg.info.pose.position.x = layer.centre[0];
    msg.info.pose.position.y = layer.centre[1];
    msg.info.pose.orientation.w = 1.0;
    msg.layers = vec![name.into()];
    let mut data = std_msgs::Float32MultiArray::default();
    data.layout.dim = layer
        .dims
        .iter()
        .map(|(label, size, stride)| std_msgs::MultiArrayDimension {
            label: label.clone(),
            size: *size,
            stride: *stride,
        })
        .collect();
    data.layout.data_offset = layer.data_offset;
    data.data = layer.data.clone();
    msg.data = vec![data];
    msg.outer_start_index = layer.outer_start_index;
    msg.inner_start_index = layer.inner_start_index;
    msg
}

/// The decoded cells of a GridMap's layer (tests and tools).
pub fn grid_cells(msg: &grid_map_msgs::GridMap, layer: &str) -> Result<GridCells> {
    grid_layer(msg, layer)?.0.value.decode()
}

/// The vehicle of an odometry message (pose in `header.frame_id`, speed from the twist
/// in `child_frame_id`), with its stamp and frame.
pub fn vehicle(msg: &nav_msgs::Odometry) -> Result<(Stamped<VehicleState>, String)> {
    let p = &msg.pose.pose;
    let q = [
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
        p.orientation.w,
    ];
    let values = [p.position.x, p.position.y, msg.twist.twist.linear.x];
    if !values.iter().chain(&q).all(|v| v.is_finite()) {
        return Err(RosError::Unusable(format!(
            "non-finite odometry: position ({}, {}), speed {}, orientation {q:?}",
            values[0], values[1], values[2]
        )));
    }
    let [roll, pitch, yaw] = euler(q);
    Ok((
        Stamped {
            stamp: seconds(msg.header.stamp),
            value: VehicleState {
                position: [p.position.x, p.position.y],
                yaw,
                tilt: [roll, pitch],
                speed: msg.twist.twist.linear.x as f32,
            },
        },
        msg.header.frame_id.clone(),
    ))
}

/// The goal of a PoseStamped, with its frame.
pub fn goal(msg: &geometry_msgs::PoseStamped) -> Result<([f64; 2], String)> {
    let p = &msg.pose.position;
    if !(p.x.is_finite() && p.y.is_finite()) {
        return Err(RosError::Unusable(format!(
            "non-finite goal ({}, {})",
            p.x, p.y
        )));
    }
    Ok(([p.x, p.y], msg.header.frame_id.clone()))
}

/// A Twist in the V4W's convention.
pub fn twist(cmd: [f64; 2]) -> geometry_msgs::Twist {
    let mut t = geometry_msgs::Twist::default();
    t.linear.x = cmd[0];
    t.angular.z = cmd[1];
    t
}
