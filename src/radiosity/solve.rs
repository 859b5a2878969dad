//! Bounces: the Neumann series of the radiosity equation over the balanced factors, and
//! the flux balance.
//!
//! Order 0 is the direct illuminance E_0 = E_dir. Order k ≥ 1 is the light after k
//! reflections: E_k = F' (ρ ⊙ E_{k−1}). With N bounces the patch indirect illuminance is
//! E_ind = Σ_{k=1..N} E_k, and the exitance that the *final* gather at a point sees is
//! M = ρ ⊙ Σ_{k=0..N−1} E_k = ρ ⊙ (E_dir + E_ind^(N−1)), so that a gather at a patch
//! centroid with its point factors gives that patch's E_ind^(N) (the brief's
//! E_ind^(N) = F'·(ρ·(E_dir + E_ind^(N−1)))).
//!
//! Flux (lumens; Σ over patches of area × illuminance):
//!
//! * entered = Σ A_i E_dir,i;
//! * absorbed = Σ A_i (1 − ρ_i)(E_dir,i + E_ind,i);
//! * escaped through the windows = Σ A_i M_i F_i→win;
//! * remainder = Σ A_i ρ_i E_N,i: reflected by the last order and not propagated;
//! * returned = Σ over orders of Σ A_i (T x)_i: what the reflectance exteriors outside
//!   the glass (reveals, buildings) send back of the escaped light (`super::outside`).
//!
//! entered + returned = absorbed + escaped + remainder holds to round-off because the
//! balanced factors are reciprocal and closed: Σ_i A_i (F' x)_i = Σ_j A_j x_j (1 − F_j→win).
//! With an outside coupling T each order is E_k = F' x + T x, x = ρ ⊙ E_{k−1}.

use super::cancel::Cancel;
use super::formfactor::FormFactors;
use super::outside::Coupling;
use crate::scene::Bounces;
use std::time::{Duration, Instant};

/// Stop criterion of the converge mode: the flux of the last order below this fraction
/// of the first order's.
pub(crate) const CONVERGE_FRACTION: f64 = 1e-4;

/// Cap on the number of orders in converge mode (a closed room with ρ = 1 never
/// converges).
pub(crate) const MAX_ORDERS: u32 = 10_000;

/// The flux balance of a solution (lumens).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FluxBalance {
    /// Direct flux incident on the patches, Σ A E_dir.
    pub entered: f64,
    /// Absorbed by the surfaces, Σ A (1 − ρ)(E_dir + E_ind).
    pub absorbed: f64,
    /// Escaped through the windows, Σ A M F_→win.
    pub escaped: f64,
    /// Reflected by the last order and not propagated, Σ A ρ E_N.
    pub remainder: f64,
    /// Sent back in through the windows by the reflectance exteriors, Σ over orders of
    /// Σ A (T x) (0 without any the room can light).
    pub returned: f64,
    /// Flux incident per order, Σ A E_k for k = 1..N.
    pub order_flux: Vec<f64>,
}

impl FluxBalance {
    /// entered + returned − absorbed − escaped − remainder (0 up to round-off).
    pub(crate) fn residual(&self) -> f64 {
        self.entered + self.returned - self.absorbed - self.escaped - self.remainder
    }

    /// |residual| / entered (0 when nothing entered).
    pub fn relative_residual(&self) -> f64 {
        if self.entered > 0.0 {
            self.residual().abs() / self.entered
        } else {
            self.residual().abs()
        }
    }
}

impl std::fmt::Display for FluxBalance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "flux: entered {:.6e} lm{} = absorbed {:.6e} + escaped through windows {:.6e} + \
             not propagated {:.6e} (residual {:.1e} relative) over {} orders",
            self.entered,
            if self.returned > 0.0 {
                format!(" + returned from outside {:.6e} lm", self.returned)
            } else {
                String::new()
            },
            self.absorbed,
            self.escaped,
            self.remainder,
            self.relative_residual(),
            self.order_flux.len()
        )
    }
}

/// The result of the bounces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bounced {
    /// E_ind per patch (lux).
    pub indirect: Vec<f64>,
    /// Exitance for the final gather, ρ (E_dir + E_ind^(N−1)) (lm/m²).
    pub exitance: Vec<f64>,
    /// Orders propagated (N).
    pub orders: u32,
    /// Converge mode: whether the criterion was met; fixed mode: true.
    pub converged: bool,
    /// The flux balance.
    pub flux: FluxBalance,
    /// Wall time.
    pub time: Duration,
}

/// Runs the bounces over the balanced factors (and the coupling to the outside, when
/// there is one); a requested `cancel` stops them after the order in progress (the result
/// is then incomplete: the caller drops it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn bounce(
    ff: &FormFactors,
    outside: Option<&Coupling>,
    area: &[f64],
    rho: &[f64],
    e_dir: &[f64],
    bounces: Bounces,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
    cancel: Cancel,
) -> Bounced {
    let start = Instant::now();
    let n = area.len();
    let flux = |e: &[f64]| -> f64 { e.iter().zip(area).map(|(e, a)| e * a).sum() };
    let entered = flux(e_dir);
    let mut e_k = e_dir.to_vec();
    let mut indirect = vec![0.0; n];
    let mut exitance = vec![0.0; n];
    let mut escaped = 0.0;
    let mut returned = 0.0;
    let mut order_flux = Vec::new();
    let max_orders = match bounces {
        Bounces::Fixed(k) => k,
        Bounces::Converge => MAX_ORDERS,
    };
    let mut converged = matches!(bounces, Bounces::Fixed(_));
    let mut orders = 0;
    while orders < max_orders && !cancel.requested() {
        // Emission of order `orders` (its light reflected once more).
        let x: Vec<f64> = e_k.iter().zip(rho).map(|(e, r)| e * r).collect();
        for i in 0..n {
            exitance[i] += x[i];
            escaped += area[i] * x[i] * ff.to_windows[i];
        }
        e_k = ff.apply(&x);
        if let Some(c) = outside {
            let back = c.apply(&x, area);
            returned += flux(&back);
            for (e, b) in e_k.iter_mut().zip(&back) {
                *e += b;
            }
        }
        for i in 0..n {
            indirect[i] += e_k[i];
        }
        orders += 1;
        let fk = flux(&e_k);
        order_flux.push(fk);
        if let Bounces::Fixed(k) = bounces {
            progress("bounces", orders as u64, k as u64);
        } else {
            progress("bounces", orders as u64, 0);
        }
        if matches!(bounces, Bounces::Converge)
            && (fk <= CONVERGE_FRACTION * order_flux[0] || fk == 0.0)
        {
            converged = true;
            break;
        }
    }
    let absorbed = (0..n)
        .map(|i| area[i] * (1.0 - rho[i]) * (e_dir[i] + indirect[i]))
        .sum();
    let remainder = (0..n).map(|i| area[i] * rho[i] * e_k[i]).sum();
    // With no order propagated, all reflected direct light is the remainder.
    Bounced {
        indirect,
        exitance,
        orders,
        converged,
        flux: FluxBalance {
            entered,
            absorbed,
            escaped,
            remainder,
            returned,
            order_flux,
        },
        time: start.elapsed(),
    }
}
