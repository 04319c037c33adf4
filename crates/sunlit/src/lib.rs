//! Sunlit: the pipeline wiring behind the `sunlit` command.
