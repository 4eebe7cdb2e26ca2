//! zimorph makes new Chinese fonts by morphing between two existing ones.
//!
//! The pipeline, one module per stage, data flowing one way:
//! font ([`input`]) → placement in the template box ([`placement`]) → outline ([`outline`]) →
//! skeleton ([`skeleton`]) → registration ([`cpd`]) → strokes ([`strokes`], over a whole font
//! [`decompose`]) → mesh ([`mesh`]; [`generic`] for glyphs without strokes) → interpolation
//! ([`arap`]) → outline fit ([`fit`]) → font ([`output`]). [`morph`] runs them for a font pair.
//! The stroke templates are [`template`] (built by [`template_build`]); shared geometry lives in
//! [`geometry`], [`simple`] (whether polygons are simple), [`boolean_area`] (areas and gaps without an overlay) and [`triangulate`]; the character sets in [`charset`]. The commands' jobs are
//! [`convert`] and [`compare`]; [`variable`] writes a variable font with a morph axis; [`draw`] makes SVG sheets and [`bench`](mod@bench) the benchmark figures.
#![warn(missing_docs)]
// A loop over vertex (or ring) numbers that reads and writes several arrays by the one number
// says so more plainly with the index than with zipped iterators.
#![allow(clippy::needless_range_loop)]
#![allow(missing_docs)] // lifted stage by stage as the modules' docs are completed

pub mod arap;
pub mod atomic;
pub mod bench;
pub mod boolean_area;
pub mod buckets;
pub mod charset;
pub mod compare;
pub mod convert;
pub mod correspond;
pub mod cpd;
pub mod decompose;
pub mod disjoint;
pub mod draw;
pub mod error;
pub mod fit;
pub mod generic;
pub mod geometry;
pub mod input;
pub mod mesh;
pub mod morph;
pub mod outline;
pub mod output;
pub mod placement;
pub mod preview;
pub mod simple;
pub mod skeleton;
pub mod strokes;
pub mod synthetic;
pub mod template;
pub mod template_build;
pub mod triangulate;
pub mod variable;

pub use error::{Error, GlyphError, Result};
