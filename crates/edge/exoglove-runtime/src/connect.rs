//! The device link a plan names, as the pipeline's connector.

use crate::error::{Result, RuntimeError};
use exoglove_device::{DeviceSpec, Link, LinkError, SerialLink, UdpLink};
use exoglove_live::Connector;
use std::path::PathBuf;
use std::time::Duration;

/// How long a read on a link waits.
const READ_TIMEOUT: Duration = Duration::from_millis(20);

/// Opens the link `spec` names (not `sim`, which has no external link).
pub fn connector_for(spec: &DeviceSpec) -> Result<Connector> {
    Ok(match spec.clone() {
        DeviceSpec::Serial(path) => Box::new(move || -> Result<Box<dyn Link>, LinkError> {
            Ok(Box::new(SerialLink::open(&path, READ_TIMEOUT)?))
        }),
        DeviceSpec::Udp(addr) => Box::new(move || -> Result<Box<dyn Link>, LinkError> {
            Ok(Box::new(UdpLink::connect(&addr, READ_TIMEOUT)?))
        }),
        DeviceSpec::Sim => {
            return Err(RuntimeError::plan(
                "the in-process simulator has no external link: start it (simulator::start) and connect to its address",
            ));
        }
    })
}

/// The serial path of an in-process simulator, as a connector.
pub fn sim_connector(path: PathBuf) -> Connector {
    Box::new(move || -> Result<Box<dyn Link>, LinkError> {
        Ok(Box::new(SerialLink::open(&path, READ_TIMEOUT)?))
    })
}
