//! The seed paper's validation matrix, Table 7: nine impacts of the compliant seed sphere
//! (the default scenario's sphere, G = 89,170 Pa), three speeds per angle, each with the outcome the paper reports for it
//! (docs/model/seed-paper.md; the same nine as `sweeps/seed-table7.toml` and
//! `data/measured/seed-table7.csv`): transitional on the diagonal (V_L 20, V_M 30, V_H 40),
//! skip above it, sink ("fails to skip") below it. The tests and benchmarks that run Table 7
//! take the cases from here.
use crate::metrics::Outcome;

/// One case of Table 7.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table7Case {
    /// The paper's name: speed class (V_L, V_M, V_H) and angle, e.g. `V_M 30`.
    pub name: &'static str,
    /// Impact speed V0 (m/s).
    pub v0: f64,
    /// Impact angle below the horizontal beta (deg).
    pub beta: f64,
    /// The outcome the paper reports.
    pub outcome: Outcome,
}

const fn case(name: &'static str, v0: f64, beta: f64, outcome: Outcome) -> Table7Case {
    Table7Case {
        name,
        v0,
        beta,
        outcome,
    }
}

/// The nine cases, by angle then speed.
pub const TABLE7: [Table7Case; 9] = [
    case("V_L 20", 16.83, 20.0, Outcome::Transitional),
    case("V_M 20", 20.70, 20.0, Outcome::Skip),
    case("V_H 20", 28.20, 20.0, Outcome::Skip),
    case("V_L 30", 12.70, 30.0, Outcome::Sink),
    case("V_M 30", 20.70, 30.0, Outcome::Transitional),
    case("V_H 30", 38.90, 30.0, Outcome::Skip),
    case("V_L 40", 14.28, 40.0, Outcome::Sink),
    case("V_M 40", 16.20, 40.0, Outcome::Sink),
    case("V_H 40", 35.70, 40.0, Outcome::Transitional),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_speeds_per_angle_rising_with_one_transitional_each() {
        for beta in [20.0, 30.0, 40.0] {
            let row: Vec<&Table7Case> = TABLE7.iter().filter(|c| c.beta == beta).collect();
            assert_eq!(row.len(), 3);
            assert!(row.windows(2).all(|w| w[0].v0 < w[1].v0), "{beta}");
            assert_eq!(row.iter().filter(|c| c.outcome == Outcome::Transitional).count(), 1);
            // Outcomes do not fall with speed at one angle.
            assert!(row.windows(2).all(|w| w[0].outcome.ordinal() <= w[1].outcome.ordinal()));
        }
    }
}
