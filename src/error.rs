//! Typed errors. Every variant says what went wrong, about which file or glyph, and what the user
//! can do about it; the binary prints them as one line.

use std::path::PathBuf;

/// Errors that stop a whole job (bad input files, unwritable output, bad arguments).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot read {path}: {source}; check that the file exists and is readable")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not a font zimorph can read ({reason}); give a TrueType/OpenType font (.ttf, .otf) or a collection (.ttc)")]
    NotAFont { path: PathBuf, reason: String },
    #[error(
        "{path} has no face #{index}; it holds {count} face(s): {faces}; pick one with {path}#N"
    )]
    FaceOutOfRange {
        path: PathBuf,
        index: u32,
        count: u32,
        faces: String,
    },
    #[error(
        "bad font argument {arg:?}: {reason}; write PATH or PATH#N (N = face index in a .ttc)"
    )]
    FontSpec { arg: String, reason: String },
    #[error("bad charset {spec:?}: {reason}; use gb2312, gb2312-hanzi, gb2312-symbols, chars:STRING or file:PATH")]
    Charset { spec: String, reason: String },
    #[error("{path} has none of the requested characters; choose a charset the font covers")]
    NoGlyphs { path: PathBuf },
    #[error("cannot write {path}: {reason}")]
    Output { path: PathBuf, reason: String },
    #[error("refusing to write over the input font {path}; choose another output path")]
    OutputIsInput { path: PathBuf },
    #[error("building the font failed: {0}")]
    Build(String),
    #[error("bad argument: {0}")]
    Argument(String),
    #[error("{count} glyph(s) would be fallbacks, not morphs (first: {first}); --strict refuses such a font: drop --strict to write it anyway, and read the report")]
    Strict { count: usize, first: String },
    #[error("template data: {0}")]
    Templates(String),
}

/// Errors confined to one glyph: the job goes on and the glyph is reported.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum GlyphError {
    #[error("glyph {gid} has an outline that cannot be read")]
    Unreadable { gid: u16 },
    #[error("glyph {gid} has coordinates out of range")]
    OutOfRange { gid: u16 },
    #[error("glyph {gid} cannot be written: {reason}")]
    Unwritable { gid: u16, reason: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
