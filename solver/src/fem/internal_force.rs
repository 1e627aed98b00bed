//! The element loop: deformation, stress, nodal forces, energies and stable step of every
//! element, in parallel over fixed chunks of elements, then gathered per node in a fixed
//! order. Each element writes only its own slots, and each node sums its element
//! contributions in ascending element order, so the result does not depend on the number of
//! threads.
//!
//! Per element e with current nodes x_a (total Lagrangian; the one-point element below, the
//! selective-reduced one in [`super::formulation`] and `element_selective_reduced`):
//!
//! * F = sum_a x_a (x) b0_a; J = det F must be positive, and so must every corner Jacobian
//!   (relative to its reference value) when corner checks are on;
//! * Kirchhoff stress tau from the viscoelastic law with the element's Prony variables
//!   (the Maxwell branches live in the reference frame, so a spinning element is objective);
//!   first Piola-Kirchhoff P = tau F^-T;
//! * nodal forces f_a = -V0 P b0_a plus the hourglass forces and, on elements with a corner
//!   volume ratio below its threshold, the distortion control ([`super::distortion`]);
//! * stored energy V0 W(F, h) (long-term spring and branches), hourglass energy, and the
//!   stress work V0 integral P : dF by the trapezoidal rule over the step;
//! * an upper bound of the element's highest frequency with lumped mass (the assembled
//!   mesh's highest frequency is below the largest element one),
//!   omega^2 <= [V0 (K + 4/3 G0) max(1, J^2) sum_a |F^-T b0_a|^2 + k lambda_max(Gamma
//!   Gamma^T) + k_dc] / (rho min_a integral N_a dV), k_dc the distortion control's bound (zero
//!   unless engaged); the first term follows from
//!   lambda_max(V B^T C B) <= V (lambda + 2 mu) |B|^2 and is attained by the breathing mode of
//!   a cube (dt = h / (sqrt 3 c)) as nu -> 1/2, the second is the hourglass stiffness.
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::distortion::add_distortion_forces;
use super::element::{ElementGeometry, deformation_gradient};
use super::hourglass::add_hourglass_forces;
use crate::material::{Elastomer, PronyStepCoefficients};
use crate::mesh::quality::corner_jacobians;

/// One material layer of a solid: the material, this step's Prony coefficients and the
/// moduli the kernel reads.
#[derive(Debug, Clone)]
pub(crate) struct Layer {
    pub material: Elastomer,
    pub coefficients: PronyStepCoefficients,
    /// K + 4/3 G0 (Pa).
    pub wave_modulus: f64,
    /// Bulk modulus K (Pa), also the distortion control's stiffness.
    pub bulk_modulus: f64,
}

impl Layer {
    pub(crate) fn new(material: Elastomer) -> Self {
        let model = &material.model;
        let k = model.bulk_modulus();
        let g0 = model.instantaneous_shear_modulus();
        Self {
            coefficients: model.prony.step_coefficients(0.0),
            wave_modulus: k + 4.0 / 3.0 * g0,
            bulk_modulus: k,
            material,
        }
    }
}

/// Elements per parallel chunk.
pub(crate) const CHUNK: usize = 64;
/// Values of `ElementBuffers::history` per element: F (9), P (9), tau (6, Voigt), then for
/// the selective-reduced element the nodes (24, m) and element forces (24, N) of the last
/// evaluation, for its stress work.
pub(crate) const HISTORY: usize = 72;
/// Values of `ElementBuffers::scalars` per element.
pub(crate) const SCALARS: usize = 5;
/// Scalar slots.
pub(crate) const S_STORED: usize = 0;
pub(crate) const S_HOURGLASS: usize = 1;
pub(crate) const S_WORK: usize = 2;
pub(crate) const S_JACOBIAN: usize = 3;
pub(crate) const S_OMEGA2: usize = 4;

/// Per-element buffers kept between steps.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ElementBuffers {
    /// Nodal forces of each element on its nodes, 24 per element (N).
    pub force: Vec<f64>,
    /// F and P of the last evaluation (row-major) and tau (Voigt xx yy zz yz xz xy, Pa).
    pub history: Vec<f64>,
    /// Stored energy (J), hourglass energy (J), cumulative stress work (J), jacobian ratio,
    /// omega^2 bound (1/s^2).
    pub scalars: Vec<f64>,
    /// Prony internal variables, `state_len` per element.
    pub viscous: Vec<f64>,
    /// Values of `viscous` per element.
    pub state_len: usize,
}

impl ElementBuffers {
    pub(crate) fn new(elements: usize, state_len: usize) -> Self {
        let mut history = vec![0.0; HISTORY * elements];
        for h in history.chunks_exact_mut(HISTORY) {
            h[0] = 1.0;
            h[4] = 1.0;
            h[8] = 1.0;
        }
        Self {
            force: vec![0.0; 24 * elements],
            history,
            scalars: vec![0.0; SCALARS * elements],
            viscous: vec![0.0; state_len * elements],
            state_len,
        }
    }
}

/// Everything the element kernel reads.
#[derive(Debug)]
pub(crate) struct ElementKernel<'a> {
    pub geometry: &'a ElementGeometry,
    pub elements: &'a [[usize; 8]],
    /// The material layers, and the layer of each element.
    pub layers: &'a [Layer],
    pub element_layer: &'a [u8],
    /// Hourglass stiffness per element (N/m).
    pub hourglass_stiffness: &'a [f64],
    pub check_corners: bool,
    /// The selective-reduced (mean-dilatation, 2 x 2 x 2) element instead of the one-point one.
    pub selective_reduced: bool,
    /// Distortion control threshold r0, if on.
    pub distortion_threshold: Option<f64>,
}

#[inline]
fn frobenius(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    a.component_mul(b).sum()
}

/// Writes the symmetric Kirchhoff stress `tau` (Pa) into `out` in Voigt order
/// (xx, yy, zz, yz, xz, xy), the history's stress slots.
#[inline]
fn store_voigt(out: &mut [f64], tau: &Matrix3<f64>) {
    out.copy_from_slice(&[
        tau[(0, 0)],
        tau[(1, 1)],
        tau[(2, 2)],
        tau[(1, 2)],
        tau[(0, 2)],
        tau[(0, 1)],
    ]);
}

impl ElementKernel<'_> {
    /// Evaluates every element at the current positions `x, y, z` (m) into `buf`, advancing
    /// the Prony variables with each layer's coefficients.
    pub(crate) fn evaluate(&self, x: &[f64], y: &[f64], z: &[f64], buf: &mut ElementBuffers) {
        let sl = buf.state_len;
        buf.force
            .par_chunks_mut(24 * CHUNK)
            .zip(buf.history.par_chunks_mut(HISTORY * CHUNK))
            .zip(buf.scalars.par_chunks_mut(SCALARS * CHUNK))
            .zip(buf.viscous.par_chunks_mut(sl * CHUNK))
            .enumerate()
            .for_each(|(chunk, (((force, history), scalars), viscous))| {
                let first = chunk * CHUNK;
                let count = force.len() / 24;
                for k in 0..count {
                    let element = if self.selective_reduced {
                        Self::element_selective_reduced
                    } else {
                        Self::element
                    };
                    element(
                        self,
                        first + k,
                        x,
                        y,
                        z,
                        &mut force[24 * k..24 * k + 24],
                        &mut history[HISTORY * k..HISTORY * k + HISTORY],
                        &mut scalars[SCALARS * k..SCALARS * k + SCALARS],
                        &mut viscous[sl * k..sl * k + sl],
                    );
                }
            });
    }

    /// Current coordinates (m) of element `e`'s eight nodes.
    #[inline]
    fn node_coordinates(&self, e: usize, x: &[f64], y: &[f64], z: &[f64]) -> [[f64; 3]; 8] {
        let conn = &self.elements[e];
        std::array::from_fn(|k| {
            let n = conn[k];
            [x[n], y[n], z[n]]
        })
    }

    /// Volume ratios of element `e`'s eight corners, current over reference corner
    /// Jacobian (-), at the node coordinates `xs`; all 1 when neither the corner check nor
    /// the distortion control needs them.
    #[inline]
    fn corner_ratios(&self, e: usize, xs: &[[f64; 3]; 8]) -> [f64; 8] {
        if !(self.check_corners || self.distortion_threshold.is_some()) {
            return [1.0; 8];
        }
        let cj = corner_jacobians(xs);
        let cj0 = &self.geometry.corner_jacobian[8 * e..8 * e + 8];
        std::array::from_fn(|a| cj[a] / cj0[a])
    }

    #[inline]
    fn element(
        &self,
        e: usize,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        force: &mut [f64],
        history: &mut [f64],
        scalars: &mut [f64],
        state: &mut [f64],
    ) {
        let g = self.geometry;
        let layer = &self.layers[self.element_layer[e] as usize];
        let model = &layer.material.model;
        let state = &mut state[..model.state_len()];
        let xs = self.node_coordinates(e, x, y, z);
        let b0 = &g.b0[24 * e..24 * e + 24];
        let f = deformation_gradient(&xs, b0);
        let j = f.determinant();
        let mut ratio = j;
        let corner_ratio = self.corner_ratios(e, &xs);
        if self.check_corners {
            for r in corner_ratio {
                ratio = ratio.min(r);
            }
        }
        scalars[S_JACOBIAN] = ratio;
        // A NaN must stop here too.
        if ratio.is_nan() || ratio <= 0.0 {
            force.fill(0.0);
            return;
        }
        let tau = model.kirchhoff_update(&f, &layer.coefficients, state);
        let f_inv = f.try_inverse().unwrap_or_else(Matrix3::zeros);
        let p = tau * f_inv.transpose();
        let v0 = g.volume[e];
        for a in 0..8 {
            let fa = p * Vector3::new(b0[3 * a], b0[3 * a + 1], b0[3 * a + 2]) * (-v0);
            force[3 * a] = fa[0];
            force[3 * a + 1] = fa[1];
            force[3 * a + 2] = fa[2];
        }
        let k = self.hourglass_stiffness[e];
        let mut e_hg = add_hourglass_forces(&xs, &g.gamma[32 * e..32 * e + 32], k, force);
        let mut k_dc = 0.0;
        if let Some(r0) = self.distortion_threshold {
            let cj0 = &g.corner_jacobian[8 * e..8 * e + 8];
            let (e_dc, kd) = add_distortion_forces(&xs, &corner_ratio, cj0, v0 * layer.bulk_modulus / 8.0, r0, force);
            e_hg += e_dc;
            k_dc = kd;
        }
        // Stress work by the trapezoidal rule, then the new history.
        let f_prev = Matrix3::from_row_slice(&history[0..9]);
        let p_prev = Matrix3::from_row_slice(&history[9..18]);
        let dw = 0.5 * v0 * frobenius(&(p_prev + p), &(f - f_prev));
        for r in 0..3 {
            for c in 0..3 {
                history[3 * r + c] = f[(r, c)];
                history[9 + 3 * r + c] = p[(r, c)];
            }
        }
        store_voigt(&mut history[18..24], &tau);
        scalars[S_STORED] = v0 * model.stored_energy(&f, state);
        scalars[S_HOURGLASS] = e_hg;
        scalars[S_WORK] += dw;
        // Stable-step bound: sum_a |F^-T b0_a|^2 = tr(C^-1 M0).
        let m = &g.gradient_gram[6 * e..6 * e + 6];
        let m0 = Matrix3::new(m[0], m[5], m[4], m[5], m[1], m[3], m[4], m[3], m[2]);
        let c_inv = f_inv * f_inv.transpose();
        let grad2 = frobenius(&c_inv, &m0);
        let stiffness = v0 * layer.wave_modulus * j.max(1.0).powi(2) * grad2 + k * g.hourglass_gram_max[e] + k_dc;
        scalars[S_OMEGA2] = stiffness / (layer.material.density * g.min_nodal_volume[e]);
    }

    /// The selective-reduced element ([`super::formulation`]): deviatoric response at the 8
    /// Gauss points, volumetric response from the element's mean dilatation.
    #[inline]
    fn element_selective_reduced(
        &self,
        e: usize,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        force: &mut [f64],
        history: &mut [f64],
        scalars: &mut [f64],
        state: &mut [f64],
    ) {
        let g = self.geometry;
        let layer = &self.layers[self.element_layer[e] as usize];
        let model = &layer.material.model;
        let state = &mut state[..8 * model.state_len()];
        let xs = self.node_coordinates(e, x, y, z);
        let grads = &g.point_gradients[192 * e..192 * e + 192];
        let vols = &g.point_volume[8 * e..8 * e + 8];
        let v0 = g.volume[e];
        // Point deformation gradients; current volume v = sum_g V0_g J_g (exact).
        let mut fs = [Matrix3::zeros(); 8];
        let mut js = [0.0; 8];
        let mut ratio = f64::INFINITY;
        let mut volume = 0.0;
        for p in 0..8 {
            fs[p] = deformation_gradient(&xs, &grads[24 * p..24 * p + 24]);
            js[p] = fs[p].determinant();
            ratio = ratio.min(js[p]);
            volume += vols[p] * js[p];
        }
        let j_bar = volume / v0;
        ratio = ratio.min(j_bar);
        let corner_ratio = self.corner_ratios(e, &xs);
        if self.check_corners {
            for r in corner_ratio {
                ratio = ratio.min(r);
            }
        }
        scalars[S_JACOBIAN] = ratio;
        if ratio.is_nan() || ratio <= 0.0 {
            force.fill(0.0);
            return;
        }
        let kb = layer.bulk_modulus;
        // Kirchhoff pressure of the mean dilatation, J U'(J) with U = K/2 (J - 1)^2.
        let tau_vol_bar = kb * j_bar * (j_bar - 1.0);
        let sl = state.len() / 8;
        force.fill(0.0);
        let mut tau_mean = Matrix3::zeros();
        let mut stored = 0.5 * kb * (j_bar - 1.0) * (j_bar - 1.0) * v0;
        let mut stiffness = 0.0;
        for p in 0..8 {
            let (f, jp) = (&fs[p], js[p]);
            let st = &mut state[sl * p..sl * p + sl];
            // The law's volumetric part at the point is replaced by the mean one, scaled by
            // J_g / J_bar so that sum_g V0_g tau_vol F^-T B = U'(J_bar) dv/dx.
            let tau_vol_point = kb * jp * (jp - 1.0);
            let tau = model.kirchhoff_update(f, &layer.coefficients, st)
                + Matrix3::identity() * (jp / j_bar * tau_vol_bar - tau_vol_point);
            stored += vols[p] * (model.stored_energy(f, st) - 0.5 * kb * (jp - 1.0) * (jp - 1.0));
            let f_inv_t = f.try_inverse().unwrap_or_else(Matrix3::zeros).transpose();
            let b = &grads[24 * p..24 * p + 24];
            let mut grad2 = 0.0;
            for a in 0..8 {
                let ba = f_inv_t * Vector3::new(b[3 * a], b[3 * a + 1], b[3 * a + 2]);
                grad2 += ba.norm_squared();
                let fa = tau * ba * (-vols[p]);
                force[3 * a] += fa[0];
                force[3 * a + 1] += fa[1];
                force[3 * a + 2] += fa[2];
            }
            // 2 |dev tau|: the stiffening of the isochoric tangent and the geometric
            // stiffness at large stretch (both of order |dev tau| for the hyperelastic laws).
            let dev_norm = (tau - Matrix3::identity() * (tau.trace() / 3.0)).norm();
            stiffness += vols[p] * (layer.wave_modulus * jp.max(1.0).powi(2) + 2.0 * dev_norm) * grad2;
            tau_mean += tau * (vols[p] / v0);
        }
        // Stress work -1/2 (f_prev + f) . (x - x_prev), then the new history.
        let mut dw = 0.0;
        for a in 0..8 {
            for i in 0..3 {
                let k = 3 * a + i;
                dw -= 0.5 * (history[48 + k] + force[k]) * (xs[a][i] - history[24 + k]);
                history[24 + k] = xs[a][i];
                history[48 + k] = force[k];
            }
        }
        // The distortion control is a potential of its own, outside the stress work.
        let mut e_dc = 0.0;
        if let Some(r0) = self.distortion_threshold {
            let cj0 = &g.corner_jacobian[8 * e..8 * e + 8];
            let (en, kd) = add_distortion_forces(&xs, &corner_ratio, cj0, v0 * kb / 8.0, r0, force);
            e_dc = en;
            stiffness += kd;
        }
        let f_mean = deformation_gradient(&xs, &g.b0[24 * e..24 * e + 24]);
        for r in 0..3 {
            for c in 0..3 {
                history[3 * r + c] = f_mean[(r, c)];
            }
        }
        store_voigt(&mut history[18..24], &tau_mean);
        scalars[S_STORED] = stored;
        scalars[S_HOURGLASS] = e_dc;
        scalars[S_WORK] += dw;
        scalars[S_OMEGA2] = stiffness / (layer.material.density * g.min_nodal_volume[e]);
    }
}

/// Node -> element-slot adjacency: for node n, `slot[ptr[n]..ptr[n + 1]]` are the offsets
/// `24 e + 3 a` of its entries in `ElementBuffers::force`, in ascending element order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NodeAdjacency {
    pub ptr: Vec<usize>,
    pub slot: Vec<usize>,
}

impl NodeAdjacency {
    pub(crate) fn new(nodes: usize, elements: &[[usize; 8]]) -> Self {
        let mut count = vec![0usize; nodes + 1];
        for conn in elements {
            for &n in conn {
                count[n + 1] += 1;
            }
        }
        for n in 0..nodes {
            count[n + 1] += count[n];
        }
        let ptr = count.clone();
        let mut fill = count;
        let mut slot = vec![0; 8 * elements.len()];
        for (e, conn) in elements.iter().enumerate() {
            for (a, &n) in conn.iter().enumerate() {
                slot[fill[n]] = 24 * e + 3 * a;
                fill[n] += 1;
            }
        }
        Self { ptr, slot }
    }

    /// Sums the element forces `force` into the nodal arrays (N), in parallel over nodes.
    pub(crate) fn gather(&self, force: &[f64], fx: &mut [f64], fy: &mut [f64], fz: &mut [f64]) {
        fx.par_iter_mut()
            .zip(fy.par_iter_mut())
            .zip(fz.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .for_each(|(n, ((gx, gy), gz))| {
                let (mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0);
                for &s in &self.slot[self.ptr[n]..self.ptr[n + 1]] {
                    sx += force[s];
                    sy += force[s + 1];
                    sz += force[s + 2];
                }
                *gx = sx;
                *gy = sy;
                *gz = sz;
            });
    }
}
