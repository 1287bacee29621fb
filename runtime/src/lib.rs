//! # ctool-runtime (skeleton)
//!
//! This crate will hold the simulator that executes a compiled ctool program:
//! the mask VM, the time model, rewards, observations, baseline schedulers and
//! event logs (see the runtime issue). **Nothing is implemented yet**: it
//! exports no API, so nothing can mistake it for a working simulator.

#![warn(missing_docs)]
#![forbid(unsafe_code)]
