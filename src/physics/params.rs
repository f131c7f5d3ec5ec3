//! The scene's `[physics]` and `[initial]` tables.

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};
use crate::slip::SlipCriterion;

/// Physics step, solver settings, and when a run ends early (`[physics]`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsParams {
    /// Physics step (s). 1 ms by default: in the convergence study (README) 0.5 ms buys no
    /// accuracy per wall-clock second that more substeps at 1 ms do not.
    pub dt: f64,
    /// Rapier solver substeps per step (`num_solver_iterations`). 4 by default, from the
    /// convergence study in the README: 2 would run the closed loop 1.45× faster (171 k against
    /// 118 k steps/s) within every artefact target, but damps the yaw mode (its growth rate
    /// 2.87/m against the closed form's 3.20/m; 3.08/m at 4) and lets a straight run drift
    /// 0.019° instead of 0.003°.
    pub substeps: usize,
    /// Rapier's warm-start coefficient (0..1): how much of the previous step's contact impulses
    /// seeds the solver. 0 by default: with warm-starting and friction in the biased pass, the
    /// two wheels' static friction and the axle joints ratchet up an internal lateral squeeze
    /// (measured at rest: ±17.7 N per wheel at warmstart 1, ±0.003 N at 0, against μN = 28 N).
    pub warmstart: f64,
    /// Solve friction in the solver's biased (position-correcting) pass too, not only in its
    /// relax pass (Rapier's `friction_in_bias_pass`). On by default: without it the joints'
    /// position correction rolls each ball wheel sideways under the chassis and Q creeps outward
    /// in turns at 0.64 % of u·ω (measured in the tight turn; 0.005 % with it).
    pub friction_in_bias_pass: bool,
    /// Sliding wheel contacts get Coulomb's friction, μ_k N along −(slip velocity), applied by
    /// the simulator, instead of Rapier's (which clips the stick impulse −K⁻¹Δv to the cone and
    /// so points it off the slip by 5–13° under combined slip: a wheel's effective mass is
    /// ≈ 19:1 anisotropic). Below [`crate::physics::SLIDE_SPEED`] Rapier's contact holds.
    /// Ball wheels only (one contact point); cylinder wheels keep Rapier's friction. Rigid
    /// tyres only: under a tyre law (`[tyre]`) the simulator applies every wheel's friction.
    pub coulomb_sliding: bool,
    /// Lateral stiffness of each wheel per unit of its normal load (1/m): the wheel may move
    /// along its axle on a spring of stiffness k = this × N (N of the last step), as a
    /// compliant tyre's lateral force grows with load. Two rigid contacts on one axle share a
    /// lateral force in a proportion the solver picks (statically indeterminate); springs
    /// ∝ N share it ∝ N, as the analytic model assumes. 0: a rigid axle (a revolute joint).
    /// Rigid tyres only (`tyre.model = "rigid"`): under a tyre law the law's cornering stiffness
    /// is the tyre's lateral compliance, and the axles are rigid.
    pub lateral_stiffness_per_load: f64,
    /// Gravitational acceleration (m/s², pointing down −z).
    pub gravity: f64,
    /// Roll or pitch of the chassis beyond which the robot has tipped over (deg).
    pub tip_angle_deg: f64,
    /// A wheel without ground contact for this long means the robot has tipped over (s).
    pub lift_off_time: f64,
    /// |slip velocity| above which a wheel counts as slipping (m/s).
    pub slip_threshold: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            dt: 0.001,
            substeps: 4,
            warmstart: 0.0,
            friction_in_bias_pass: true,
            coulomb_sliding: true,
            lateral_stiffness_per_load: 100.0,
            gravity: 9.81,
            tip_angle_deg: 30.0,
            lift_off_time: 0.5,
            slip_threshold: 0.01,
        }
    }
}

impl PhysicsParams {
    /// Checks the values; keys relative to `[physics]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("dt", self.dt, "(s)")?;
        if self.dt < 1e-5 {
            return Err(ParamError::new(
                "dt",
                format!("got {}, expected at least 1e-5 s", self.dt),
            ));
        }
        if self.dt > 0.05 {
            return Err(ParamError::new(
                "dt",
                format!(
                    "got {}, expected at most 0.05 s (contacts of a 6 cm wheel need small steps)",
                    self.dt
                ),
            ));
        }
        if self.substeps == 0 || self.substeps > 64 {
            return Err(ParamError::new(
                "substeps",
                format!("got {}, expected 1..=64", self.substeps),
            ));
        }
        param::positive("gravity", self.gravity, "(m/s²)")?;
        param::non_negative(
            "lateral_stiffness_per_load",
            self.lateral_stiffness_per_load,
            "(1/m)",
        )?;
        if !(0.0..=1.0).contains(&self.warmstart) {
            return Err(ParamError::new(
                "warmstart",
                format!("got {}, expected a coefficient in [0, 1]", self.warmstart),
            ));
        }
        param::positive("tip_angle_deg", self.tip_angle_deg, "(deg)")?;
        if self.tip_angle_deg > 180.0 {
            return Err(ParamError::new(
                "tip_angle_deg",
                format!("got {}, expected at most 180°", self.tip_angle_deg),
            ));
        }
        param::positive("lift_off_time", self.lift_off_time, "(s)")?;
        param::positive("slip_threshold", self.slip_threshold, "(m/s)")
    }

    /// What counts as slip in this run.
    pub fn slip_criterion(&self) -> SlipCriterion {
        SlipCriterion::new(self.slip_threshold)
    }
}
