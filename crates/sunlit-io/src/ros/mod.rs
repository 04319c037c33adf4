//! ROS messages without ROS: the wire formats (ROS 2 CDR, ROS 1), the messages Sunlit exchanges, and their
//! conversion to typed images and camera models. Used by the bag readers and writers (`crate::bag`) and by
//! `sunlit node`.

mod convert;
mod msgs;
mod wire;

pub use convert::*;
pub use msgs::*;
pub(crate) use wire::msg_error;
pub use wire::Wire;
