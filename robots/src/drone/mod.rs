//! The drones (pidrone, ardrone): their flight words (`words.rs`); the flight model lives in
//! `sim/drone.rs` and their defaults in the configs.

pub mod words;

pub use words::DronePack;
