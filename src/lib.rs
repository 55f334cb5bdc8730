//! wlr-studio: a tuning studio for the whole-body controller of a two wheel-legged robot,
//! after Xin et al., "Speed and Acceleration Control for a Two Wheel-Leg Robot Based on
//! Distributed Dynamic Model and Whole-Body Control", IEEE Access 7 (2019).
//!
//! See ARCHITECTURE.md for what each module owns and may not import.

pub mod ab;
pub mod app;
pub mod bench;
pub mod control;
pub mod events;
pub mod fault;
pub mod hardware;
pub mod headless;
pub mod init;
pub mod live;
pub mod metrics;
pub mod model;
pub mod output;
pub mod panels;
pub mod plot;
pub mod presets;
pub mod priority;
pub mod recording;
pub mod registry;
pub mod render;
pub mod report;
pub mod scenario;
pub mod scene;
pub mod sensors;
pub mod session;
pub mod signals;
pub mod sim;
pub mod soak;
pub mod telemetry;
pub mod ui;
pub mod workbench;
pub mod world;
