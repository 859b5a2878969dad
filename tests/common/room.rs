//! The tests' standard room as scene text. [`RoomToml::new`] is a 6 × 4 × 3 m box from the
//! origin with the usual reflectances (floor 0.2, ceiling 0.7, walls 0.5) under a uniform
//! sky of 1000 cd/m², without ground, windows or anything else; each method changes one
//! part, and [`RoomToml::toml`] writes the scene:
//!
//! ```ignore
//! let text = RoomToml::new()
//!     .ground(0.25)
//!     .window(&rect(1, 0.0, (2.0, 4.0), (0.9, 2.4)))
//!     .extra(OFFICE_FURNITURE)
//!     .toml();
//! ```

use super::{tbox, tpoly, v3};
use glam::DVec3;

/// The usual reflectances of the standard room, as a TOML value.
pub const USUAL_REFLECTANCE: &str = "{ floor = 0.2, ceiling = 0.7, walls = 0.5 }";

/// The office furniture of the standard room: two desks (boxes on the floor), a computer
/// on desk A (a box) and a tilted screen (a polygon), as `[[object]]` tables.
pub const OFFICE_FURNITURE: &str = r#"
[[object]]
name = "desk A"
box = { min = [0.8, 1.0, 0], max = [2.3, 1.8, 0.75] }
reflectance = 0.4

[[object]]
name = "desk B"
box = { min = [3.6, 1.2, 0], max = [5.2, 2.0, 0.75] }
reflectance = 0.4

[[object]]
name = "computer"
box = { min = [1.2, 1.4, 0.75], max = [1.7, 1.7, 1.15] }
reflectance = 0.3

[[object]]
name = "screen"
polygon = [[2.6, 1.5, 0.9], [3.4, 1.5, 0.9], [3.4, 1.3, 1.6], [2.6, 1.3, 1.6]]
reflectance = 0.3
"#;

/// A box room scene, built from its parts (see the module documentation).
#[derive(Clone, Debug)]
pub struct RoomToml {
    name: Option<String>,
    cie_overcast: bool,
    luminance: f64,
    ground: Option<f64>,
    min: DVec3,
    max: DVec3,
    reflectance: String,
    windows: Vec<(Vec<DVec3>, Option<f64>)>,
    extra: String,
}

impl Default for RoomToml {
    fn default() -> Self {
        Self::new()
    }
}

impl RoomToml {
    /// The standard room: 6 × 4 × 3 m from the origin, the usual reflectances, a uniform
    /// sky of 1000 cd/m², no ground, no windows.
    pub fn new() -> Self {
        RoomToml {
            name: None,
            cie_overcast: false,
            luminance: 1000.0,
            ground: None,
            min: v3(0.0, 0.0, 0.0),
            max: v3(6.0, 4.0, 3.0),
            reflectance: USUAL_REFLECTANCE.to_string(),
            windows: Vec::new(),
            extra: String::new(),
        }
    }

    /// The scene's `name`.
    pub fn name(mut self, name: &str) -> Self {
        self.name = Some(name.to_string());
        self
    }

    /// A uniform sky of luminance `l` (cd/m²).
    pub fn sky(mut self, l: f64) -> Self {
        self.cie_overcast = false;
        self.luminance = l;
        self
    }

    /// The CIE standard overcast sky of zenith luminance `lz` (cd/m²).
    pub fn cie_overcast(mut self, lz: f64) -> Self {
        self.cie_overcast = true;
        self.luminance = lz;
        self
    }

    /// Ground of reflectance `rho`.
    pub fn ground(mut self, rho: f64) -> Self {
        self.ground = Some(rho);
        self
    }

    /// Ground of reflectance `rho`, or none.
    pub fn ground_opt(mut self, rho: Option<f64>) -> Self {
        self.ground = rho;
        self
    }

    /// Another box, from `min` to `max`.
    pub fn bounds(mut self, min: DVec3, max: DVec3) -> Self {
        self.min = min;
        self.max = max;
        self
    }

    /// One reflectance `rho` for every face of the room.
    pub fn reflectance(mut self, rho: f64) -> Self {
        self.reflectance = format!("{rho:?}");
        self
    }

    /// A window (transmittance 1, the default).
    pub fn window(mut self, polygon: &[DVec3]) -> Self {
        self.windows.push((polygon.to_vec(), None));
        self
    }

    /// Windows (transmittance 1), in this order.
    pub fn windows(mut self, polygons: &[Vec<DVec3>]) -> Self {
        for w in polygons {
            self = self.window(w);
        }
        self
    }

    /// A window of transmittance `tau`.
    pub fn window_transmittance(mut self, polygon: &[DVec3], tau: f64) -> Self {
        self.windows.push((polygon.to_vec(), Some(tau)));
        self
    }

    /// More scene text after the room and its windows: `[[object]]`, `[[exterior]]`,
    /// `[camera]`, `[interreflection]` tables.
    pub fn extra(mut self, toml: &str) -> Self {
        self.extra += toml;
        self
    }

    /// The scene text.
    pub fn toml(&self) -> String {
        let mut s = String::new();
        if let Some(name) = &self.name {
            s += &format!("name = {name:?}\n");
        }
        s += "\n[sky]\n";
        if self.cie_overcast {
            s += "model = \"cie-overcast\"\n";
        }
        s += &format!("luminance = {:?}\n", self.luminance);
        if let Some(rho) = self.ground {
            s += &format!("\n[ground]\nreflectance = {rho:?}\n");
        }
        s += &format!(
            "\n[room]\nbox = {}\nreflectance = {}\n",
            tbox(self.min, self.max),
            self.reflectance
        );
        for (w, tau) in &self.windows {
            s += &format!("\n[[window]]\npolygon = {}\n", tpoly(w));
            if let Some(tau) = tau {
                s += &format!("transmittance = {tau:?}\n");
            }
        }
        s += "\n";
        s += &self.extra;
        s
    }
}
