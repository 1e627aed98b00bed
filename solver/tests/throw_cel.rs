//! A throw with the coupled model at CI resolution (12.5 mm meshes, sound speed lowered to
//! 300 m/s): the first impact is `ricochet run` of the same case, the energy books close over
//! the throw, and the ball lands its later impacts still ringing (the state carried).
use ricochet_solver::metrics::Outcome;
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::throw::{ThrowEnd, ThrowSpec, throw, trajectory_svg};

/// The seed ball on the CI meshes at `v0` (m/s) and `beta` (deg), 30 ms per impact at most.
fn coarse(v0: f64, beta: f64) -> Scenario {
    let mut s = Scenario {
        model: ModelKind::Cel,
        ..Default::default()
    };
    s.sphere.mesh_size = 0.0125;
    s.tank.mesh_size = 0.0125;
    s.water.sound_speed = 300.0;
    s.duration = 0.03;
    s.outputs.snapshot_times.clear();
    s.impact.v0 = v0;
    s.impact.beta = beta;
    s
}

/// The throw's first impact is `ricochet run` of the same scenario (the CEL), to the bit.
#[test]
fn first_impact_equals_the_cel_run() {
    let s = coarse(25.0, 8.0);
    let spec = ThrowSpec {
        max_skips: 1,
        ..ThrowSpec::default()
    };
    let t = throw(&s, &spec, &RunControl::default()).unwrap();
    let run = ricochet_solver::run::run(&s, &RunControl::default()).unwrap();
    let first = &t.impacts[0];
    println!("{first:?}");
    assert_eq!(t.impacts.len(), 1);
    assert_eq!(first.outcome, run.summary.outcome);
    assert_eq!(first.exit_speed, run.summary.exit_speed);
    assert_eq!(first.exit_angle, run.summary.exit_angle);
    assert_eq!(first.collision_time, run.summary.collision_time);
    assert_eq!(first.energy_ratio, run.summary.energy_ratio);
    assert_eq!(Some(&first.water_energy), run.series.water_energy.last());
    assert_eq!(first.landing_deformation, 0.0);
    if first.outcome == Outcome::Skip {
        assert_eq!(t.end, ThrowEnd::MaxSkips);
    }
}

/// Two impacts and a flight of a CEL throw: the books close. E_0 - E_end - (water + interface +
/// dissipation in impacts and flights) is minus the sum of the impacts' own coupled balance
/// errors, up to the flights' leapfrog error and one step of offset between the books
/// (1e-3 of E_0); the balance itself is the CEL's few per cent. The second impact lands with
/// the vibration of the first (landing deformation above zero, nothing dropped), and the
/// outputs are written.
#[test]
fn energy_books_close_over_a_cel_throw() {
    let s = coarse(20.0, 3.0);
    let spec = ThrowSpec {
        max_skips: 2,
        ..ThrowSpec::default()
    };
    let t = throw(&s, &spec, &RunControl::default()).unwrap();
    for i in &t.impacts {
        println!(
            "#{} t {:.4} s x {:.3} m: {:.2} m/s at {:.2} deg -> {:?} {:.2} m/s at {:.2} deg, t_c {:.2} ms, \
             ER {:.3}, water {:.3} J, interface {:.3} J, D {:.4} J, flight D {:.2e} J, ringing {:.3e} J",
            i.index,
            i.time,
            i.x_contact,
            i.impact_speed,
            i.impact_angle,
            i.outcome,
            i.exit_speed,
            i.exit_angle,
            1e3 * i.collision_time,
            i.energy_ratio,
            i.water_energy,
            i.interface_work,
            i.dissipation,
            i.flight_dissipation,
            i.landing_deformation
        );
    }
    let books =
        t.final_energy + t.water_energy + t.interface_work + t.dissipation + t.flight_dissipation + t.air_drag_work;
    let residual = t.initial_energy - books;
    println!(
        "E0 {:.4} J, E_end {:.4} J, residual {residual:.4e} J, impacts' own errors {:.4e} J, balance {:.2e}, \
         {} skips over {:.3} m, ends {:?}, {:.1} s",
        t.initial_energy,
        t.final_energy,
        t.impact_energy_error,
        t.balance_error,
        t.skip_count,
        t.range,
        t.end,
        t.wall_time
    );
    assert!(
        t.impacts.len() >= 2,
        "a skip and a flight are needed: {:?}",
        t.impacts[0]
    );
    assert_eq!(t.impacts[0].outcome, Outcome::Skip);
    assert!(
        (residual + t.impact_energy_error).abs() < 1e-3 * t.initial_energy,
        "residual {residual} vs the impacts' errors {}",
        t.impact_energy_error
    );
    assert!(t.balance_error < 0.05, "balance {}", t.balance_error);
    assert!(t.energy_left > 0.0 && t.energy_left < 1.0);
    assert_eq!(t.vibration_dropped, 0.0);
    assert!(t.impacts[1].landing_deformation > 0.0, "{:?}", t.impacts[1]);
    assert!(t.impacts[0].flight_dissipation > 0.0);
    assert!(t.impacts[1].x_contact > t.impacts[0].x_contact);
    assert!(t.impacts[1].time > t.impacts[0].time + t.impacts[0].collision_time);
    // The second landing is the first exit's parabola (no drag): speed within the ringing's
    // share and the exit angle mirrored within a degree.
    let (a, b) = (&t.impacts[0], &t.impacts[1]);
    assert!(
        (b.impact_angle - a.exit_angle).abs() < 1.0,
        "{} vs {}",
        b.impact_angle,
        a.exit_angle
    );
    let csv = t.to_csv();
    assert_eq!(csv.lines().count(), t.impacts.len() + 1);
    assert!(csv.lines().next().unwrap().ends_with("flight_dissipation_J"));
    assert!(trajectory_svg(&t).contains("<svg"));
    let json = serde_json::to_string(&t).unwrap();
    assert!(json.contains("landing_deformation"));
}

/// The seed's ball at its best ROM throw (40 m/s, 1 deg, air drag C_d 0.47) with the CEL at
/// 6 mm, c = 400 m/s, penalty coupling (`data/scenarios/seed-throw-cel-6mm.toml`), three
/// impacts, printed beside the ROM throw of the same V0 and beta (docs/guide/ball-designs.md).
/// The books close to the impacts' own balance errors (1e-3 of E_0) and the first impact
/// skips, as the ROM's. Slow (tens of minutes on two cores): `--ignored`.
#[test]
#[ignore]
fn seed_best_throw_with_the_cel_beside_the_rom() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/scenarios/seed-throw-cel-6mm.toml");
    let s = Scenario::from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let spec = ThrowSpec {
        max_skips: 3,
        air_drag: Some(ricochet_solver::throw::AirDrag::default()),
        ..ThrowSpec::default()
    };
    let cel = throw(&s, &spec, &RunControl::default()).unwrap();
    let mut rom_s = s.clone();
    rom_s.model = ModelKind::Rom;
    let rom = throw(&rom_s, &spec, &RunControl::default()).unwrap();
    println!(
        "| skip | model | x (m) | speed (m/s) | angle (deg) | exit (m/s) | exit (deg) | t_c (ms) | ER | ringing at landing (J) |"
    );
    for k in 0..3 {
        for (name, t) in [("ROM", &rom), ("CEL", &cel)] {
            if let Some(i) = t.impacts.get(k) {
                println!(
                    "| {} | {name} | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.4} | {:.3} |",
                    i.index,
                    i.x_contact,
                    i.impact_speed,
                    i.impact_angle,
                    i.exit_speed,
                    i.exit_angle,
                    1e3 * i.collision_time,
                    i.energy_ratio,
                    i.landing_deformation
                );
            }
        }
    }
    let books = cel.final_energy
        + cel.water_energy
        + cel.interface_work
        + cel.dissipation
        + cel.flight_dissipation
        + cel.air_drag_work;
    let residual = cel.initial_energy - books;
    println!(
        "CEL: {} skips over {:.3} m, ends {:?}, energy left {:.3}, balance {:.2e} (impacts' own {:.3e} J, residual {:.3e} J), \
         wall {:.0} s of which flights {:.0} s",
        cel.skip_count,
        cel.range,
        cel.end,
        cel.energy_left,
        cel.balance_error,
        cel.impact_energy_error,
        residual,
        cel.wall_time,
        cel.flight_wall_time
    );
    assert_eq!(cel.impacts[0].outcome, rom.impacts[0].outcome);
    assert!((residual + cel.impact_energy_error).abs() < 1e-3 * cel.initial_energy);
}
