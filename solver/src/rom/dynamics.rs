//! Equations of motion of one impact: planar rigid-body motion with spin, the flattening and
//! volumetric coordinates with their viscoelastic branches, and the energy ledger.
//!
//! State (SI): centre (x, y), velocity (v_x, v_y), spin omega, flattening strain eps and its
//! rate, volumetric strain theta = ln J and its rate, the work done on the water W and the
//! viscous dissipation D; the branch strains e_i are kept beside it ([`super::viscous`]).
//!
//! m dv/dt = F_water - m g y_hat, I_s d omega/dt = T_water (I_s = 2/5 m R^2),
//! I_eps d^2 eps/dt^2 = (1 - sum g) Q0(eps) + sum g_i Q0(e_i) + Q_eps,water,
//! I_theta d^2 theta/dt^2 = -V K J (J - 1) + Q_theta,water,
//! dW/dt = -(power of the water loads on the sphere), dD/dt = -sum g_i Q0(e_i) e_i / tau_i.
//!
//! Energy ledger: kinetic (translation, spin, both modes) + strain (long-term spring,
//! branches, volume) + m g (y - y0) + W + D is constant; the integrator's departure from it
//! is the reported energy balance error.
use super::closure::RomClosure;
use super::deformation::{ModalElasticity, ModalInertia, aspect_ratio, semi_axes};
use super::hydrodynamics::{BodyKinematics, ForceLaw, HydroLoads};
use super::viscous::{BranchStep, Branches};
use crate::material::{Hyperelastic, HyperelasticLaw};
use crate::scenario::{Friction, Scenario};

/// Index of x in the state.
pub const X: usize = 0;
/// Index of y.
pub const Y: usize = 1;
/// Index of v_x.
pub const VX: usize = 2;
/// Index of v_y.
pub const VY: usize = 3;
/// Index of the spin.
pub const SPIN: usize = 4;
/// Index of eps.
pub const EPS: usize = 5;
/// Index of d eps / dt.
pub const EPS_RATE: usize = 6;
/// Index of theta = ln J.
pub const THETA: usize = 7;
/// Index of d theta / dt.
pub const THETA_RATE: usize = 8;
/// Index of the work done on the water.
pub const WATER: usize = 9;
/// Index of the viscous dissipation.
pub const DISSIPATION: usize = 10;
/// State length.
pub const STATE_LEN: usize = 11;

/// The ODE state.
pub type State = [f64; STATE_LEN];

/// Names of the state components (for error messages).
pub const STATE_NAMES: [&str; STATE_LEN] = [
    "x",
    "y",
    "vx",
    "vy",
    "spin",
    "flattening strain",
    "flattening rate",
    "volumetric strain",
    "volumetric rate",
    "water work",
    "viscous dissipation",
];

/// The constants of one impact.
#[derive(Debug, Clone)]
pub struct ImpactDynamics {
    /// Mass (kg).
    pub mass: f64,
    /// Undeformed radius R (m).
    pub radius: f64,
    /// Reference volume V (m^3).
    pub volume: f64,
    /// Spin inertia 2/5 m R^2 (kg m^2).
    pub spin_inertia: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Rigid sphere: no deformation.
    pub rigid: bool,
    /// The law (for the volumetric stress).
    pub law: HyperelasticLaw,
    /// Bulk modulus K (Pa).
    pub bulk_modulus: f64,
    /// Modal table of the instantaneous law.
    pub elastic: ModalElasticity,
    /// 1 - sum g_i.
    pub long_term_fraction: f64,
    /// Viscoelastic branches.
    pub branches: Branches,
    /// Modal inertias.
    pub inertia: ModalInertia,
    /// The force law.
    pub force_law: ForceLaw,
}

/// Everything a sample needs besides the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Water loads.
    pub loads: HydroLoads,
    /// Kinetic energy of the sphere (J).
    pub kinetic: f64,
    /// Stored strain energy (J).
    pub strain: f64,
    /// Lowest and highest y of the surface (m).
    pub bottom: f64,
    /// Highest y of the surface (m).
    pub top: f64,
    /// Aspect ratio (-).
    pub aspect_ratio: f64,
    /// Horizontal semi-axis (m).
    pub a: f64,
}

impl ImpactDynamics {
    /// The constants of an *effective* scenario (extensions applied) with a closure.
    pub fn new(s: &Scenario, closure: &RomClosure) -> Self {
        let sp = &s.sphere;
        let elastomer = sp.elastomer();
        let model = &elastomer.model;
        let volume = 4.0 / 3.0 * std::f64::consts::PI * sp.radius.powi(3);
        let mass = sp.mass();
        let factor = model.prony.instantaneous_factor();
        // Flattened side softened by the closure (the local flattening of the loaded bottom);
        // the elongated side keeps the pseudo-rigid stiffness of the free global mode.
        // A hollow or cored ball's flattening stiffness relative to the solid ball's
        // ([`super::shell::geometry_stiffness_scale`]); the solid ball's is untouched.
        let stiffness_volume = if sp.geometry.is_solid() {
            volume
        } else {
            volume * super::shell::geometry_stiffness_scale(sp)
        };
        let elastic = ModalElasticity::with_compression_scale(
            &model.law,
            factor,
            stiffness_volume,
            closure.flattening_stiffness_scale,
        );
        let bulk_modulus = model.bulk_modulus();
        let inertia = ModalInertia::new(
            mass,
            sp.radius,
            elastic.stiffness,
            elastic.stiffness_elongated,
            bulk_modulus * volume,
            sp.poisson_ratio,
            closure.modal_mass_scale * closure.flattening_stiffness_scale,
            closure.breathing_frequency_cap,
        );
        let friction = match s.coupling.friction {
            Friction::None => 0.0,
            Friction::Coulomb { mu } => mu,
            Friction::NoSlip => closure.no_slip_friction_coefficient,
        };
        let branches = Branches::new(&model.prony);
        Self {
            mass,
            radius: sp.radius,
            volume,
            // A hollow or cored ball's own moment of inertia; the solid ball's 2/5 m R^2.
            spin_inertia: if sp.geometry.is_solid() {
                0.4 * mass * sp.radius * sp.radius
            } else {
                sp.moment_of_inertia()
            },
            gravity: s.gravity,
            rigid: sp.rigid,
            law: model.law.clone(),
            bulk_modulus,
            elastic,
            long_term_fraction: branches.long_term_fraction(),
            branches,
            inertia,
            force_law: ForceLaw {
                water_density: s.water.density,
                gravity: s.gravity,
                pressure_coefficient: closure.pressure_coefficient,
                disc_pressure_coefficient: closure.disc_pressure_coefficient,
                disc_transition_exponent: closure.disc_transition_exponent,
                friction,
                friction_speed: closure.friction_regularization_speed,
            },
        }
    }

    /// Shape and motion of the body at state `y`.
    #[inline]
    pub fn kinematics(&self, y: &State) -> BodyKinematics {
        let (a, c) = if self.rigid {
            (self.radius, self.radius)
        } else {
            semi_axes(self.radius, y[EPS], y[THETA])
        };
        BodyKinematics {
            centre: [y[X], y[Y]],
            velocity: [y[VX], y[VY]],
            spin: y[SPIN],
            a,
            c,
        }
    }

    /// Time derivative of the state. The branch strains at this state are
    /// `step.advance(i, e0[i], y[EPS] - eps0)`: the exact branch update from the step's start
    /// (strain `eps0`, branch strains `e0`) over the stage's time offset. Returns the loads.
    #[inline]
    pub fn derivative(&self, y: &State, e0: &[f64], eps0: f64, step: &BranchStep, dy: &mut State) -> HydroLoads {
        let k = self.kinematics(y);
        let loads = self.force_law.loads(&k);
        dy[X] = y[VX];
        dy[Y] = y[VY];
        dy[VX] = loads.force[0] / self.mass;
        dy[VY] = loads.force[1] / self.mass - self.gravity;
        dy[SPIN] = loads.torque / self.spin_inertia;
        let mut dissipation = 0.0;
        if self.rigid {
            dy[EPS] = 0.0;
            dy[EPS_RATE] = 0.0;
            dy[THETA] = 0.0;
            dy[THETA_RATE] = 0.0;
        } else {
            let q0 = self.elastic.force(y[EPS]);
            let mut q = self.long_term_fraction * q0;
            let d_eps = y[EPS] - eps0;
            for i in 0..self.branches.len() {
                let e = step.advance(i, e0[i], d_eps);
                let qi = self.elastic.force(e);
                let g = self.branches.g[i];
                q += g * qi;
                dissipation -= g * qi * e / self.branches.tau[i];
            }
            let j = (k.c * k.a * k.a) / (self.radius * self.radius * self.radius);
            let q_vol = -self.volume * self.law.kirchhoff_volumetric(j);
            dy[EPS] = y[EPS_RATE];
            dy[EPS_RATE] = (q + loads.modal_force) / self.inertia.flattening;
            dy[THETA] = y[THETA_RATE];
            dy[THETA_RATE] = (q_vol + loads.breathing_force) / self.inertia.breathing;
        }
        dy[WATER] = -loads.power(&k, y[EPS_RATE], y[THETA_RATE]);
        dy[DISSIPATION] = dissipation;
        loads
    }

    /// Energies and shape at a committed state with branch strains `e`.
    pub fn observe(&self, y: &State, e: &[f64]) -> Observation {
        let k = self.kinematics(y);
        let loads = self.force_law.loads(&k);
        let mut kinetic =
            0.5 * self.mass * (y[VX] * y[VX] + y[VY] * y[VY]) + 0.5 * self.spin_inertia * y[SPIN] * y[SPIN];
        let mut strain = 0.0;
        if !self.rigid {
            kinetic += 0.5 * self.inertia.flattening * y[EPS_RATE] * y[EPS_RATE]
                + 0.5 * self.inertia.breathing * y[THETA_RATE] * y[THETA_RATE];
            strain = self.long_term_fraction * self.elastic.eval(y[EPS]).0;
            for (i, &ei) in e.iter().enumerate() {
                strain += self.branches.g[i] * self.elastic.eval(ei).0;
            }
            let dj = y[THETA].exp() - 1.0;
            strain += 0.5 * self.volume * self.bulk_modulus * dj * dj;
        }
        Observation {
            loads,
            kinetic,
            strain,
            bottom: y[Y] - k.c,
            top: y[Y] + k.c,
            aspect_ratio: if self.rigid { 1.0 } else { aspect_ratio(y[EPS]) },
            a: k.a,
        }
    }

    /// The largest vertical semi-axis (m) the sphere can reach out of the water with its
    /// present deformation energy E (kinetic and stored energy of both modes): in free flight
    /// E can only decrease (the branches dissipate, gravity does no work on the modes) and
    /// the long-term spring alone stores at most E, so eps <= eps_max with
    /// (1 - sum g) U0(eps_max) = E, and J <= 1 + sqrt(2 E / (V K)).
    pub fn reachable_vertical_semi_axis(&self, y: &State, e: &[f64]) -> f64 {
        if self.rigid {
            return self.radius;
        }
        let o = self.observe(y, e);
        let translation =
            0.5 * self.mass * (y[VX] * y[VX] + y[VY] * y[VY]) + 0.5 * self.spin_inertia * y[SPIN] * y[SPIN];
        let energy = (o.kinetic - translation + o.strain).max(0.0);
        let spring = |eps: f64| self.long_term_fraction * self.elastic.eval(eps).0;
        let (mut lo, mut hi) = (y[EPS].max(0.0), 3.0);
        if spring(hi) <= energy {
            lo = hi;
        }
        while hi - lo > 1e-4 {
            let mid = 0.5 * (lo + hi);
            if spring(mid) <= energy {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let j_max = 1.0 + (2.0 * energy / (self.volume * self.bulk_modulus)).sqrt();
        self.radius * j_max.cbrt() * hi.exp()
    }
}
