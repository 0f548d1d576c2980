//! Signal blocks (S-type): sources (`constant`, `step`, `ramp`, `sine`, and `input`, set from
//! outside), arithmetic (`gain`, `sum`, `product`), `table` lookup and the `low_pass` filter.
//! Inputs are `in` or `in1`, `in2`; the output is `out`.

pub mod constant;
pub mod gain;
pub mod input;
pub mod low_pass;
pub mod product;
pub mod ramp;
pub mod sine;
pub mod step;
pub mod sum;
pub mod table;
