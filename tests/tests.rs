//! The integration tests, one crate (one build, one link, one binary): `cargo test --test
//! tests` runs them all, `cargo test --test tests AREA::` one area, e.g. `cie_overcast::` or
//! `render::df_`. Each area is a module in `tests/suite/`; `common` (scene text, comparisons,
//! the brute-force oracle, the random number generator) and `gpu_support` (a GPU context or a
//! loud skip) are shared by all of them; `tests/bad_scenes/` holds the rejected scene files.

mod common;
mod gpu_support;

#[path = "suite/atomic.rs"]
mod atomic;
#[path = "suite/bounded.rs"]
mod bounded;
#[path = "suite/brute_force.rs"]
mod brute_force;
#[path = "suite/cie_overcast.rs"]
mod cie_overcast;
#[path = "suite/classify.rs"]
mod classify;
#[path = "suite/cli.rs"]
mod cli;
#[path = "suite/closed_forms.rs"]
mod closed_forms;
#[path = "suite/compare.rs"]
mod compare;
#[path = "suite/exactness.rs"]
mod exactness;
#[path = "suite/exterior_light.rs"]
mod exterior_light;
#[path = "suite/figure5.rs"]
mod figure5;
#[path = "suite/gbuffer_bvh.rs"]
mod gbuffer_bvh;
#[path = "suite/gpu_vs_cpu.rs"]
mod gpu_vs_cpu;
#[path = "suite/grid.rs"]
mod grid;
#[path = "suite/mesh.rs"]
mod mesh;
#[path = "suite/nonconvex.rs"]
mod nonconvex;
#[path = "suite/openings.rs"]
mod openings;
#[path = "suite/outside_light.rs"]
mod outside_light;
#[path = "suite/planning.rs"]
mod planning;
#[path = "suite/points_input.rs"]
mod points_input;
#[path = "suite/preview.rs"]
mod preview;
#[path = "suite/properties.rs"]
mod properties;
#[path = "suite/proptests.rs"]
mod proptests;
#[path = "suite/radiance.rs"]
mod radiance;
#[path = "suite/radiance_picture.rs"]
mod radiance_picture;
#[path = "suite/radiosity.rs"]
mod radiosity;
#[path = "suite/render.rs"]
mod render;
#[path = "suite/stress.rs"]
mod stress;
#[path = "suite/sunlight.rs"]
mod sunlight;
#[path = "suite/tonemap.rs"]
mod tonemap;
#[path = "suite/validation.rs"]
mod validation;
#[path = "suite/vsc.rs"]
mod vsc;
