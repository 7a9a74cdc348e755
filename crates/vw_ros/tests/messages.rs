//! The message types carry the md5sums of the real definitions (ROS Noetic's std, geometry,
//! nav and rosgraph messages, grid_map 1.6's GridMap), so the node talks to the robot's
//! publishers; a GridMap survives the conversion to the message and back.

#![cfg(feature = "ros")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use rosrust::Message;
use vw_ros::gridmap::{GridCells, GridMapLayer};
use vw_ros::nodes::convert::{grid_layer, grid_message};
use vw_ros::nodes::msgs::{geometry_msgs, grid_map_msgs, nav_msgs, rosgraph_msgs, std_msgs};

#[test]
fn md5sums_are_the_real_ones() {
    let cases = [
        (
            grid_map_msgs::GridMap::md5sum(),
            "95681e052b1f73bf87b7eb984382b401",
        ),
        (
            nav_msgs::Odometry::md5sum(),
            "cd5e73d190d741a2f92e81eda573aca7",
        ),
        (
            geometry_msgs::PoseStamped::md5sum(),
            "d3812c3cbc69362b77dc0b19b345f8f5",
        ),
        (
            geometry_msgs::Twist::md5sum(),
            "9f195f881246fdfa2798d1d3eebca84a",
        ),
        (
            geometry_msgs::TwistStamped::md5sum(),
            "98d34b0043a2093cf9d9345ab6eef12e",
        ),
        (
            std_msgs::Header::md5sum(),
            "2176decaecbce78abc3b96ef049fabed",
        ),
        (
            rosgraph_msgs::Clock::md5sum(),
            "a9c97c1d230cfc112e270351a944ee47",
        ),
        (
            std_msgs::Float32MultiArray::md5sum(),
            "6a40e0ffa6a17a503ac3f8616991b1f6",
        ),
    ];
    for (got, want) in cases {
        assert_eq!(got, want);
    }
    assert_eq!(grid_map_msgs::GridMap::msg_type(), "grid_map_msgs/GridMap");
}

#[test]
fn a_grid_map_message_round_trips_with_its_start_index_and_nans() {
    let mut cells = GridCells {
        rows: 4,
        cols: 5,
        resolution: 0.5,
        centre: [10.0, -3.0],
        values: (0..20).map(|v| v as f32).collect(),
    };
    cells.values[7] = f32::NAN;
    let layer = GridMapLayer::encode(&cells, [3, 2]).unwrap();
    let msg = grid_message(&layer, "elevation", 12.5, "odom");
    assert_eq!((msg.outer_start_index, msg.inner_start_index), (3, 2));
    assert_eq!(msg.data[0].layout.dim[0].label, "column_index");
    let (back, frame) = grid_layer(&msg, "elevation").unwrap();
    assert_eq!(frame, "odom");
    assert!((back.stamp - 12.5).abs() < 1e-9);
    let again = back.value.decode().unwrap();
    assert!(again.values[7].is_nan());
    assert_eq!(again.values[8..], cells.values[8..]);
    let err = grid_layer(&msg, "traversability").unwrap_err();
    assert!(
        err.to_string().contains("no layer `traversability`"),
        "{err}"
    );
}
