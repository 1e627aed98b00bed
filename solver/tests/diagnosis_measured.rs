//! The seed's own measurements (`data/measured/seed-table7.csv`): the nine conditions of
//! Table 7 with their uncertainties, and the outcomes under the reading its header states.
use ricochet_solver::diagnosis::MeasuredData;
use ricochet_solver::metrics::Outcome;

#[test]
fn seed_table7_is_the_papers_matrix() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/measured/seed-table7.csv");
    let data = MeasuredData::from_path(&path).unwrap();
    assert_eq!(data.impacts.len(), 9);
    // Table 7: (beta, V_L, V_M, V_H).
    let table = [
        (20.0, [16.83, 20.70, 28.20]),
        (30.0, [12.70, 20.70, 38.90]),
        (40.0, [14.28, 16.20, 35.70]),
    ];
    let text = std::fs::read_to_string(&path).unwrap();
    for needed in [
        "Table 7",
        "+-3%",
        "diagonal",
        "OUR READING",
        "OUR ASSUMPTION",
        "+-20 %",
        "+-60 %",
    ] {
        assert!(text.contains(needed), "the header lacks `{needed}`");
    }
    for (column, (beta, speeds)) in table.iter().enumerate() {
        for (row, v0) in speeds.iter().enumerate() {
            let m = data
                .impacts
                .iter()
                .find(|m| m.beta == *beta && m.v0 == *v0)
                .unwrap_or_else(|| panic!("no impact at {v0} m/s, {beta} deg"));
            assert!((m.v0_sigma() / m.v0 - 0.03).abs() < 1e-4, "v0_sigma is 3 % of V0");
            assert_eq!(m.beta_sigma(), 1.0);
            // Transitional on the diagonal, skip with more speed at a shallower angle, sink
            // with less speed at a steeper one.
            let want = match row.cmp(&column) {
                std::cmp::Ordering::Equal => Outcome::Transitional,
                std::cmp::Ordering::Greater => Outcome::Skip,
                std::cmp::Ordering::Less => Outcome::Sink,
            };
            assert_eq!(m.outcome, Some(want), "{v0} m/s, {beta} deg");
            assert!(m.values.iter().all(Option::is_none), "no continuous value is recorded");
        }
    }
}
