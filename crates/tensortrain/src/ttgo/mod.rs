//! TTGO: global optimization with tensor trains (thesis 4.3-4.4).
//!
//! - [`search`]: the deterministic top-k search of Algorithm 5 over a TT distribution.
//! - [`optima`]: optima of arbitrary TTs (4.3.3) and normalization to a positive range (4.3.4).
//! - [`hier`]: hierarchical models, part by part, combined with TT algebra (4.4).
//! - [`pipeline`]: the offline/online TTGO pipeline (4.4): build, refine, normalize, query.
//! - [`local`]: bounded gradient-based local refinement (the solver the pipeline polishes
//!   candidates with) and its gradient adapters: forward-mode dual numbers
//!   ([`crate::autodiff`]) and finite differences.

pub mod hier;
pub mod local;
pub mod optima;
pub mod pipeline;
pub mod search;
