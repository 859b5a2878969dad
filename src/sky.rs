//! The sky as one concept: which luminance distribution ([`SkyModel`]) and how bright
//! ([`Sky`]). Every place that depends on the distribution matches on [`SkyModel`], so a
//! new model is a compile error in each of them (the list is in `docs/ARCHITECTURE.md`,
//! "Adding a light source"). The WGSL side receives the model as the code of
//! [`SkyModel::gpu_code`]; its twin constants are `SKY_UNIFORM` and `SKY_CIE_OVERCAST` in
//! `shaders/common.wgsl` (checked against these by a unit test of `gpu::pack`).

use glam::DVec3;

/// [`SkyModel::Uniform`] in the packed GPU scene (`SKY_UNIFORM` in `common.wgsl`).
pub(crate) const SKY_UNIFORM: u32 = 0;
/// [`SkyModel::CieOvercast`] in the packed GPU scene (`SKY_CIE_OVERCAST` in `common.wgsl`).
pub(crate) const SKY_CIE_OVERCAST: u32 = 1;

/// Sky luminance distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SkyModel {
    /// Uniform luminance L0 everywhere above the horizon.
    Uniform,
    /// CIE standard overcast sky, L(θ) = Lz (1 + 2 sin θ) / 3.
    CieOvercast,
}

impl SkyModel {
    /// Every model, for tests and listings.
    pub(crate) const ALL: [SkyModel; 2] = [SkyModel::Uniform, SkyModel::CieOvercast];

    /// The model's position in [`SkyModel::ALL`]: a new variant is a compile error here,
    /// and the test `all_lists_every_model` fails until `ALL` holds it.
    pub const fn index(self) -> usize {
        match self {
            SkyModel::Uniform => 0,
            SkyModel::CieOvercast => 1,
        }
    }

    /// The model's name in scene files (`[sky] model = "…"`).
    pub(crate) fn name(self) -> &'static str {
        match self {
            SkyModel::Uniform => "uniform",
            SkyModel::CieOvercast => "cie-overcast",
        }
    }

    /// The model of a scene file's name, if any.
    pub(crate) fn from_name(name: &str) -> Option<SkyModel> {
        SkyModel::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Luminance toward the unit direction `d` (d.z ≥ 0: above the horizon) relative to
    /// the sky's reference luminance (L0 uniform, Lz CIE overcast). The one place per
    /// language where the distribution is written: `sky_relative_luminance` in
    /// `common.wgsl` is the twin.
    pub(crate) fn relative_luminance(self, d: DVec3) -> f64 {
        match self {
            SkyModel::Uniform => 1.0,
            SkyModel::CieOvercast => (1.0 + 2.0 * d.z) / 3.0,
        }
    }

    /// The unobstructed horizontal illuminance per unit reference luminance, divided by
    /// π: ∫ L(θ)/L_ref sin θ dω / π over the upper hemisphere (1 uniform, 7/9 CIE).
    pub(crate) fn horizontal_fraction(self) -> f64 {
        match self {
            SkyModel::Uniform => 1.0,
            SkyModel::CieOvercast => 7.0 / 9.0,
        }
    }

    /// The model's code in the packed GPU scene (`Params.sky_model`, `Camera.sky_model`).
    pub(crate) fn gpu_code(self) -> u32 {
        match self {
            SkyModel::Uniform => SKY_UNIFORM,
            SkyModel::CieOvercast => SKY_CIE_OVERCAST,
        }
    }
}

/// The sky.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Luminance distribution.
    pub model: SkyModel,
    /// Uniform: L0; CIE overcast: zenith luminance Lz (cd/m²).
    pub luminance: f64,
}

impl Sky {
    /// Luminance (cd/m²) seen toward the unit direction `d` above the horizon.
    pub(crate) fn luminance_toward(&self, d: DVec3) -> f64 {
        self.luminance * self.model.relative_luminance(d)
    }

    /// Illuminance on an unobstructed horizontal plane under this sky, no ground (lux):
    /// the denominator of the daylight factor.
    pub fn horizontal_illuminance(&self) -> f64 {
        self.model.horizontal_fraction() * std::f64::consts::PI * self.luminance
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ALL` holds every variant of the enum as written in this file, each at its
    /// `index()`.
    #[test]
    fn all_lists_every_model() {
        for (i, m) in SkyModel::ALL.iter().enumerate() {
            assert_eq!(m.index(), i, "{m:?}");
        }
        let text = include_str!("sky.rs");
        let body = &text[text.find("pub enum SkyModel {").unwrap()..];
        let body = &body[..body.find("\n}").unwrap()];
        let variants = body
            .lines()
            .skip(1)
            .map(str::trim)
            .filter(|l| !l.starts_with("//") && l.ends_with(','))
            .count();
        assert_eq!(
            variants,
            SkyModel::ALL.len(),
            "SkyModel::ALL misses a variant"
        );
    }

    #[test]
    fn names_round_trip() {
        for m in SkyModel::ALL {
            assert_eq!(SkyModel::from_name(m.name()), Some(m));
        }
        assert_eq!(SkyModel::from_name("clear"), None);
    }

    #[test]
    fn horizontal_fraction_is_the_integral_of_the_distribution() {
        // Midpoint rule over the elevation θ: ∫ L(θ) sin θ cos θ dθ · 2π / π.
        let n = 20_000;
        for m in SkyModel::ALL {
            let mut s = 0.0;
            for k in 0..n {
                let t = (k as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
                let d = DVec3::new(t.cos(), 0.0, t.sin());
                s += m.relative_luminance(d) * t.sin() * t.cos();
            }
            let f = 2.0 * s * std::f64::consts::FRAC_PI_2 / n as f64;
            assert!((f - m.horizontal_fraction()).abs() < 1e-8, "{m:?}: {f}");
        }
    }
}
