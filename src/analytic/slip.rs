//! The slip model: the planar body plus both wheel spins (eq. 18's five coordinates), the
//! no-slip constraints replaced by Coulomb traction at each wheel, with static μ_s and kinetic
//! μ_k.
//!
//! Stick/slip is solved per step at the velocity level, as a time-stepping rigid-body solver
//! does (and as the contact physics does), so the stiff friction law needs no tiny steps:
//!
//! 1. free velocity v* = v + dt M⁻¹ f(v, τ);
//! 2. stick: the contact impulses that make every contact velocity zero at the end of the
//!    step, λ = −(J M⁻¹ Jᵀ)⁻¹ J v*. If each wheel's |λ_i| ≤ μ_s N_i dt, the wheels stick (and
//!    the step equals the rolling model's exactly: the M-orthogonal projection onto the
//!    constraints);
//! 3. slip: otherwise projected Gauss–Seidel on the per-wheel 2×2 blocks: a sticking wheel
//!    gets the impulse that zeroes its contact velocity; a sliding one (its stick impulse
//!    beyond μ_s N_i dt) gets μ_k N_i dt opposing its contact velocity.
//!
//! The two wheels' lateral constraints coincide (both contacts lie on the axle), so in the
//! stick solve the lateral impulse is one unknown, shared in proportion to the normal loads.
//!
//! That is the `rigid` tyre. Under a tyre law of slip (`[tyre]`) the traction is the law's at
//! the slip the step ends with, found by [`crate::tyre::implicit`] as in the contact physics,
//! with the compliance K_ij = J_i M⁻¹ J_jᵀ.

use nalgebra::{Matrix2, Matrix3, Matrix5, RowVector5, Vector2, Vector3, Vector5};

use super::{Params, State};
use crate::ground::Friction;
use crate::tyre::TyreLaw;
use crate::tyre::implicit::{TyreContact, tyre_forces};

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The state at the end of the step.
    pub state: State,
    /// Traction force on each wheel in the robot frame, (F_x, F_y) (N).
    pub traction: [Vector2<f64>; 2],
    /// Whether each wheel slips during the step.
    pub slipping: [bool; 2],
    /// The traction the no-slip (stick) solution needs at each wheel (N): the rolling model's
    /// constraint forces, eq. (18)'s λ.
    pub stick_traction: [Vector2<f64>; 2],
}

/// The slip model with its constant matrices.
#[derive(Debug, Clone)]
pub struct SlipModel {
    params: Params,
    inv_mass: Matrix5<f64>,
    jacobian: [[RowVector5<f64>; 2]; 2],
    /// K_ii = J_i M⁻¹ J_iᵀ: contact velocity change per unit impulse at wheel i.
    block_mass: [Matrix2<f64>; 2],
    /// K_ii⁻¹.
    block_inverse: [Matrix2<f64>; 2],
    /// The stick solve's rows: x of right, x of left, the common lateral row.
    stick_rows: [RowVector5<f64>; 3],
    /// (J M⁻¹ Jᵀ)⁻¹ over those rows (constant: M and J are).
    stick_inverse: Matrix3<f64>,
    /// K_ij = J_i M⁻¹ J_jᵀ between the contacts.
    compliance: [[Matrix2<f64>; 2]; 2],
    /// The tyre law of slip; `None` for rigid tyres.
    tyre: Option<TyreLaw>,
}

/// Gauss–Seidel sweeps of the slip solve.
const SWEEPS: usize = 30;

impl SlipModel {
    /// The model with these parameters.
    pub fn new(params: Params) -> Self {
        let inv_mass = params
            .mass_matrix()
            .try_inverse()
            .expect("the mass matrix of a robot with positive masses is invertible");
        let (a, r) = (params.half_track, params.wheel_radius);
        // Contact velocity of wheel i: c = ((u − r y_i) − R γ̇_i, w), y_R = −a, y_L = +a.
        let jacobian = [
            [
                RowVector5::new(1.0, 0.0, a, -r, 0.0),
                RowVector5::new(0.0, 1.0, 0.0, 0.0, 0.0),
            ],
            [
                RowVector5::new(1.0, 0.0, -a, 0.0, -r),
                RowVector5::new(0.0, 1.0, 0.0, 0.0, 0.0),
            ],
        ];
        let compliance = [0, 1].map(|i| {
            [0, 1].map(|j| {
                Matrix2::from_fn(|a, b| (jacobian[i][a] * inv_mass * jacobian[j][b].transpose())[0])
            })
        });
        let block_mass = [compliance[0][0], compliance[1][1]];
        let block_inverse = block_mass.map(|k| k.try_inverse().unwrap_or_else(Matrix2::zeros));
        let stick_rows = [jacobian[0][0], jacobian[1][0], jacobian[0][1]];
        let mut k = Matrix3::zeros();
        for (a, ra) in stick_rows.iter().enumerate() {
            for (b, rb) in stick_rows.iter().enumerate() {
                k[(a, b)] = (ra * inv_mass * rb.transpose())[0];
            }
        }
        let stick_inverse = k.try_inverse().unwrap_or_else(Matrix3::zeros);
        SlipModel {
            params,
            inv_mass,
            jacobian,
            block_mass,
            block_inverse,
            stick_rows,
            stick_inverse,
            compliance,
            tyre: None,
        }
    }

    /// The same model on tyres of the law `tyre` (`None`: rigid).
    pub fn with_tyre(self, tyre: Option<TyreLaw>) -> Self {
        SlipModel { tyre, ..self }
    }

    /// Its parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Sets gravity along the ground (world x, y, m/s²) for the next steps: it enters the
    /// free forces only, not the mass matrix.
    pub fn set_plane_gravity(&mut self, plane_gravity: [f64; 2]) {
        self.params.plane_gravity = plane_gravity;
    }

    fn apply(&self, v: &mut Vector5<f64>, wheel: usize, impulse: &Vector2<f64>) {
        let j = &self.jacobian[wheel];
        let generalized = j[0].transpose() * impulse.x + j[1].transpose() * impulse.y;
        *v += self.inv_mass * generalized;
    }

    fn contact_velocity(&self, v: &Vector5<f64>, wheel: usize) -> Vector2<f64> {
        let j = &self.jacobian[wheel];
        Vector2::new((j[0] * v)[0], (j[1] * v)[0])
    }

    /// The stick solution from the free velocity: per-wheel impulses that zero every contact
    /// velocity, the lateral impulse shared in proportion to `normal`.
    fn stick_impulses(
        &self,
        v_free: &Vector5<f64>,
        normal: [f64; 2],
        target: &[Vector2<f64>; 2],
    ) -> [Vector2<f64>; 2] {
        let total = (normal[0] + normal[1]).max(1e-12);
        let share = [normal[0] / total, normal[1] / total];
        let goals = [target[0].x, target[1].x, (target[0].y + target[1].y) / 2.0];
        let mut rhs = Vector3::zeros();
        for (a, row) in self.stick_rows.iter().enumerate() {
            rhs[a] = goals[a] - (row * v_free)[0];
        }
        let l = self.stick_inverse * rhs;
        [
            Vector2::new(l[0], l[2] * share[0]),
            Vector2::new(l[1], l[2] * share[1]),
        ]
    }

    /// One step of length `dt` under `torque` with normal loads `normal` (N) and friction
    /// `friction` per wheel. A sticking wheel ends the step with zero contact velocity.
    pub fn step(
        &self,
        state: &State,
        torque: [f64; 2],
        normal: [f64; 2],
        friction: [Friction; 2],
        dt: f64,
    ) -> Step {
        self.step_keeping(state, torque, normal, friction, dt, [false, false])
    }

    /// As [`Self::step`], but a wheel with `keep[i]` that sticks keeps the contact velocity it
    /// starts with instead of being brought to zero in one step (rigid tyres: a tyre law has
    /// no stick, and keeps nothing).
    ///
    /// NOTE: a state measured from the contact physics carries contact velocities of a few
    /// mm/s that soft contacts allow while rolling. Zeroing them within one 1 ms step takes
    /// forces of m·(1 mm/s)/(1 ms) ≈ 10 N — as much as the traction itself — so the predictor
    /// keeps residuals below the slip threshold: it asks what the dynamics need, not what a
    /// one-step correction of sensor-level noise would.
    pub fn step_keeping(
        &self,
        state: &State,
        torque: [f64; 2],
        normal: [f64; 2],
        friction: [Friction; 2],
        dt: f64,
        keep: [bool; 2],
    ) -> Step {
        let v0 = state.velocity;
        let target = [0, 1].map(|i| {
            if keep[i] {
                self.contact_velocity(&v0, i)
            } else {
                Vector2::zeros()
            }
        });
        let v_free = v0 + self.inv_mass * self.params.free_forces(state.theta, &v0, torque) * dt;
        let stick = self.stick_impulses(&v_free, normal, &target);
        let stick_traction = stick.map(|l| l / dt);
        let sticks = (0..2).all(|i| stick[i].norm() <= friction[i].mu_static * normal[i] * dt);
        let (impulse, slipping) = if let Some(law) = &self.tyre {
            self.law_solve(law, &v0, &v_free, normal, friction, dt)
        } else if sticks {
            (stick, [false, false])
        } else {
            self.slip_solve(&v_free, stick, normal, friction, dt, &target)
        };
        let mut v = v_free;
        for (i, l) in impulse.iter().enumerate() {
            self.apply(&mut v, i, l);
        }
        let mut next = State {
            velocity: v,
            ..*state
        };
        next.advance_pose(dt);
        Step {
            state: next,
            traction: impulse.map(|l| l / dt),
            slipping,
            stick_traction,
        }
    }

    /// The impulses of the tyre law over the step, and which contacts slide whole.
    fn law_solve(
        &self,
        law: &TyreLaw,
        v0: &Vector5<f64>,
        v_free: &Vector5<f64>,
        normal: [f64; 2],
        friction: [Friction; 2],
        dt: f64,
    ) -> ([Vector2<f64>; 2], [bool; 2]) {
        let p = &self.params;
        let contacts = [0, 1].map(|i| {
            let rolling = p.wheel_radius * v0[3 + i];
            let ground = v0[0] - v0[2] * p.wheel_y(i);
            TyreContact {
                free_velocity: self.contact_velocity(v_free, i),
                reference_speed: law.reference_speed(rolling, ground),
                normal: normal[i].max(0.0),
                friction: friction[i],
            }
        });
        let force = tyre_forces(law, &contacts, &self.compliance, dt);
        let sliding = [0, 1].map(|i| {
            let end = contacts[i].free_velocity
                + (self.compliance[i][0] * force[0] + self.compliance[i][1] * force[1]) * dt;
            law.is_sliding(end / contacts[i].reference_speed, friction[i])
        });
        (force.map(|f| f * dt), sliding)
    }

    fn slip_solve(
        &self,
        v_free: &Vector5<f64>,
        start: [Vector2<f64>; 2],
        normal: [f64; 2],
        friction: [Friction; 2],
        dt: f64,
        target: &[Vector2<f64>; 2],
    ) -> ([Vector2<f64>; 2], [bool; 2]) {
        let blocks = &self.block_inverse;
        let mut sliding = [0, 1].map(|i| start[i].norm() > friction[i].mu_static * normal[i] * dt);
        let mut impulse = [0, 1].map(|i| {
            let cap = if sliding[i] {
                friction[i].mu_kinetic
            } else {
                friction[i].mu_static
            } * normal[i]
                * dt;
            cap_magnitude(start[i], cap)
        });
        let mut v = *v_free;
        for (i, l) in impulse.iter().enumerate() {
            self.apply(&mut v, i, l);
        }
        for _ in 0..SWEEPS {
            for i in 0..2 {
                let c = self.contact_velocity(&v, i);
                let static_cap = friction[i].mu_static * normal[i] * dt;
                // Stick: the impulse that zeroes this contact's velocity.
                let wanted = impulse[i] - blocks[i] * (c - target[i]);
                if wanted.norm() > static_cap {
                    sliding[i] = true;
                }
                let new = if sliding[i] {
                    // Slide: kinetic friction opposing the contact velocity the other
                    // impulses leave (maximum dissipation), not along the stick solution —
                    // which tilts with the anisotropic effective mass.
                    let c_free = c - self.block_mass[i] * impulse[i];
                    let n = c_free.norm();
                    if n > 1e-12 {
                        -c_free * (friction[i].mu_kinetic * normal[i] * dt / n)
                    } else {
                        cap_magnitude(wanted, friction[i].mu_kinetic * normal[i] * dt)
                    }
                } else {
                    wanted
                };
                self.apply(&mut v, i, &(new - impulse[i]));
                impulse[i] = new;
            }
        }
        (impulse, sliding)
    }
}

fn cap_magnitude(v: Vector2<f64>, cap: f64) -> Vector2<f64> {
    let n = v.norm();
    if n > cap && n > 0.0 { v * (cap / n) } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::rolling;

    fn params() -> Params {
        Params {
            mass: 10.2,
            com_offset: -0.0435,
            yaw_inertia_com: 0.11,
            wheel_inertia: 0.002,
            wheel_radius: 0.0635,
            half_track: 0.1,
            plane_gravity: [0.0, 0.0],
        }
    }

    /// Rolling without slip down a slope with free wheels: m a = m g sin α − 2 I_w a / R², so
    /// a = g sin α · m / (m + 2 I_w / R²); on ice the wheels slide and it is the block's
    /// g (sin α − μ cos α) (the wheels spinning free add nothing).
    #[test]
    fn a_free_robot_rolls_down_a_slope_at_the_closed_form_rate() {
        let alpha = 10f64.to_radians();
        // Downhill along −x: uphill heading 0.
        let p = Params {
            plane_gravity: [-9.81 * alpha.sin(), 0.0],
            ..params()
        };
        let model = SlipModel::new(p);
        let grip = Friction {
            mu_static: 0.7,
            mu_kinetic: 0.7,
        };
        let normal = 9.81 * alpha.cos() * p.mass * 0.35;
        let mut state = State::default();
        let dt = 1e-3;
        for _ in 0..1000 {
            state = model
                .step(&state, [0.0, 0.0], [normal, normal], [grip, grip], dt)
                .state;
        }
        let rolling = -9.81 * alpha.sin() * p.mass
            / (p.mass + 2.0 * p.wheel_inertia / (p.wheel_radius * p.wheel_radius));
        assert!(
            ((state.u() - rolling) / rolling).abs() < 0.01,
            "u after 1 s {} m/s, rolling closed form {rolling}",
            state.u()
        );
        // Facing across the slope (heading 90°) the same gravity is lateral: with the COM on
        // the axle the wheels hold it and nothing moves (a COM behind the axle would yaw the
        // robot downhill, as it does).
        let model = SlipModel::new(Params {
            com_offset: 0.0,
            ..p
        });
        let mut across = State {
            theta: std::f64::consts::FRAC_PI_2,
            ..State::default()
        };
        for _ in 0..1000 {
            across = model
                .step(&across, [0.0, 0.0], [normal, normal], [grip, grip], dt)
                .state;
        }
        assert!(
            across.velocity[1].abs() < 1e-9 && across.x.abs() < 1e-9,
            "{across:?}"
        );
    }

    #[test]
    fn rolling_and_slip_models_agree_when_no_wheel_slips() {
        let p = params();
        let model = SlipModel::new(p);
        let f = Friction {
            mu_static: 0.7,
            mu_kinetic: 0.7,
        };
        let spin = rolling::rolling_spin(&p, 0.5, 0.2);
        let mut a = State {
            velocity: Vector5::new(0.5, 0.0, 0.2, spin[0], spin[1]),
            ..Default::default()
        };
        let mut b = a;
        let dt = 1e-3;
        for k in 0..5000 {
            let t = k as f64 * dt;
            let torque = [0.2 * (t * 1.3).sin(), 0.15 * (t * 0.7).cos()];
            a = rolling::step(&p, &a, torque, dt);
            let s = model.step(&b, torque, [40.0, 40.0], [f, f], dt);
            assert!(!s.slipping[0] && !s.slipping[1]);
            b = s.state;
        }
        let dpos = (a.x - b.x).hypot(a.y - b.y);
        assert!(dpos < 1e-6, "positions differ by {dpos:e} m");
        assert!((a.velocity - b.velocity).norm() < 1e-6);
    }

    #[test]
    fn torque_above_the_traction_limit_slips_at_kinetic_friction() {
        let p = params();
        let model = SlipModel::new(p);
        let f = Friction {
            mu_static: 0.2,
            mu_kinetic: 0.15,
        };
        let n = 40.0;
        let limit = 0.2 * n * p.wheel_radius;
        let mut s = State::default();
        let mut last = None;
        for _ in 0..200 {
            let r = model.step(&s, [3.0 * limit, 3.0 * limit], [n, n], [f, f], 1e-3);
            s = r.state;
            last = Some(r);
        }
        let r = last.unwrap();
        assert!(r.slipping[0] && r.slipping[1]);
        for t in r.traction {
            assert!(
                (t.norm() - 0.15 * n).abs() < 1e-6,
                "traction {} N",
                t.norm()
            );
        }
        let (sx, _) = s.slip(&p, 0);
        assert!(sx > 0.1, "slip velocity {sx} m/s");
    }
}
