//! Attribute helpers of the HDF5 files slewlab writes: a resumed file's attributes are
//! replaced, not added.

use hdf5::types::VarLenUnicode;
use std::str::FromStr;

// A resumed file already has the attributes its first run wrote: replace, not add. Asked
// through the names: a failed open costs HDF5 an error stack, and made 1.2 M of the 9.2 M
// instructions a fresh file's set-up took (callgrind); the names cost 0.4 M.
pub(crate) fn fresh(loc: &hdf5::Location, name: &str) -> hdf5::Result<()> {
    if loc.attr_names()?.iter().any(|n| n == name) {
        loc.delete_attr(name)?;
    }
    Ok(())
}

pub(crate) fn str_attr(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v =
        VarLenUnicode::from_str(value).map_err(|e| hdf5::Error::from(e.to_string().as_str()))?;
    fresh(loc, name)?;
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&v)
}

pub(crate) fn set_str_attr(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v =
        VarLenUnicode::from_str(value).map_err(|e| hdf5::Error::from(e.to_string().as_str()))?;
    loc.attr(name)?.write_scalar(&v)
}

pub(crate) fn int_attr(loc: &hdf5::Location, name: &str, value: u64) -> hdf5::Result<()> {
    fresh(loc, name)?;
    loc.new_attr::<u64>()
        .shape(())
        .create(name)?
        .write_scalar(&value)
}

pub(crate) fn num_attr(loc: &hdf5::Location, name: &str, value: f64) -> hdf5::Result<()> {
    fresh(loc, name)?;
    loc.new_attr::<f64>()
        .shape(())
        .create(name)?
        .write_scalar(&value)
}
