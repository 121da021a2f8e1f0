//! Output: the HDF5 writer, an observer of the simulation loop; table files for studies,
//! comparisons and benches; a reader of both for `slewlab plot`; and the crash-safe
//! checkpoint beside a run's file ([`sidecar`]).

mod attrs;
mod hdf5_writer;
mod reader;
mod salvage;
pub mod shapes;
pub mod shards;
pub mod sidecar;
mod tables;

pub use hdf5_writer::{Hdf5Writer, OutputError};
pub use reader::{FileKind, H5File, ReadError};
pub use tables::{budget_finisher, BudgetGroup, BudgetTable, TableFile};
