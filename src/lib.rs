//! Root package of flexbody: hosts the end-to-end tests (`tests/`) and benchmark binaries.
