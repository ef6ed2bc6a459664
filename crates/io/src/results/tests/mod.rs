//! Tests of the result files: HDF5 and CSV round trips (bit-identical), failures leave no
//! file behind, readers reject foreign files, h5py reads what we write.

mod failures;
mod h5py;
mod roundtrip;
mod support;
