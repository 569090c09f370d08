//! ROS 2 adapters: interface types, command line, QoS and the node logic.
//!
//! The core (`crate::core`) knows nothing of ROS; everything here translates
//! between it and the ROS 2 graph through ros2-client (pure Rust DDS, no ROS
//! installation needed).

pub mod args;
pub mod background;
pub mod clock;
pub mod feasibility;
pub mod gripper_sim;
pub mod msgs;
pub mod names;
pub mod param_server;
pub mod param_store;
pub mod params_file;
pub mod qos;
pub mod readers;
pub mod resend;
pub mod runtime;
pub mod service_util;
pub mod std_msgs;
