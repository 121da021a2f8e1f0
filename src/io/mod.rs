//! Output: the HDF5 writer, an observer of the simulation loop.

mod hdf5_writer;

pub use hdf5_writer::{Hdf5Writer, OutputError};
