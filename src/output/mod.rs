//! Writers: VTU/PVD particle snapshots, CSV time series, summary JSON, PNG plots.
