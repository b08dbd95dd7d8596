//! Writers: VTU/PVD particle snapshots, CSV time series, summary JSON, PNG plots.

pub mod atomic;
pub mod bytes;
pub mod checkpoint;
pub mod csv;
pub mod plot;
pub mod restart;
pub mod summary;
pub mod vtu;

pub use atomic::{write_atomic, AtomicFile};
pub use csv::{write_csv, CsvSeries};
pub use plot::{line_plot, scatter_field_plot, PlotError, Series, Style};
pub use summary::Summary;
pub use vtu::{write_vtu, Field, FieldData, PvdSeries};
