//! One module per subcommand. Each has an `Args` struct (plain values, as
//! parsed) and a `run` that builds the real objects from it.

pub mod calibrate;
pub mod design;
pub mod model;
