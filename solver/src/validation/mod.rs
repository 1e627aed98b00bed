//! Reference checks: the set-ups of the validation cases, shared by the tests that assert on
//! them at fixed parameters and by `ricochet probe`, which runs them with other parameters and
//! prints tables.
//!
//! * [`reference`]: the published data the checks compare with (Martin & Moyce 1952,
//!   Shiffman & Spencer 1945), embedded from the repository's `data/reference/`.
//! * [`slam`]: a rigid sphere driven into still water at constant speed (slamming coefficient).
//! * [`float`]: a rigid sphere floating at its Archimedes draft, and held at imposed drafts.
//! * [`dam_break`]: collapse of a water column against Martin & Moyce.
//! * [`table7`]: the seed paper's nine impacts (Table 7) with the outcomes it reports.
//! * [`critical_angle`]: the rigid sphere's critical angle of ricochet against the seed's
//!   equation 1, by bisection.
pub mod critical_angle;
pub mod dam_break;
pub mod float;
pub mod reference;
pub mod slam;
pub mod table7;

use crate::run::RunError;

/// Linear interpolation in a table of `(x, y)` sorted by `x`; NaN outside its range.
pub fn interpolate(table: &[(f64, f64)], x: f64) -> f64 {
    for w in table.windows(2) {
        if x >= w[0].0 && x <= w[1].0 {
            let t = (x - w[0].0) / (w[1].0 - w[0].0);
            return w[0].1 + t * (w[1].1 - w[0].1);
        }
    }
    f64::NAN
}

/// An out-of-range set-up value, named.
pub(crate) fn invalid(field: &str, reason: &str) -> RunError {
    RunError::Numerical {
        time: 0.0,
        message: format!("invalid set-up: `{field}` {reason}"),
    }
}

/// `Ok` if `value` is finite and positive, else the error naming `field`.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), RunError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, &format!("must be positive, got {value}")))
    }
}
