//! The sphere's ParaView files, read back with independent readers: each `.vtu` with the
//! `vtkio` crate's VTK XML parser, the `.pvd` collection with `roxmltree`.
//!
//! A coarse impact (12.5 mm meshes, sound speed 300 m/s, 16.83 m/s at 20 deg, 4 ms) writes
//! snapshots at 0, 2 and 4 ms. Checked: the collection lists the three files in time order
//! with the times the files carry (`TimeValue`), each within one time step after the asked
//! time; every file has the fields by name with their sizes; the displacement is the
//! points' motion from the first snapshot; the von Mises stress is that of the Cauchy
//! tensor written beside it, which is symmetric; the sphere is stress-free at t = 0 and
//! loaded once it has struck; and the strain energy density integrated over the elements'
//! reference volumes is the run's strain energy of the half model at that time.
use std::collections::HashMap;
use std::path::Path;

use ricochet_solver::cel::run_detailed;
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::Scenario;
use vtkio::model::{Attribute, DataSet, Piece, VertexNumbers};

struct Snapshot {
    points: Vec<f64>,
    connectivity: Vec<usize>,
    point: HashMap<String, (usize, Vec<f64>)>,
    cell: HashMap<String, (usize, Vec<f64>)>,
}

fn arrays(attrs: &[Attribute]) -> HashMap<String, (usize, Vec<f64>)> {
    attrs
        .iter()
        .filter_map(|a| match a {
            Attribute::DataArray(d) => Some((
                d.name.clone(),
                (
                    d.elem.num_comp() as usize,
                    d.data.clone().cast_into::<f64>().expect("float data"),
                ),
            )),
            Attribute::Field { .. } => None,
        })
        .collect()
}

fn read_vtu(path: &Path) -> Snapshot {
    let vtk = vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{}: not an unstructured grid", path.display())
    };
    assert_eq!(pieces.len(), 1);
    let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else {
        panic!("an inline piece")
    };
    let connectivity = match piece.cells.cell_verts {
        VertexNumbers::XML { connectivity, offsets } => {
            assert!(offsets.iter().enumerate().all(|(e, &o)| o as usize == 8 * (e + 1)));
            connectivity.into_iter().map(|v| v as usize).collect()
        }
        VertexNumbers::Legacy { .. } => panic!("XML cells expected"),
    };
    Snapshot {
        points: piece.points.cast_into::<f64>().unwrap(),
        connectivity,
        point: arrays(&piece.data.point),
        cell: arrays(&piece.data.cell),
    }
}

/// Volume of a hexahedron (mesh node order) split into six tetrahedra about the 0-6 diagonal.
fn hex_volume(p: &[[f64; 3]; 8]) -> f64 {
    let tet = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]| {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]))
            / 6.0
    };
    let [a, b, c, d, e, f, g, h] = *p;
    (tet(a, b, c, g) + tet(a, c, d, g) + tet(a, d, h, g) + tet(a, h, e, g) + tet(a, e, f, g) + tet(a, f, b, g)).abs()
}

#[test]
fn sphere_vtu_files_and_collection_read_back() {
    let mut s = Scenario::default();
    s.sphere.mesh_size = 0.0125;
    s.tank.mesh_size = 0.0125;
    s.water.sound_speed = 300.0;
    s.duration = 0.004;
    s.outputs.snapshot_times = vec![0.0, 0.002, 0.004];
    s.outputs.vtk = true;
    let dir = tempfile::tempdir().unwrap();
    let report = run_detailed(&s, &RunControl::default(), Some(dir.path())).unwrap();
    let series = &report.report.series;

    let pvd = std::fs::read_to_string(dir.path().join("sphere.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("type"), Some("Collection"));
    let sets: Vec<(f64, String)> = root
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| {
            (
                n.attribute("timestep").unwrap().parse().unwrap(),
                n.attribute("file").unwrap().to_owned(),
            )
        })
        .collect();
    assert_eq!(sets.len(), 3, "{pvd}");
    // The largest step of the run bounds how late a snapshot is written.
    let max_dt = series.time.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    for ((t, file), asked) in sets.iter().zip([0.0, 0.002, 0.004]) {
        assert!(*t >= asked - 1e-12 && *t <= asked + max_dt.max(1e-4), "{t} for {asked}");
        assert!(file.ends_with(".vtu") && dir.path().join(file).exists(), "{file}");
        let text = std::fs::read_to_string(dir.path().join(file)).unwrap();
        let xml = roxmltree::Document::parse(&text).unwrap();
        let time = xml
            .descendants()
            .find(|n| n.attribute("Name") == Some("TimeValue"))
            .and_then(|n| n.text())
            .unwrap()
            .trim()
            .parse::<f64>()
            .unwrap();
        assert_eq!(time, *t, "{file}");
    }

    let snaps: Vec<Snapshot> = sets.iter().map(|(_, f)| read_vtu(&dir.path().join(f))).collect();
    let nn = snaps[0].points.len() / 3;
    let ne = snaps[0].connectivity.len() / 8;
    assert!(nn > 100 && ne > 50, "{nn} nodes, {ne} elements");
    for snap in &snaps {
        for (name, comps) in [("displacement", 3), ("velocity", 3)] {
            let (c, v) = &snap.point[name];
            assert_eq!((*c, v.len()), (comps, comps * nn), "{name}");
        }
        for (name, comps) in [
            ("cauchy_stress", 9),
            ("von_mises_stress", 1),
            ("strain_energy_density", 1),
        ] {
            let (c, v) = &snap.cell[name];
            assert_eq!((*c, v.len()), (comps, comps * ne), "{name}");
        }
        // Displacement: the motion of the points from the first (undeformed) snapshot.
        let u = &snap.point["displacement"].1;
        for k in 0..3 * nn {
            let moved = snap.points[k] - snaps[0].points[k];
            assert!(
                (u[k] - moved).abs() <= 1e-9 + 1e-6 * moved.abs(),
                "node {} axis {}",
                k / 3,
                k % 3
            );
        }
        // von Mises of the symmetric Cauchy tensor.
        let (sigma, vm) = (&snap.cell["cauchy_stress"].1, &snap.cell["von_mises_stress"].1);
        for e in 0..ne {
            let t = &sigma[9 * e..9 * e + 9];
            let scale = t.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            for (a, b) in [(1, 3), (2, 6), (5, 7)] {
                assert!((t[a] - t[b]).abs() <= 1e-9 * scale, "element {e} not symmetric: {t:?}");
            }
            let p = (t[0] + t[4] + t[8]) / 3.0;
            let d = [t[0] - p, t[4] - p, t[8] - p];
            let j2 = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + t[1] * t[1] + t[2] * t[2] + t[5] * t[5];
            assert!((vm[e] - (3.0 * j2).sqrt()).abs() <= 1e-6 * scale, "element {e}");
        }
    }
    let peak = |snap: &Snapshot, name: &str| snap.cell[name].1.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    assert!(peak(&snaps[0], "von_mises_stress") < 1.0, "stressed at rest");
    assert!(peak(&snaps[2], "von_mises_stress") > 1e3, "no stress after the strike");
    assert!(snaps[2].point["displacement"].1.iter().any(|u| u.abs() > 1e-3));

    // Strain energy: the density over the reference volumes is the run's (half model) energy.
    let reference: Vec<[f64; 3]> = (0..nn)
        .map(|a| {
            [
                snaps[0].points[3 * a],
                snaps[0].points[3 * a + 1],
                snaps[0].points[3 * a + 2],
            ]
        })
        .collect();
    for (snap, (t, _)) in snaps.iter().zip(&sets).skip(1) {
        let w = &snap.cell["strain_energy_density"].1;
        let energy: f64 = (0..ne)
            .map(|e| {
                let nodes: [[f64; 3]; 8] = std::array::from_fn(|k| reference[snap.connectivity[8 * e + k]]);
                w[e] * hex_volume(&nodes)
            })
            .sum();
        let i = series
            .time
            .iter()
            .position(|&s| s >= *t - 1e-12)
            .unwrap_or(series.len() - 1);
        let run = 0.5 * series.strain[i];
        assert!(run > 0.0);
        assert!(
            (energy - run).abs() <= 0.05 * run,
            "t = {t}: {energy} J from the file, {run} J in the run (sample at {})",
            series.time[i]
        );
    }
}
