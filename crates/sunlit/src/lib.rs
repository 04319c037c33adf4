//! Sunlit: the pipeline wiring behind the `sunlit` command.
pub mod demo;
pub mod draw;
pub mod pipeline;
