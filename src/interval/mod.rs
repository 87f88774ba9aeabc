//! The interval layer (trusted): outward-rounded interval vectors and matrices on `inari`
//! (docs/design.md §1), matrix-exponential enclosures, heading/speed box enclosures, the fast
//! outward kernel of the hot loop (`fast`) and fast interval sin/cos (`trig`).
//!
//! Every function here states its inclusion property: the returned interval (matrix) contains
//! the exact value for every point of the input enclosures. No solver calls, no I/O, no
//! `unsafe`.

mod angle;
mod arith;
mod convert;
mod expm;
mod fast;
mod matrix;
mod power;
pub mod trig;

pub use angle::{atan2_box, hypot_box, to_degrees, Heading};
pub use arith::Arith;
pub use convert::{
    contains_rational, contains_rational_interval, from_rational, interval_or_entire, point,
};
pub use expm::{
    expm_enclosure, phi_k, sampled_data_matrices, ExpmError, ExpmMethod, SampledDataMatrices,
};
pub use fast::{Coef, Ends, EndsR, FixedMat, NearestEnds, SparseMat};
pub use inari::Interval;
pub use matrix::{inf_vec, sign_split_f64, sup_vec, IMat, SMat, SVec};
pub use power::{check_neumann_witness, NeumannRefusal, PowerError, PowerSequence};
