pub mod calibrate;
pub mod demo;
pub mod detect;
pub mod eval;
pub mod evaluate_model;
pub mod register;
pub mod run;
pub mod train;
