use super::*;

#[test]
fn defaults_are_the_seed_case_and_valid() {
    let s = Scenario::default();
    s.validate().unwrap();
    assert!(
        (s.sphere.mass() - 0.0721).abs() < 5e-4,
        "seed mass 72.1 g, got {}",
        s.sphere.mass()
    );
    let e = s.sphere.elastomer();
    assert!((e.model.long_term_shear_modulus() - 89_170.0).abs() < 1e-6);
}

#[test]
fn unknown_and_out_of_range_fields_are_named() {
    let err = Scenario::from_json_str(r#"{"impact": {"v00": 3}}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("impact.v00"), "{err}");
    let err = Scenario::from_json_str(r#"{"impact": {"v0": -3}}"#).unwrap_err();
    assert_eq!(err.field(), Some("impact.v0"));
    let err = Scenario::from_toml_str("[sphere]\nradius = \"big\"\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("radius"), "{err}");
    let err = Scenario::from_json_str(r#"{"water": {"sound_speed": 100}, "impact": {"v0": 20}}"#).unwrap_err();
    assert_eq!(err.field(), Some("water.sound_speed"));
}

/// The coupling's numerical choices are scenario fields, range-checked with the field named.
#[test]
fn coupling_numerics_are_range_checked() {
    let ok = Scenario::from_toml_str("[coupling]\nsplit_stencil = false\nsample_offset = -0.1\n").unwrap();
    assert!(!ok.coupling.split_stencil);
    for (body, field) in [
        (r#"{"coupling": {"wet_on": 0.2, "wet_off": 0.3}}"#, "coupling.wet_off"),
        (r#"{"coupling": {"wet_on": 1.5}}"#, "coupling.wet_on"),
        (r#"{"coupling": {"sample_offset": -2}}"#, "coupling.sample_offset"),
    ] {
        let err = Scenario::from_json_str(body).unwrap_err();
        assert_eq!(err.field(), Some(field), "{body}");
    }
}

#[test]
fn toml_and_json_round_trip() {
    let mut s = Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    };
    s.sphere.law = LawSpec::Ogden { alpha: 2.8156 };
    s.coupling.friction = Friction::Coulomb { mu: 0.2 };
    s.extensions.push(Extension::FastRelaxation { g: 0.3, tau: 2e-3 });
    let toml_text = toml::to_string(&s).unwrap();
    assert_eq!(Scenario::from_toml_str(&toml_text).unwrap(), s);
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(Scenario::from_json_str(&json).unwrap(), s);
    assert_eq!(s.input_hash(), Scenario::from_json_str(&json).unwrap().input_hash());
    let mut t = s.clone();
    t.impact.v0 += 1e-9;
    assert_ne!(s.input_hash(), t.input_hash());
}

#[test]
fn overrides_merge_deeply() {
    let s = Scenario::from_overrides(
        &serde_json::json!({"impact": {"beta": 30.0}, "sphere": {"law": {"kind": "ogden", "alpha": 3.0}}}),
    )
    .unwrap();
    assert_eq!(s.impact.beta, 30.0);
    assert_eq!(s.impact.v0, 16.83);
    assert_eq!(s.sphere.law, LawSpec::Ogden { alpha: 3.0 });
}

#[test]
fn extensions_parse_validate_and_apply() {
    let e = Extension::parse("fast_relaxation:g=0.3,tau=0.002").unwrap();
    assert_eq!(e, Extension::FastRelaxation { g: 0.3, tau: 0.002 });
    assert!(
        Extension::parse("fast_relaxation:g=0.3")
            .unwrap_err()
            .reason
            .contains("tau")
    );
    assert!(
        Extension::parse("nonsense:x=1")
            .unwrap_err()
            .reason
            .contains("unknown extension")
    );
    assert!(
        Extension::parse("impact_speed_bias:scale=2")
            .unwrap_err()
            .reason
            .contains("impact_speed_bias.scale")
    );
    let mut s = Scenario::default();
    let g_inf = s.sphere.elastomer().model.long_term_shear_modulus();
    s.extensions = vec![
        e,
        Extension::ImpactSpeedBias { scale: 1.03 },
        Extension::StrainStiffening { alpha: 4.0 },
    ];
    let eff = s.effective();
    assert!(eff.extensions.is_empty());
    assert!((eff.impact.v0 - 16.83 / 1.03).abs() < 1e-12);
    assert_eq!(eff.sphere.prony.terms.len(), 4);
    // The long-term modulus is kept, the instantaneous one rises.
    let m = eff.sphere.elastomer().model;
    assert!((m.long_term_shear_modulus() - g_inf).abs() < 1e-6 * g_inf);
    assert!(m.instantaneous_shear_modulus() > s.sphere.elastomer().model.instantaneous_shear_modulus());
    // g(t) of the extended series at t >> 2 ms equals (1 - g) times the old one's share.
    assert_eq!(eff.sphere.law, LawSpec::Ogden { alpha: 4.0 });
}

/// The coupling switches: `cut_cell_coupling` and `penalty_coupling` parse without
/// parameters, set the coupling kind (nothing else), and a switch on one coupling's base is
/// the other coupling's base as run.
#[test]
fn coupling_switches_set_the_kind_both_ways() {
    for (text, kind) in [
        ("cut_cell_coupling", CouplingKind::CutCell),
        ("penalty_coupling", CouplingKind::Penalty),
    ] {
        let e = Extension::parse(text).unwrap();
        assert_eq!(e.name(), text);
        assert!(e.parameters().is_empty());
        assert_eq!(Extension::from_parameters(text, &[]), Some(e));
        assert!(
            Extension::parse(&format!("{text}:x=1"))
                .unwrap_err()
                .reason
                .contains("has no parameter")
        );
        for from in [CouplingKind::Penalty, CouplingKind::CutCell] {
            let mut s = Scenario::default();
            s.coupling.kind = from;
            let mut target = s.clone();
            target.coupling.kind = kind;
            s.extensions = vec![e];
            assert_eq!(s.effective(), target, "{text} on {from:?}");
        }
    }
    // The penalty switch on a cut-cell base runs the default (penalty) scenario: one input hash.
    let mut cut = Scenario::default();
    cut.coupling.kind = CouplingKind::CutCell;
    cut.extensions = vec![Extension::PenaltyCoupling];
    assert_eq!(cut.effective().input_hash(), Scenario::default().input_hash());
    // In a scenario file.
    let s = Scenario::from_toml_str("[coupling]\nkind = \"cut-cell\"\n\n[[extensions]]\nname = \"penalty_coupling\"\n")
        .unwrap();
    assert_eq!(s.extensions, vec![Extension::PenaltyCoupling]);
    assert_eq!(s.effective().coupling.kind, CouplingKind::Penalty);
    // The two base scenarios of the CEL diagnosis of the seed's outcomes differ only in the
    // coupling: each one's switch runs the other (so a queue reuses one's runs in the other).
    let penalty = Scenario::from_toml_str(include_str!("../../../sweeps/diagnosis/cel-penalty-6mm.toml")).unwrap();
    let cut = Scenario::from_toml_str(include_str!("../../../sweeps/diagnosis/cel-cut-6mm.toml")).unwrap();
    assert_eq!(
        (penalty.model, penalty.water.sound_speed, penalty.duration),
        (ModelKind::Cel, 400.0, 0.035)
    );
    assert_eq!(penalty.coupling.kind, CouplingKind::Penalty);
    assert_eq!(cut.coupling.kind, CouplingKind::CutCell);
    let mut switched = penalty.clone();
    switched.extensions = vec![Extension::CutCellCoupling];
    assert_eq!(switched.effective().input_hash(), cut.input_hash());
    let mut back = cut.clone();
    back.extensions = vec![Extension::PenaltyCoupling];
    assert_eq!(back.effective().input_hash(), penalty.input_hash());
}

/// `outputs.outcome_observation_delay`: default 10 ms (also for a file without it), in the
/// input hash, round-trips, and a non-positive value is rejected naming the field.
#[test]
fn outcome_observation_delay_field() {
    let s = Scenario::default();
    assert_eq!(s.outputs.outcome_observation_delay, 0.010);
    assert_eq!(
        Scenario::from_toml_str("[outputs]\nvtk = false\n")
            .unwrap()
            .outputs
            .outcome_observation_delay,
        0.010
    );
    let t = Scenario::from_json_str(r#"{"outputs": {"outcome_observation_delay": 0.02}}"#).unwrap();
    assert_eq!(t.outputs.outcome_observation_delay, 0.02);
    assert_ne!(s.input_hash(), t.input_hash());
    assert_eq!(Scenario::from_toml_str(&toml::to_string(&t).unwrap()).unwrap(), t);
    for bad in ["0", "-0.01"] {
        let err =
            Scenario::from_json_str(&format!(r#"{{"outputs": {{"outcome_observation_delay": {bad}}}}}"#)).unwrap_err();
        assert_eq!(err.field(), Some("outputs.outcome_observation_delay"), "{bad}");
    }
}

/// A short run that does not list its snapshots keeps the default ones that fit; a listed
/// time after the end is still an error naming it.
#[test]
fn default_snapshots_after_a_short_duration_are_dropped() {
    let s = Scenario::from_toml_str("duration = 0.008\n").unwrap();
    assert_eq!(s.outputs.snapshot_times, vec![0.0025, 0.005, 0.0075]);
    let s = Scenario::from_json_str(r#"{"duration": 0.006}"#).unwrap();
    assert_eq!(s.outputs.snapshot_times, vec![0.0025, 0.005]);
    let err = Scenario::from_toml_str("duration = 0.008\n[outputs]\nsnapshot_times = [0.005, 0.01]\n").unwrap_err();
    assert_eq!(err.field(), Some("outputs.snapshot_times[1]"));
    let err = Scenario::from_json_str(r#"{"duration": 0.008, "outputs": {"snapshot_times": [0.02]}}"#).unwrap_err();
    assert_eq!(err.field(), Some("outputs.snapshot_times[0]"));
}
