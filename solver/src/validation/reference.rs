//! Published reference data, embedded at build time from `data/reference/` (see its
//! README.md for the provenance of each table). Each table is a list of `(x, y)` pairs in the
//! file's order; `#` lines and the header row are skipped.

const SHIFFMAN_SPENCER: &str = include_str!("../../../data/reference/sphere-slam-shiffman-spencer.csv");
const MARTIN_MOYCE_SURGE: &str = include_str!("../../../data/reference/martin-moyce-1952-surge-front.csv");
const MARTIN_MOYCE_HEIGHT: &str = include_str!("../../../data/reference/martin-moyce-1952-column-height.csv");

/// The rows of a two-column CSV whose first field is a number.
fn pairs(text: &str) -> Vec<(f64, f64)> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let mut it = l.split(',').map(|v| v.trim().parse::<f64>());
            match (it.next(), it.next()) {
                (Some(Ok(x)), Some(Ok(y))) => Some((x, y)),
                _ => None,
            }
        })
        .collect()
}

/// Shiffman & Spencer (1945): slamming coefficient `C = F / (rho V^2 pi R^2 / 2)` of a rigid
/// sphere entering water vertically at constant speed V, against the penetration `h/R`.
pub fn shiffman_spencer_slam() -> Vec<(f64, f64)> {
    pairs(SHIFFMAN_SPENCER)
}

/// Martin & Moyce (1952), n^2 = 2: surge front `Z = x/a` against `T = t sqrt(2 g / a)`.
pub fn martin_moyce_surge_front() -> Vec<(f64, f64)> {
    pairs(MARTIN_MOYCE_SURGE)
}

/// Martin & Moyce (1952), n^2 = 2: residual column height at the wall `H = h/(2a)` against
/// `tau = t sqrt(g / a)`.
pub fn martin_moyce_column_height() -> Vec<(f64, f64)> {
    pairs(MARTIN_MOYCE_HEIGHT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_are_read_whole() {
        assert_eq!(shiffman_spencer_slam().len(), 12);
        assert_eq!(martin_moyce_surge_front().len(), 15);
        assert_eq!(martin_moyce_column_height().len(), 11);
        assert_eq!(martin_moyce_surge_front()[0], (0.41, 1.11));
    }
}
