//! Files: reading numeric CSV tables, writing result files, and the
//! commands that turn one realisation or one log into files (`simulate`,
//! `navigate`, `allan`).

mod columns;
pub mod earth;
pub mod logs;
pub mod output;
pub mod summary;
/// Numeric CSV tables (paper mode's inputs): `sins_logs::table`.
pub use sins_logs::table;
