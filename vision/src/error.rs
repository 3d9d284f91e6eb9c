//! `VisionError`: the one error type of the crate (vision.md §2); every fallible function
//! returns it, and the words turn it into "`word`: message".

use thiserror::Error;

#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum VisionError {
    /// A value outside what the operation accepts (non-finite, out of range, inconsistent).
    #[error("{0}")]
    InvalidArgument(String),
    /// A camera that fails §3.1's validation.
    #[error("camera `{camera}` is not usable: {reason}")]
    BadCamera { camera: String, reason: String },
    /// A grid past §6.1's limits, refused before anything is allocated.
    #[error("the grid of {cells} cells needs {bytes} bytes, more than the limit of {limit} bytes")]
    GridTooLarge { cells: u64, bytes: u64, limit: u64 },
    /// Any other allocation past the memory limit.
    #[error("the operation needs {bytes} bytes, more than the memory limit of {limit} bytes")]
    MemoryLimit { bytes: u64, limit: u64 },
    /// An operation that needs frames was given none.
    #[error("the stream has no frames")]
    EmptyStream,
    /// A file could not be written or read.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    /// Saving into a folder that already holds something.
    #[error("{path} is not empty: a stream is saved into a new or empty folder")]
    DirectoryNotEmpty { path: String },
    /// `stream.json` is missing or unreadable.
    #[error("{path}: {reason}")]
    IndexMissing { path: String, reason: String },
    /// `stream.json` is not valid JSON.
    #[error("stream.json is not valid JSON (line {line}, column {column})")]
    IndexSyntax { line: usize, column: usize },
    /// The index is not a back-vision stream.
    #[error("stream.json is not a back-vision stream (its \"format\" is not \"back-vision-stream\")")]
    NotAStream,
    #[error("stream.json has version {found}; this build reads {supported:?}")]
    UnknownVersion { found: i64, supported: Vec<i64> },
    /// No camera of the index is usable.
    #[error("the stream defines no usable camera")]
    NoCameras,
    /// A strict load met problems.
    #[error("the stream has problems: {}", problems.join("; "))]
    StreamInvalid { problems: Vec<String> },
    #[error("no camera is focused (lf.setCamera first)")]
    NoCamera,
    #[error("no model named `{name}`")]
    UnknownModel { name: String },
    #[error("no class is focused (lf.setFocusedClass first)")]
    NoFocusedClass,
    /// No setting of a calibration search gave a cell with enough rays.
    #[error("no cell had 40 rays at any value of the search")]
    CalibrationNoData,
    /// A capture found no discrepant cell.
    #[error("no cell is discrepant: nothing to capture")]
    NoDiscrepancy,
    /// Models and scenes must share one cell size.
    #[error("the model's cells are {model} m, the scene's {scene} m")]
    ModelCellSizeMismatch { model: f64, scene: f64 },
    /// A frame names a camera the stream does not define.
    #[error("frame {index} names camera `{camera}`, which the stream does not define")]
    UnknownCamera { index: usize, camera: String },
}

pub type Result<T> = std::result::Result<T, VisionError>;

impl VisionError {
    /// A file problem, naming the file.
    pub fn io(path: &std::path::Path, reason: impl std::fmt::Display) -> VisionError {
        VisionError::Io { path: path.display().to_string(), reason: reason.to_string() }
    }
}

/// `InvalidArgument` unless `v` is finite.
pub(crate) fn finite(what: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(VisionError::InvalidArgument(format!("{what} must be a finite number, not {v}")))
    }
}
