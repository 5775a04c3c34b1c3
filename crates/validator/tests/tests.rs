//! Integration tests of graspmap-validator: the library on a fixture table swept here
//! (`support`), and the `table-validate` binary end to end in temporary directories (`cli`).

mod support;

mod cli;
mod library;
mod meshes;
mod recall;
