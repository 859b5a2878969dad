//! The exact f64 reference for direct sky light: E(P, n) = π Σ L_i C_i over the visible
//! parts of each window, after the seed paper (Nishita & Nakamae 1986).
//!
//! # The construction
//!
//! Everything seen through a window from P is seen *through the window polygon*, so every
//! region is described by where its rays cross the window's plane: a 2-D polygon in the
//! window's own (u, v) coordinates. The configuration factor of a region depends only on
//! the set of directions, so integrating the boundary of that 2-D polygon (lifted back to
//! 3-D on the window plane) gives exactly the configuration factor of whatever lies behind
//! it. Per point and window:
//!
//! 1. [`window_tangent_clip`]: the window clipped to P's tangent half-space (horizon of
//!    the receiving surface). Nothing left, or P not on the room side of the window plane:
//!    the window contributes 0.
//! 2. [`silhouette_halfplanes`]: for each interior object, its visual cone from P as the
//!    intersection of the half-spaces through P and its silhouette edges (edges between a
//!    face P sees and a face it does not), expressed as half-planes in (u, v).
//! 3. [`subtract_convex`]: the visible window is kept as a list of disjoint convex pieces;
//!    each interior object's cone is cut out of them (interior objects are black in the
//!    direct computation, and their mutual order does not matter).
//! 4. [`overlay_exterior`]: each exterior object's cone is overlaid on the pieces; where it
//!    overlaps a piece already owned by another exterior object, the nearer of the two at
//!    that piece (ray entry depth, [`entry_depth`]) owns it. Two disjoint convex objects
//!    keep the same order over the whole overlap of their cones, so this pairwise rule is
//!    exact without a global depth order.
//! 5. [`horizon_split`]: pieces owned by no exterior object show the sky above the
//!    horizontal plane through P and the ground below it (the paper's cases A, B and C fall
//!    out of the clip: a piece entirely above or below is not split).
//! 6. [`configuration_factor`]: Lambert's boundary integral over each piece,
//!    C = 1/(2π) Σ β_l cos δ_l, and E = π τ Σ L C.
//!
//! Summing each piece's boundary integral times its luminance is the paper's
//! "integrate each shared boundary once with L_left − L_right": a boundary shared by two
//! pieces is integrated once from each side with opposite signs, so the pair adds up to
//! exactly (L_left − L_right) × one integral, and boundaries between pieces of equal
//! luminance cancel. We keep the piece form because it stays exact in degenerate
//! configurations that are common in buildings (an eave flush with the window head, a desk
//! edge on the horizon line), where classifying the two sides of a coincident edge is
//! ill-posed.
//!
//! Each step is a small function over flat data; `shaders/direct.wgsl` mirrors them one to
//! one, with the same names.

mod kernel;
mod pack;

pub use kernel::*;
pub use pack::*;
