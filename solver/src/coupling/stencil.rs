//! The water a coupling point reads and pushes: a mass-weighted trilinear stencil of wet
//! faces.
//!
//! Why not plain trilinear weights: the water next to the sphere sits outside its surface,
//! and the faces inside it carry little or no water. A force spread with trilinear weights
//! lands partly on those faces; the water model drops what falls on dry faces (and
//! caps what falls on nearly dry ones), so the water would not be held back and would leak
//! through the surface. Here, for each velocity component a (faces normal to axis a), the
//! trilinear weights w_i of the point q are multiplied by the water mass m_i that the
//! momentum pass integrates on face i ([`Fluid::integrated_face_mass`]), keeping only faces
//! with m_i >= m_floor (the water model's floor mass, so nothing is capped or dropped):
//!
//! * the water velocity at q is the momentum-weighted mean u_a = sum w_i m_i u_i / sum w_i m_i
//!   of the water around it;
//! * a force F_a goes to the faces in the shares s_i = w_i m_i / sum w_j m_j, so every face
//!   of the stencil accelerates by F_a w_i / sum w_j m_j, and the power delivered is exactly
//!   F_a u_a (equal and opposite forces then also balance in energy, up to the time
//!   discretisation);
//! * the water mass the component pushes is m_a = sum w_i m_i / max w_i (the mass of the
//!   stencil as seen by its most strongly pushed face), for the penalty's damping and stable
//!   step.
//!
//! The stencil point is q = p + delta n, p on the surface and n the outward normal, with
//! delta = -0.25 cell by default (a quarter of a cell inside the surface; -0.1 with the single
//! spring; why: the `coupling` module docs, "Stencil offset").
//! Along the normal the stencil then reaches the face between the last water cell and the
//! cell cut by the surface, and the one behind it ([`super::CouplingParams::sample_offset`]).
//!
//! The face masses are gathered once per step over a window of cells around the sphere
//! ([`WaterWindow::refresh`]).
use rayon::prelude::*;

use crate::fluid::{Axis, Fluid};

/// One velocity component's stencil.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AxisStencil {
    /// Global face indices (for [`Fluid::velocity`] and [`Fluid::add_face_force`]).
    pub faces: [u32; 8],
    /// Shares s_i of a force (they sum to 1 when `count > 0`).
    pub shares: [f64; 8],
    /// Number of wet faces.
    pub count: u8,
    /// Momentum-weighted water velocity component (m/s).
    pub velocity: f64,
    /// Water mass pushed, sum w m / max w (kg).
    pub mass: f64,
}

/// Lower index and weight along one axis (the fluid's rule: clamped to the node range).
#[inline]
fn axis_weight(s: f64, max: usize) -> (usize, f64) {
    if max == 0 {
        return (0, 0.0);
    }
    let s = if s.is_finite() { s.clamp(0.0, max as f64) } else { 0.0 };
    let i0 = (s.floor() as usize).min(max - 1);
    (i0, s - i0 as f64)
}

/// Integrated face masses over a window of cells around the sphere.
#[derive(Debug, Clone, Default)]
pub struct WaterWindow {
    /// First cell of the window.
    lo: [usize; 3],
    /// Cells in the window.
    n: [usize; 3],
    /// Per axis: face masses >= floor, else 0 (kg), window face layout x fastest.
    mass: [Vec<f64>; 3],
}

impl WaterWindow {
    /// Gathers the wet face masses of the cells overlapping the box [lo, hi] (m) grown by
    /// `margin` cells. Allocates only when the window grows.
    pub fn refresh(&mut self, fluid: &Fluid, lo: [f64; 3], hi: [f64; 3], margin: usize) {
        let g = fluid.grid();
        let floor = fluid.force_floor_mass();
        let mut c_lo = [0usize; 3];
        let mut n = [0usize; 3];
        for a in 0..3 {
            let l = ((lo[a] - g.origin[a]) / g.h).floor() as isize - margin as isize;
            let u = ((hi[a] - g.origin[a]) / g.h).floor() as isize + 1 + margin as isize;
            let l = l.clamp(0, g.n[a] as isize);
            let u = u.clamp(l, g.n[a] as isize);
            c_lo[a] = l as usize;
            n[a] = (u - l) as usize;
        }
        self.lo = c_lo;
        self.n = n;
        for axis in Axis::ALL {
            let a = axis.index();
            let mut d = n;
            d[a] += 1;
            let len = d[0] * d[1] * d[2];
            let buf = &mut self.mass[a];
            if buf.len() < len {
                buf.resize(len, 0.0);
            }
            if n.contains(&0) {
                continue;
            }
            let gd = g.face_dims(axis);
            buf[..len].par_chunks_mut(d[0]).enumerate().for_each(|(row, out)| {
                let j = c_lo[1] + row % d[1];
                let k = c_lo[2] + row / d[1];
                let base = gd[0] * (j + gd[1] * k);
                for (i, m) in out.iter_mut().enumerate() {
                    let face = base + c_lo[0] + i;
                    let w = fluid.integrated_face_mass(axis, face);
                    *m = if w >= floor { w } else { 0.0 };
                }
            });
        }
    }

    /// Wet mass of the global `axis`-face at coordinates `c`, 0 outside the window.
    #[inline]
    fn face_mass(&self, a: usize, c: [usize; 3]) -> f64 {
        let mut d = self.n;
        d[a] += 1;
        let mut l = [0usize; 3];
        for b in 0..3 {
            if c[b] < self.lo[b] || c[b] - self.lo[b] >= d[b] {
                return 0.0;
            }
            l[b] = c[b] - self.lo[b];
        }
        self.mass[a][l[0] + d[0] * (l[1] + d[1] * l[2])]
    }

    /// The stencil of component `axis` at `q` (m).
    pub fn stencil(&self, fluid: &Fluid, axis: Axis, q: [f64; 3]) -> AxisStencil {
        let g = fluid.grid();
        let a = axis.index();
        let dims = g.face_dims(axis);
        let mut ax = [(0usize, 0.0f64); 3];
        for b in 0..3 {
            let mut s = (q[b] - g.origin[b]) / g.h;
            if b != a {
                s -= 0.5;
            }
            ax[b] = axis_weight(s, dims[b] - 1);
        }
        let vel = fluid.velocity(axis);
        let mut st = AxisStencil::default();
        let (mut sum_wm, mut sum_wmu, mut max_w) = (0.0, 0.0, 0.0f64);
        let mut raw = [0.0f64; 8];
        for c in 0..2 {
            let (k, wk) = if c == 0 {
                (ax[2].0, 1.0 - ax[2].1)
            } else {
                (ax[2].0 + 1, ax[2].1)
            };
            for b in 0..2 {
                let (j, wj) = if b == 0 {
                    (ax[1].0, 1.0 - ax[1].1)
                } else {
                    (ax[1].0 + 1, ax[1].1)
                };
                for i2 in 0..2 {
                    let (i, wi) = if i2 == 0 {
                        (ax[0].0, 1.0 - ax[0].1)
                    } else {
                        (ax[0].0 + 1, ax[0].1)
                    };
                    let w = wi * wj * wk;
                    if w <= 0.0 {
                        continue;
                    }
                    let m = self.face_mass(a, [i, j, k]);
                    if m <= 0.0 {
                        continue;
                    }
                    let idx = i + dims[0] * (j + dims[1] * k);
                    let wm = w * m;
                    let q = st.count as usize;
                    st.faces[q] = idx as u32;
                    raw[q] = wm;
                    st.count += 1;
                    sum_wm += wm;
                    sum_wmu += wm * vel[idx];
                    max_w = max_w.max(w);
                }
            }
        }
        if st.count > 0 {
            let inv = 1.0 / sum_wm;
            for q in 0..st.count as usize {
                st.shares[q] = raw[q] * inv;
            }
            st.velocity = sum_wmu * inv;
            st.mass = sum_wm / max_w;
        }
        st
    }

    /// Water volume fraction at `p` (m), trilinear from the cell centres (the fluid's
    /// `sample` rule), 0 outside the box.
    pub fn water_fraction(fluid: &Fluid, p: [f64; 3]) -> f64 {
        let g = fluid.grid();
        let frac = fluid.water_fraction();
        let mut ax = [(0usize, 0.0f64); 3];
        for b in 0..3 {
            let s = (p[b] - g.origin[b]) / g.h - 0.5;
            ax[b] = axis_weight(s, g.n[b] - 1);
        }
        let mut f = 0.0;
        for c in 0..2 {
            let (k, wk) = if c == 0 {
                (ax[2].0, 1.0 - ax[2].1)
            } else {
                ((ax[2].0 + 1).min(g.n[2] - 1), ax[2].1)
            };
            for b in 0..2 {
                let (j, wj) = if b == 0 {
                    (ax[1].0, 1.0 - ax[1].1)
                } else {
                    ((ax[1].0 + 1).min(g.n[1] - 1), ax[1].1)
                };
                for i2 in 0..2 {
                    let (i, wi) = if i2 == 0 {
                        (ax[0].0, 1.0 - ax[0].1)
                    } else {
                        ((ax[0].0 + 1).min(g.n[0] - 1), ax[0].1)
                    };
                    f += wi * wj * wk * frac[g.cell_index(i, j, k)];
                }
            }
        }
        f
    }
}
