//! Bounded local refinement: see the parent module.
