//! ROS messages without ROS: the wire formats (ROS 2 CDR, ROS 1), the messages Sunlit exchanges, and their
//! conversion to typed images and camera models. Used by the bag readers and writers (`crate::bag`) and by
//! `sunlit node`.

mod convert;
mod msgs;
mod rig;
mod wire;

pub use convert::*;
pub use msgs::*;
pub use rig::*;
pub use wire::Wire;
