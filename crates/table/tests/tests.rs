//! Integration tests of graspmap-table: whole tables written and read through the public API.

mod codecs;
mod compat;
mod golden;
mod layout;
mod roundtrip;
mod util;
