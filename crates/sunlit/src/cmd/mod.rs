pub mod demo;
pub mod detect;
pub mod eval;
pub mod register;
pub mod run;
