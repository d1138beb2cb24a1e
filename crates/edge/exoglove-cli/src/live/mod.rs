//! Pieces shared by the live-glove subcommands (`run`, `demo`, `replay`,
//! `sim`, `stop`, `calibrate --device`), one job a module.

pub mod calibration_table;
pub mod connect;
pub mod control;
pub mod ctrl_c;
pub mod glove;
pub mod http;
pub mod preflight;
pub mod run_file;
pub mod sim;
pub mod terminal_user;

pub use calibration_table::{ExpectedSpec, print_calibration};
pub use connect::{connector_for, sim_connector};
pub use control::LiveControl;
pub use ctrl_c::{ctrl_c_flag, panicked};
pub use glove::load_glove;
pub use sim::{SIM_DEVICE_ID, SimSettings, parse_script, start_sim, start_sim_logged};
pub use terminal_user::TerminalUser;
