//! # ctool-trainer (skeleton)
//!
//! This crate will hold the autoregressive, action-masked PPO trainer written
//! with candle (see the trainer issue). **Nothing is implemented yet**: it
//! exports no API.

#![warn(missing_docs)]
#![forbid(unsafe_code)]
