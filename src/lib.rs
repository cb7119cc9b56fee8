//! clutchsim: design and review of centrifugal clutches in two-speed automatic transmissions.
//!
//! Data flows one way: scene file → [`scene::Scenario`] → [`sim::simulate`] → [`sim::FrameSink`]
//! → channel → logger → Rerun recording. The physics core ([`physics`]) is pure SI code without
//! IO, threads or Rerun; sweeps and the engagement network reuse the same simulator headless.
//!
//! The model follows Lin & Lin, *Analysis of Centrifugal Clutches in Two-Speed Automatic
//! Transmissions with Deep Learning-Based Engagement Prediction* (arXiv:2409.09755).
#![warn(missing_docs)]

pub mod atomic;
pub mod cli;
pub mod design;
pub mod optimize;
pub mod physics;
pub mod report;
pub mod scene;
pub mod sim;
pub mod study;
pub mod summary_paths;
pub mod surrogate;
pub mod sweep;
pub mod units;
pub mod viz;
pub mod wear_study;
