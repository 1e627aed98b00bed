//! Lumped mass.
//!
//! Row-sum lumping: m_a = rho sum_e integral N_a dV (kg). It gives the exact mass and the
//! exact first moment of the mesh (sum_a m_a X_a = rho integral X dV, since sum_a N_a X_a = X),
//! so the centre of mass of the lumped body is that of the meshed solid.
use super::element::ElementGeometry;

/// Lumped nodal masses (kg) for `nodes` nodes, connectivity `elements`, nodal volumes of
/// `geometry` and density `density` (kg/m^3).
pub fn lumped_masses(nodes: usize, elements: &[[usize; 8]], geometry: &ElementGeometry, density: f64) -> Vec<f64> {
    let mut m = vec![0.0; nodes];
    for (e, conn) in elements.iter().enumerate() {
        for (a, &n) in conn.iter().enumerate() {
            m[n] += density * geometry.nodal_volume[8 * e + a];
        }
    }
    m
}

/// Lumped nodal masses (kg) of a solid of several layers: element e has the density
/// `densities[element_layer[e]]` (kg/m^3). Equal to [`lumped_masses`] for one layer.
pub fn lumped_masses_layered(
    nodes: usize,
    elements: &[[usize; 8]],
    geometry: &ElementGeometry,
    densities: &[f64],
    element_layer: &[u8],
) -> Vec<f64> {
    let mut m = vec![0.0; nodes];
    for (e, conn) in elements.iter().enumerate() {
        let density = densities[element_layer[e] as usize];
        for (a, &n) in conn.iter().enumerate() {
            m[n] += density * geometry.nodal_volume[8 * e + a];
        }
    }
    m
}
