//! The outputs of a run: the Rerun recording, the per-sample CSV table and the JSON summary.
//! The recorder only writes what it is given; it computes no physics.

pub mod columns;
pub mod csv_log;
pub mod rerun_log;
pub mod summary;

pub use csv_log::CsvRecorder;
pub use rerun_log::{RerunRecorder, RerunSinks};
pub use summary::Summary;
