//! The device link a `--device` names, as the pipeline's connector.

use anyhow::{Result, bail};
use exoglove_device::{DeviceSpec, Link, LinkError, SerialLink, UdpLink};
use std::path::PathBuf;
use std::time::Duration;

/// Opens the link a `--device` names (not `sim`).
pub fn connector_for(spec: &DeviceSpec) -> Result<exoglove_live::Connector> {
    let timeout = Duration::from_millis(20);
    Ok(match spec.clone() {
        DeviceSpec::Serial(path) => Box::new(move || -> Result<Box<dyn Link>, LinkError> {
            Ok(Box::new(SerialLink::open(&path, timeout)?))
        }),
        DeviceSpec::Udp(addr) => Box::new(move || -> Result<Box<dyn Link>, LinkError> {
            Ok(Box::new(UdpLink::connect(&addr, timeout)?))
        }),
        DeviceSpec::Sim => bail!("internal: the simulator has no external connector"),
    })
}

/// The serial path of an in-process simulator, as a connector.
pub fn sim_connector(path: PathBuf) -> exoglove_live::Connector {
    Box::new(move || -> Result<Box<dyn Link>, LinkError> {
        Ok(Box::new(SerialLink::open(
            &path,
            Duration::from_millis(20),
        )?))
    })
}
