//! Output: the HDF5 writer, an observer of the simulation loop, and table files for
//! studies and comparisons.

mod hdf5_writer;
mod tables;

pub use hdf5_writer::{Hdf5Writer, OutputError};
pub use tables::TableFile;
