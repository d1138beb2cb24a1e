//! The OpenXR hand skeleton on the wire (`exoglove run --skeleton openxr`):
//! the `skeleton` object of a `sample`, its OSC addresses and its CSV
//! columns. The wire forms are the schema's ([`exoglove_schema::skeleton`]),
//! re-exported here.

pub use exoglove_schema::skeleton::*;
