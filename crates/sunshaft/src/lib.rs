//! sunshaft: underwater god rays by beam tracing (Ilango 2014, with the model of docs/model.md).
//!
//! The pipeline: a [`scene`] file is parsed into plain data, validated and prepared; the
//! [`surface`] mesh refracts the sun into one [`beam`] per triangle; each view ray finds the
//! beams it crosses through the [`accel`] structure, and [`integrate`] evaluates the
//! single-scattering integral on each crossed interval; [`render`] runs tiles in parallel and
//! [`output`] writes the images. A [`shot`] renders a scene over a range of frames; [`farm`] hands one to a render farm.
//! Under them all, [`base`] holds the types every stage speaks (colour, ray, interval, the
//! scene's choices of model, intersection and finder), and imports nothing of the crate.

#![deny(missing_docs, unreachable_pub)]

pub mod accel;
pub mod base;
pub mod beam;
pub mod deep;
pub mod error;
pub mod farm;
pub mod integrate;
pub mod output;
pub mod render;
pub mod scene;
pub mod shot;
pub mod simd;
pub mod surface;

pub use error::{Error, Result};
