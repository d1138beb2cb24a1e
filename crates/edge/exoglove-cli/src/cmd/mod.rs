//! One module per subcommand. Each has an `Args` struct (plain values, as
//! parsed) and a `run` that builds the real objects from it.

pub mod calibrate;
pub mod calibrate_live;
pub mod common;
pub mod demo;
pub mod design;
pub mod evaluate;
pub mod model;
pub mod profiles;
pub mod replay;
pub mod run;
pub mod sim;
pub mod stop;
