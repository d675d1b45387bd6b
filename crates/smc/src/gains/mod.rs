//! Configuration-time checks of the sufficient gain conditions, with structured reports.
//!
//! * Algorithm 1, eq. (4) of the paper (§2): for `z1'' = h + d·w`, `|h| < H`,
//!   `0 < d1 < d < d2`:  α > 1,  3αd1 − d2 > 0 (the extracted text's "α ≠ d2/3d1", read
//!   as positivity),  WM > H/d1,  WM > 4H/(3αd1 − d2). → [`check_algorithm1`].
//! * Proposition 1, eq. (10) (§3): one VM for all channels,
//!   `g1i = B11ii − Σ_j≠i |B11ij|`, `g2i = B11ii + Σ_j≠i |B11ij|`, `F*M = max F*i`,
//!   `g*1 = min g1i`, `g*2 = max g2i`:  3g*1 > g*2,  VM ≥ max(F*M/g*1, 4F*M/(3g*1 − g*2)).
//!   → [`check_proposition1`].
//! * Per-component gains (WM_i, α_i, β_i), which the paper does not cover
//!   (ALGORITHM.md §5): channel i is certified by eq. (4) with the coupling through the
//!   other channels counted as disturbance, `H_i = F̄_i + Σ_j≠i |B11ij|·α_j·WM_j`,
//!   `d1_i = min B11ii`, `d2_i = max B11ii`. → [`check_per_channel`].
//! * The observer (eq. 11–12): the same with `B11 → P + B11` and `F̄ → F̄ + Γ` (the
//!   observer input w enters e'' as a disturbance). → [`check_observer`]; P helpers
//!   [`observer_p_paper`] (eq. 11's rule) and [`observer_p_dominant`] (the rule that worked
//!   under sampling, ALGORITHM.md §5).
//! * Baselines: first-order reaching condition K > H/d1, and Levant's super-twisting
//!   condition. → [`check_first_order`], [`check_super_twisting`].
//!
//! Every condition is reported with its value, the required value, the margin and whether
//! it holds; `Certificate` conditions decide [`GainReport::certified`], `Advisory` ones
//! (rules of thumb, the paper's P rule) are reported but do not.
//! Non-finite or inconsistent bounds never certify (every comparison with NaN fails).
//!
//! Beyond the paper (derived here, reported as notes): the worst-case contraction factor
//! of the extrema and a reaching-time bound ([`contraction_factor`], [`reaching_time_bound`]).
//! With phase-1 accelerations toward the origin in `[a1m, a1M] = [d1·WM − H, d2·WM + H]`
//! and phase-2 decelerations in `[a2m, a2M] = [α·d1·WM − H, α·d2·WM + H]`, the next
//! extremum is `z1M' = (β − r(1−β))·z1M` with `r ∈ [a1m/a2M, a1M/a2m]`; so
//! `q = max(|β − (1−β)·a1m/a2M|, |β − (1−β)·a1M/a2m|)`. For β = 1/2, `q < 1` is exactly
//! `WM·(3αd1 − d2) > 4H`, i.e. eq. (4); a larger β only relaxes it.

use crate::observer::ObserverParams;
use crate::suboptimal::SuboptimalParams;
use crate::{SmcError, SuperTwistingParams, MAX_CHANNELS};
use std::fmt;

mod algorithm1;
mod baselines;
mod bounds;
mod observer;
mod proposition1;
mod report;
#[cfg(test)]
mod tests;

pub use algorithm1::*;
pub use baselines::*;
pub use bounds::*;
pub use observer::*;
pub use proposition1::*;
pub use report::*;
