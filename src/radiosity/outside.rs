//! The room's light sent out through its windows onto the reflectance exteriors (a thick
//! wall's reveals, a building across the street) and what they send back in.
//!
//! Each side of a reflectance exterior (after [`crate::exterior_light::resolve`], every
//! one is a flat polygon with a luminance per side), and the outer side of each face of the
//! room's own facade seen through a window in a notch wall (`facade_reflectance`), is one
//! more surface of the exchange, with one luminance, as its sky and ground light is (per
//! face, not per patch):
//!
//! * the **coupling** c_is: the illuminance at patch i's centroid through the glass (τ),
//!   past the interior objects and behind nearer exteriors, from side s at luminance 1,
//!   π τ C_is: the same pieces as the direct light's ([`crate::direct::exterior_shares`]);
//! * the room's light on side s, by reciprocity: the flux Σ_i A_i M_i C_is τ =
//!   Σ_i A_i M_i c_is / π over its area A_s, E_s = Σ_i A_i M_i c_is / (π A_s);
//! * its added luminance ΔL_s = ρ_s E_s / π, and the light it sends back to patch i,
//!   c_is ΔL_s.
//!
//! In the bounces this is one more reflection: each order's exitance x gives
//! (T x)_i = Σ_s c_is ΔL_s(x), added to F' x. T is reciprocal (A_i T_ij = A_j T_ji) and,
//! since Σ_s C_is ≤ F_i→win, it returns at most τ² max ρ_s of what escapes: also light
//! that leaves by a window in a notch wall and comes back by it or another over the room's
//! own facade. What it does not count: the light the exteriors and the facade's faces
//! exchange with each other (as for the sky's light).

use super::patches::Patches;
use crate::direct::{direct_illuminance, exterior_shares, DirectScene};
use crate::geometry::polygon_area;
use crate::scene::Scene;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// What an outside side belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SideOwner {
    /// A reflectance exterior (index into the scene's exteriors).
    Exterior(usize),
    /// The room's own facade: a notch wall's outer side (index into
    /// [`crate::scene::RoomPlan::walls`]), seen through a window in a notch wall.
    Facade(usize),
}

/// One lit side of a reflectance exterior or of the room's facade.
#[derive(Clone, Debug, PartialEq)]
pub struct OutsideSide {
    /// What it belongs to.
    pub owner: SideOwner,
    /// Its solid's index in the packed scene ([`DirectScene::solids`]).
    pub solid: u32,
    /// The side its first face plane points to (`Exterior::luminance`), else the other
    /// (`Exterior::luminance_back`).
    pub front: bool,
    /// Area of the polygon (m²).
    pub area: f64,
    /// Its reflectance ρ_s.
    pub reflectance: f64,
}

/// The coupling of the patches to the outside sides that the room can light.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// The sides some patch sees.
    pub sides: Vec<OutsideSide>,
    /// Per patch, (side, c_is) for the sides it sees, c_is = π τ C_is (lux per cd/m²).
    pub per_patch: Vec<Vec<(u32, f64)>>,
    /// The packed scene with sky, ground and every solid dark, for the return gather.
    dark: DirectScene,
}

impl Coupling {
    /// The coupling of `patches` in `scene`, or `None` when no patch sees a reflectance
    /// exterior through a window (nothing to do: the common case, and every scene without
    /// reflectance exteriors, costs one test).
    pub fn build(scene: &Scene, patches: &Patches) -> Option<Coupling> {
        if !reflects_the_room(scene) {
            return None;
        }
        let ds = DirectScene::new(scene);
        let first = ds.interior_count;
        let occluders = ds.all_interior();
        let exteriors = ds.all_exterior();
        // What each packed exterior solid is, with its reflectance: the scene's exteriors,
        // then the facade (in `Scene::facade` order, as `DirectScene::new` packs them).
        let facade_rho = scene
            .room
            .plan
            .as_ref()
            .and_then(|p| p.facade_reflectance)
            .unwrap_or(0.0);
        let owners: Vec<Option<(SideOwner, f64, &crate::geometry::ConvexSolid)>> = scene
            .exteriors
            .iter()
            .enumerate()
            .map(|(e, x)| {
                reflects(x).then(|| {
                    (
                        SideOwner::Exterior(e),
                        x.reflectance.unwrap_or(0.0),
                        &x.solid,
                    )
                })
            })
            .chain(scene.facade().into_iter().map(|(k, solid, _)| {
                (facade_rho > 0.0).then_some((SideOwner::Facade(k), facade_rho, solid))
            }))
            .collect();
        // Raw shares per patch, keyed by (packed solid, front).
        let raw: Vec<Vec<(u32, bool, f64)>> = patches
            .patches
            .par_iter()
            .map(|p| {
                let mut shares = Vec::new();
                exterior_shares(
                    &ds,
                    p.centroid,
                    p.normal,
                    &occluders,
                    &exteriors,
                    &mut shares,
                );
                shares
                    .into_iter()
                    .filter_map(|(j, c)| {
                        let k = j.checked_sub(first)? as usize;
                        owners.get(k)?.as_ref()?;
                        Some((j, front_of(&ds, j, p.centroid), c))
                    })
                    .collect()
            })
            .collect();
        let mut index = std::collections::HashMap::new();
        let mut sides = Vec::new();
        let per_patch: Vec<Vec<(u32, f64)>> = raw
            .into_iter()
            .map(|shares| {
                let mut row: Vec<(u32, f64)> = Vec::new();
                for (j, front, c) in shares {
                    let s = *index.entry((j, front)).or_insert_with(|| {
                        // Present: the shares were filtered on it.
                        let (owner, reflectance, solid) =
                            owners[(j - first) as usize].expect("a reflecting side");
                        sides.push(OutsideSide {
                            owner,
                            solid: j,
                            front,
                            area: polygon_area(&solid.face_points(0)),
                            reflectance,
                        });
                        sides.len() as u32 - 1
                    });
                    match row.iter_mut().find(|(k, _)| *k == s) {
                        Some(entry) => entry.1 += c,
                        None => row.push((s, c)),
                    }
                }
                row
            })
            .collect();
        if sides.is_empty() {
            return None;
        }
        let mut dark = ds;
        dark.sky.luminance = 0.0;
        dark.ground_luminance = 0.0;
        for s in &mut dark.solids {
            s.luminance = 0.0;
            s.luminance_back = 0.0;
        }
        Some(Coupling {
            sides,
            per_patch,
            dark,
        })
    }

    /// The room's illuminance E_s on each side from the patch exitances `x` (lux).
    pub fn irradiance(&self, x: &[f64], area: &[f64]) -> Vec<f64> {
        let mut flux = vec![0.0; self.sides.len()];
        for (i, row) in self.per_patch.iter().enumerate() {
            for &(s, c) in row {
                flux[s as usize] += area[i] * x[i] * c / PI;
            }
        }
        flux.iter()
            .zip(&self.sides)
            .map(|(f, s)| if s.area > 0.0 { f / s.area } else { 0.0 })
            .collect()
    }

    /// The added luminance ΔL_s = ρ_s E_s / π of each side for the exitances `x`.
    pub fn luminances(&self, x: &[f64], area: &[f64]) -> Vec<f64> {
        self.irradiance(x, area)
            .iter()
            .zip(&self.sides)
            .map(|(e, s)| s.reflectance * e / PI)
            .collect()
    }

    /// T x: the illuminance each patch gets back from the outside for the exitances `x`.
    pub fn apply(&self, x: &[f64], area: &[f64]) -> Vec<f64> {
        let lum = self.luminances(x, area);
        self.per_patch
            .iter()
            .map(|row| row.iter().map(|&(s, c)| c * lum[s as usize]).sum())
            .collect()
    }

    /// The light of the outside at the side luminances `lum`, ready to gather at any point.
    pub fn returned(&self, lum: Vec<f64>) -> Returned {
        let mut scene = self.dark.clone();
        for (side, l) in self.sides.iter().zip(&lum) {
            let solid = &mut scene.solids[side.solid as usize];
            if side.front {
                solid.luminance = *l;
            } else {
                solid.luminance_back = *l;
            }
        }
        Returned {
            sides: self.sides.clone(),
            luminance: lum,
            scene,
        }
    }
}

/// Whether the scene has windows and a reflectance exterior that could send the room's
/// light back (a flat polygon, as [`crate::exterior_light::resolve`] leaves every one, of
/// reflectance > 0), or a facade seen through a window in a notch wall, of
/// `facade_reflectance` > 0.
pub(crate) fn reflects_the_room(scene: &Scene) -> bool {
    let facade = scene
        .room
        .plan
        .as_ref()
        .is_some_and(|p| p.facade_reflectance.is_some_and(|r| r > 0.0))
        && scene.facade_seen();
    !scene.windows.is_empty() && (facade || scene.exteriors.iter().any(reflects))
}

/// Whether an exterior can send light back: a flat polygon of reflectance > 0.
fn reflects(x: &crate::scene::Exterior) -> bool {
    x.solid.flat && x.reflectance.is_some_and(|r| r > 0.0)
}

/// Whether P is on the side of flat solid `j` that its first face plane points to (the
/// side [`DirectScene::luminance_seen`] shows as `luminance`).
fn front_of(ds: &DirectScene, j: u32, p: DVec3) -> bool {
    let pl = &ds.planes[ds.solids[j as usize].first_plane as usize];
    pl.normal.dot(p) - pl.offset >= 0.0
}

/// The outside's share of a solution: each side's added luminance and the scene that
/// shows them, for gathers at points.
#[derive(Clone, Debug, PartialEq)]
pub struct Returned {
    /// The sides, as in [`Coupling::sides`].
    pub sides: Vec<OutsideSide>,
    /// Their added luminance ΔL_s (cd/m²) from the final exitances.
    pub luminance: Vec<f64>,
    scene: DirectScene,
}

impl Returned {
    /// The illuminance at P (normal `n`) from the sides' added luminances through the
    /// windows, past every interior and exterior object.
    pub fn at(&self, p: DVec3, n: DVec3) -> f64 {
        if self.luminance.iter().all(|l| *l == 0.0) {
            return 0.0;
        }
        direct_illuminance(&self.scene, p, n).total()
    }
}
