//! Leg kinematics of a coxa–femur–tibia hexapod (the legs Mrva 2015 levels).
//!
//! Body frame: x forward, y left, z up; metres and radians. A leg is mounted at
//! `mount_xyz` with its coxa pointing outwards at `mount_yaw` (about body z). Its joints:
//!
//! - coxa, angle `q1` about body z (after the mount yaw): the leg plane points along
//!   `u = (cos(yaw + q1), sin(yaw + q1), 0)`;
//! - femur, `coxa` metres out along `u`, angle `q2` about the leg's −y axis: 0 is
//!   horizontal, positive lifts the knee;
//! - tibia, `femur` metres further along the femur, angle `q3` about the same axis: 0 is
//!   perpendicular to the femur (straight down when `q2 = 0`), positive swings the foot
//!   outwards.
//!
//! The foot tip, `tibia` metres from the tibia joint, is then
//! `mount + u (coxa + femur cos q2 + tibia sin(q2 + q3)) + z (femur sin q2 − tibia cos(q2 + q3))`.
//! This is the MJCF of the simulator (`hexfeat.sim.robot`), whose default dimensions and
//! mounting poses are [`Hexapod::phantomx`].
//!
//! Inverse kinematics returns the **knee-up** solution (the femur above the line from the
//! femur joint to the foot, `q2 = atan2(dz, r) + β`), the branch the simulator's gait
//! stands and walks on, with the coxa turned straight towards the target
//! (`q1 = atan2` of the target in the mount frame) or, if that fails, straight away
//! from it (a foot behind the coxa axis). A target is unreachable when it is farther
//! from the femur joint than `femur + tibia`, nearer than `|femur − tibia|`, or when a
//! joint angle of the solution lies outside the leg's joint limits; the error names the
//! leg, the target and the reason found with the coxa turned towards the target.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::error::{check_finite, Error, Result};

/// Angles within this many radians outside a joint limit are accepted (rounding in IK).
const LIMIT_TOL: f64 = 1e-9;
/// Relative slack on the reach (femur + tibia) for targets computed by forward kinematics.
const REACH_TOL: f64 = 1e-12;
/// Stances per rayon task in the batch forms: one stance is well under a microsecond.
const MIN_STANCES_PER_TASK: usize = 256;

/// Names of the three joints, in the order of every angle triple.
pub const JOINT_NAMES: [&str; 3] = ["coxa", "femur", "tibia"];

/// One leg: where it is mounted, its segment lengths and joint limits.
#[derive(Debug, Clone, PartialEq)]
pub struct LegGeometry {
    /// Leg name used in error messages (e.g. `"FL"`).
    pub name: String,
    /// Coxa joint position in the body frame, metres.
    pub mount_xyz: [f64; 3],
    /// Outward direction of the coxa at `q1 = 0`, radians about body z from +x.
    pub mount_yaw: f64,
    /// Coxa length: coxa joint axis to femur joint axis, metres (>= 0).
    pub coxa: f64,
    /// Femur length: femur joint axis to tibia joint axis, metres (> 0).
    pub femur: f64,
    /// Tibia length: tibia joint axis to the foot tip, metres (> 0).
    pub tibia: f64,
    /// Joint limits `[lo, hi]` of coxa, femur and tibia, radians.
    pub limits: [[f64; 2]; 3],
}

/// The PhantomX Mark II figures of `hexfeat.sim.robot`.
const PHANTOMX_COXA_M: f64 = 0.052;
const PHANTOMX_FEMUR_M: f64 = 0.066;
const PHANTOMX_TIBIA_M: f64 = 0.133;
const PHANTOMX_LIMITS: [[f64; 2]; 3] = [[-1.4, 1.4], [-1.75, 1.75], [-2.5, 0.45]];
/// Name, mount x, mount y (metres) and outward yaw (degrees) of the six legs.
const PHANTOMX_LEGS: [(&str, f64, f64, f64); 6] = [
    ("FL", 0.120, 0.060, 45.0),
    ("FR", 0.120, -0.060, -45.0),
    ("ML", 0.0, 0.100, 90.0),
    ("MR", 0.0, -0.100, -90.0),
    ("RL", -0.120, 0.060, 135.0),
    ("RR", -0.120, -0.060, -135.0),
];

fn target_error(leg: &str, at: Option<usize>, p: [f64; 3], reason: String) -> Error {
    let field = match at {
        Some(i) => format!("targets[{i}] (leg {leg})"),
        None => format!("target of leg {leg}"),
    };
    Error::Config {
        field,
        value: format!("({}, {}, {}) m", p[0], p[1], p[2]),
        reason,
    }
}

impl LegGeometry {
    /// A validated leg: finite mount and yaw, `coxa >= 0`, `femur, tibia > 0`, and
    /// finite limits with `lo <= hi` (`Config` error naming the field otherwise).
    pub fn new(
        name: impl Into<String>,
        mount_xyz: [f64; 3],
        mount_yaw: f64,
        coxa: f64,
        femur: f64,
        tibia: f64,
        limits: [[f64; 2]; 3],
    ) -> Result<Self> {
        let name = name.into();
        let field = |what: &str| format!("leg {name}: {what}");
        if let Some(k) = mount_xyz.iter().position(|v| !v.is_finite()) {
            return Err(Error::config(
                &field("mount_xyz"),
                mount_xyz[k],
                "must be finite",
            ));
        }
        if !mount_yaw.is_finite() {
            return Err(Error::config(
                &field("mount_yaw"),
                mount_yaw,
                "must be finite",
            ));
        }
        if !(coxa.is_finite() && coxa >= 0.0) {
            return Err(Error::config(
                &field("coxa"),
                coxa,
                "must be a length >= 0 m",
            ));
        }
        for (what, v) in [("femur", femur), ("tibia", tibia)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(&field(what), v, "must be a length > 0 m"));
            }
        }
        for (j, [lo, hi]) in limits.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(Error::config(
                    &field(&format!("{} limits", JOINT_NAMES[j])),
                    format!("[{lo}, {hi}]"),
                    "must be finite with lo <= hi",
                ));
            }
        }
        Ok(LegGeometry {
            name,
            mount_xyz,
            mount_yaw,
            coxa,
            femur,
            tibia,
            limits,
        })
    }

    /// Foot tip in the body frame for joint angles `(coxa, femur, tibia)`, radians.
    /// Any finite angles are accepted (the limits bound only the inverse).
    pub fn fk(&self, q: [f64; 3]) -> [f64; 3] {
        let (s, c) = (self.mount_yaw + q[0]).sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let radial = self.coxa + self.femur * c2 + self.tibia * s23;
        let up = self.femur * s2 - self.tibia * c23;
        let m = self.mount_xyz;
        [m[0] + radial * c, m[1] + radial * s, m[2] + up]
    }

    /// Joint angles `(coxa, femur, tibia)` putting the foot tip at `target` (body frame,
    /// metres): the knee-up solution. `at` is a batch index for the error message.
    fn ik_at(&self, target: [f64; 3], at: Option<usize>) -> Result<[f64; 3]> {
        if target.iter().any(|v| !v.is_finite()) {
            return Err(target_error(
                &self.name,
                at,
                target,
                "not a finite position".into(),
            ));
        }
        let m = self.mount_xyz;
        let (dx, dy, dz) = (target[0] - m[0], target[1] - m[1], target[2] - m[2]);
        let (s, c) = self.mount_yaw.sin_cos();
        let (lx, ly) = (c * dx + s * dy, c * dy - s * dx);
        let q1 = ly.atan2(lx);
        let rho = lx.hypot(ly);
        match self.solve_leg_plane(q1, rho - self.coxa, dz) {
            Ok(q) => Ok(q),
            Err(reason) => {
                // The foot may lie behind the coxa axis, the coxa turned away from it.
                let q1_back = if q1 > 0.0 { q1 - PI } else { q1 + PI };
                self.solve_leg_plane(q1_back, -rho - self.coxa, dz)
                    .map_err(|_| target_error(&self.name, at, target, reason))
            }
        }
    }

    /// Knee-up femur and tibia angles for a foot `r` out along the leg plane from the
    /// femur joint and `dz` above it, with coxa angle `q1`; `Err(reason)` if unreachable.
    fn solve_leg_plane(&self, q1: f64, r: f64, dz: f64) -> std::result::Result<[f64; 3], String> {
        let d2 = r * r + dz * dz;
        let d = d2.sqrt();
        let (f, t) = (self.femur, self.tibia);
        let reach = f + t;
        if d > reach * (1.0 + REACH_TOL) {
            return Err(format!(
                "out of reach: {d} m from the femur joint, more than femur + tibia = {reach} m"
            ));
        }
        let inner = (f - t).abs();
        if d < inner * (1.0 - REACH_TOL) || d <= f64::EPSILON * reach {
            return Err(format!(
                "too close: {d} m from the femur joint, less than |femur - tibia| = {inner} m"
            ));
        }
        let cos_beta = ((f * f + d2 - t * t) / (2.0 * f * d)).clamp(-1.0, 1.0);
        let cos_knee = ((f * f + t * t - d2) / (2.0 * f * t)).clamp(-1.0, 1.0);
        // Knee up: the femur above the femur-to-foot line.
        let q2 = dz.atan2(r) + cos_beta.acos();
        // atan2 is in [-pi, pi] and acos in [0, pi]: bring the sum back into (-pi, pi].
        let q2 = if q2 > PI { q2 - 2.0 * PI } else { q2 };
        // q3 = knee - pi/2, and sin(knee - pi/2) = -cos(knee); knee in [0, pi].
        let q3 = -cos_knee.asin();
        let q = [q1, q2, q3];
        for (j, (&a, [lo, hi])) in q.iter().zip(&self.limits).enumerate() {
            if a < lo - LIMIT_TOL || a > hi + LIMIT_TOL {
                return Err(format!(
                    "outside the joint limits: the {} angle would be {a} rad, outside [{lo}, {hi}]",
                    JOINT_NAMES[j]
                ));
            }
        }
        Ok(q)
    }

    /// Joint angles `(coxa, femur, tibia)`, radians, that put the foot tip at `target`
    /// (body frame, metres): the knee-up solution (module docs). Unreachable targets and
    /// solutions outside the joint limits are `Config` errors naming the leg and target.
    pub fn ik(&self, target: [f64; 3]) -> Result<[f64; 3]> {
        self.ik_at(target, None)
    }

    /// Forward kinematics of many angle triples: `angles` row-major `(n, 3)`, radians;
    /// returns foot tips `(n, 3)`, metres, body frame.
    pub fn fk_batch(&self, angles: &[f64]) -> Result<Vec<f64>> {
        check_len("angles", angles.len(), 3, "(n, 3)")?;
        check_finite("angles", angles)?;
        let mut out = vec![0.0; angles.len()];
        out.par_chunks_mut(3)
            .zip(angles.par_chunks(3))
            .with_min_len(6 * MIN_STANCES_PER_TASK)
            .for_each(|(p, q)| p.copy_from_slice(&self.fk([q[0], q[1], q[2]])));
        Ok(out)
    }

    /// Inverse kinematics of many targets: `targets` row-major `(n, 3)`, metres, body
    /// frame; returns joint angles `(n, 3)`, radians. The first unreachable target is
    /// reported as `targets[i] (leg NAME)`.
    pub fn ik_batch(&self, targets: &[f64]) -> Result<Vec<f64>> {
        let n = check_len("targets", targets.len(), 3, "(n, 3)")?;
        let mut out = vec![0.0; targets.len()];
        let first_error = out
            .par_chunks_mut(3)
            .zip(targets.par_chunks(3))
            .enumerate()
            .with_min_len(6 * MIN_STANCES_PER_TASK)
            .filter_map(
                |(i, (q, p))| match self.ik_at([p[0], p[1], p[2]], (n > 1).then_some(i)) {
                    Ok(a) => {
                        q.copy_from_slice(&a);
                        None
                    }
                    Err(e) => Some((i, e)),
                },
            )
            .min_by_key(|(i, _)| *i);
        match first_error {
            Some((_, e)) => Err(e),
            None => Ok(out),
        }
    }
}

/// A robot of legs (six for a hexapod), each with its own geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Hexapod {
    legs: Vec<LegGeometry>,
}

fn check_len(arg: &str, len: usize, per_item: usize, what: &str) -> Result<usize> {
    if per_item == 0 || !len.is_multiple_of(per_item) {
        return Err(Error::shape(
            arg,
            format!("a multiple of {per_item} values ({what})"),
            format!("{len} values"),
        ));
    }
    Ok(len / per_item)
}

impl Hexapod {
    /// A robot of the given legs (at least one; names are used in error messages).
    pub fn new(legs: Vec<LegGeometry>) -> Result<Self> {
        if legs.is_empty() {
            return Err(Error::shape("legs", "at least one leg", "0 legs"));
        }
        Ok(Hexapod { legs })
    }

    /// The simulator's PhantomX Mark II: legs FL, FR, ML, MR, RL, RR (this order),
    /// coxa 0.052 m, femur 0.066 m, tibia 0.133 m, limits coxa ±1.4, femur ±1.75,
    /// tibia −2.5..0.45 rad, mounts at z = 0.
    pub fn phantomx() -> Self {
        let legs = PHANTOMX_LEGS
            .iter()
            .map(|&(name, x, y, yaw_deg)| LegGeometry {
                name: name.to_owned(),
                mount_xyz: [x, y, 0.0],
                mount_yaw: yaw_deg.to_radians(),
                coxa: PHANTOMX_COXA_M,
                femur: PHANTOMX_FEMUR_M,
                tibia: PHANTOMX_TIBIA_M,
                limits: PHANTOMX_LIMITS,
            })
            .collect();
        Hexapod { legs }
    }

    /// The legs, in the order of every per-leg array.
    pub fn legs(&self) -> &[LegGeometry] {
        &self.legs
    }

    /// Number of legs.
    pub fn n_legs(&self) -> usize {
        self.legs.len()
    }

    /// Feet of one stance into `out`, both row-major `(n_legs, 3)`.
    fn fk_stance(&self, angles: &[f64], out: &mut [f64]) {
        for ((leg, q), p) in self
            .legs
            .iter()
            .zip(angles.chunks_exact(3))
            .zip(out.chunks_exact_mut(3))
        {
            p.copy_from_slice(&leg.fk([q[0], q[1], q[2]]));
        }
    }

    /// Joint angles of one stance into `out`; `stance` indexes error messages.
    fn ik_stance(&self, feet: &[f64], out: &mut [f64], stance: Option<usize>) -> Result<()> {
        let n = self.legs.len();
        for (k, ((leg, p), q)) in self
            .legs
            .iter()
            .zip(feet.chunks_exact(3))
            .zip(out.chunks_exact_mut(3))
            .enumerate()
        {
            let at = stance.map(|s| s * n + k);
            q.copy_from_slice(&leg.ik_at([p[0], p[1], p[2]], at)?);
        }
        Ok(())
    }

    /// Forward kinematics of every leg over many stances, in parallel.
    ///
    /// `angles` is row-major `(n, n_legs, 3)` (coxa, femur, tibia per leg, radians);
    /// returns the foot tips, row-major `(n, n_legs, 3)`, metres, body frame.
    pub fn fk_batch(&self, angles: &[f64]) -> Result<Vec<f64>> {
        let per = 3 * self.legs.len();
        check_len("angles", angles.len(), per, "(n, n_legs, 3)")?;
        check_finite("angles", angles)?;
        let mut out = vec![0.0; angles.len()];
        out.par_chunks_mut(per)
            .zip(angles.par_chunks(per))
            .with_min_len(MIN_STANCES_PER_TASK)
            .for_each(|(o, a)| self.fk_stance(a, o));
        Ok(out)
    }

    /// Inverse kinematics into a caller's buffer: `feet` and `out` row-major
    /// `(n, n_legs, 3)`. Serial; no allocation. Errors as [`Hexapod::ik_batch`].
    pub fn ik_into(&self, feet: &[f64], out: &mut [f64]) -> Result<()> {
        let per = 3 * self.legs.len();
        let n = check_len("targets", feet.len(), per, "(n, n_legs, 3)")?;
        if out.len() != feet.len() {
            return Err(Error::shape(
                "out",
                format!("{} values, as many as targets", feet.len()),
                format!("{} values", out.len()),
            ));
        }
        for (s, (f, o)) in feet
            .chunks_exact(per)
            .zip(out.chunks_exact_mut(per))
            .enumerate()
        {
            self.ik_stance(f, o, (n > 1).then_some(s))?;
        }
        Ok(())
    }

    /// Inverse kinematics of every leg over many stances, in parallel.
    ///
    /// `feet` is row-major `(n, n_legs, 3)` of foot-tip targets (body frame, metres);
    /// returns joint angles `(n, n_legs, 3)`, radians. The first unreachable target
    /// (lowest flat index `targets[stance * n_legs + leg]`) is reported, naming the leg.
    pub fn ik_batch(&self, feet: &[f64]) -> Result<Vec<f64>> {
        let per = 3 * self.legs.len();
        let n = check_len("targets", feet.len(), per, "(n, n_legs, 3)")?;
        let mut out = vec![0.0; feet.len()];
        let first_error = out
            .par_chunks_mut(per)
            .zip(feet.par_chunks(per))
            .enumerate()
            .with_min_len(MIN_STANCES_PER_TASK)
            .filter_map(|(s, (o, f))| {
                self.ik_stance(f, o, (n > 1).then_some(s))
                    .err()
                    .map(|e| (s, e))
            })
            .min_by_key(|(s, _)| *s);
        match first_error {
            Some((_, e)) => Err(e),
            None => Ok(out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn zero_angles_put_the_foot_below_the_knee() {
        let h = Hexapod::phantomx();
        let ml = &h.legs()[2]; // mounted at (0, 0.1, 0), pointing +y
        let p = ml.fk([0.0, 0.0, 0.0]);
        assert!(close(p, [0.0, 0.1 + 0.052 + 0.066, -0.133], 1e-12), "{p:?}");
        // femur lifted by 90 degrees: the femur points up, the tibia outwards
        let p = ml.fk([0.0, std::f64::consts::FRAC_PI_2, 0.0]);
        assert!(close(p, [0.0, 0.1 + 0.052 + 0.133, 0.066], 1e-12), "{p:?}");
    }

    #[test]
    fn ik_inverts_fk_on_the_knee_up_branch() {
        let h = Hexapod::phantomx();
        for leg in h.legs() {
            for q in [[0.3, 0.4, -1.0], [-1.0, 1.2, -1.4], [0.0, -0.3, 0.2]] {
                let p = leg.fk(q);
                let back = leg.ik(p).unwrap();
                assert!(close(leg.fk(back), p, 1e-12), "{q:?} -> {back:?}");
            }
        }
    }

    #[test]
    fn unreachable_targets_name_the_leg_and_the_target() {
        let h = Hexapod::phantomx();
        let e = h.legs()[1].ik([1.0, -1.0, 0.0]).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("leg FR") && msg.contains("out of reach"),
            "{msg}"
        );
        assert!(msg.contains("(1, -1, 0) m"), "{msg}");
        // reachable by length, but the coxa would have to turn backwards
        let e = h.legs()[2].ik([0.0, -0.05, -0.1]).unwrap_err().to_string();
        assert!(e.contains("leg ML") && e.contains("coxa angle"), "{e}");
    }

    #[test]
    fn batch_reports_the_first_failing_target() {
        let h = Hexapod::phantomx();
        let q: Vec<f64> = (0..3 * 18).map(|i| 0.01 * (i % 7) as f64).collect();
        let mut feet = h.fk_batch(&q).unwrap();
        let angles = h.ik_batch(&feet).unwrap();
        let again = h.fk_batch(&angles).unwrap();
        assert!(feet.iter().zip(&again).all(|(a, b)| (a - b).abs() < 1e-12));
        feet[3 * 14] = 5.0; // stance 2, leg 2 (ML)
        feet[3 * 16] = 5.0;
        let e = h.ik_batch(&feet).unwrap_err().to_string();
        assert!(e.contains("targets[14] (leg ML)"), "{e}");
        assert!(matches!(h.fk_batch(&q[..5]), Err(Error::Shape { .. })));
    }

    #[test]
    fn bad_geometry_is_a_config_error() {
        let e = LegGeometry::new("X", [0.0; 3], 0.0, 0.05, -1.0, 0.1, PHANTOMX_LIMITS);
        assert!(matches!(e, Err(Error::Config { .. })));
        let e = LegGeometry::new("X", [0.0; 3], 0.0, 0.05, 0.1, 0.1, [[1.0, -1.0]; 3]);
        assert!(e.unwrap_err().to_string().contains("coxa limits"));
    }
}
