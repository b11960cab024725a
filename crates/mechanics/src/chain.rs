//! A planar serial chain: segments joined end to end, the first pinned at a
//! base point, each oriented by an absolute angle that is an affine function
//! of the generalised coordinates, `θ = A q + θ₀`.
//!
//! Segment `k` runs from its proximal joint `p_k` to its distal joint
//! `p_{k+1} = p_k + L_k e(θ_k)`, with `e(θ) = (cos θ, sin θ)` and the normal
//! `n(θ) = (−sin θ, cos θ)`. A point fixed on segment `k` at local
//! coordinates `s = (s_along, s_normal)` sits at `p_k + s₀ e(θ_k) + s₁ n(θ_k)`.

use crate::ad::Real;
use smallvec::{smallvec, SmallVec};

/// One rigid segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Name used in model files and reports.
    pub name: String,
    /// Joint-to-joint length (m).
    pub length: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in segment coordinates (m): along the segment from the
    /// proximal joint, and normal to it.
    pub com: [f64; 2],
    /// Moment of inertia about the centre of mass (kg m²).
    pub inertia: f64,
}

/// A point fixed on a segment, in that segment's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Attachment {
    /// Index of the segment.
    pub segment: usize,
    /// Local coordinates (along, normal) from the proximal joint (m).
    pub local: [f64; 2],
}

/// A named point (wrist, toe, …).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPoint {
    /// Name.
    pub name: String,
    /// Where it is fixed.
    pub at: Attachment,
}

/// A point mass without rotational inertia (hand, barbell).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    /// Where it is fixed.
    pub at: Attachment,
    /// Mass (kg).
    pub mass: f64,
}

/// A constant force in world axes acting at a point (a carried load).
#[derive(Debug, Clone, PartialEq)]
pub struct PointForce {
    /// Where it acts.
    pub at: Attachment,
    /// Force (N), world axes.
    pub force: [f64; 2],
}

/// A planar serial chain with its loads.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Names of the generalised coordinates, in order.
    pub coordinates: Vec<String>,
    /// Segments from the base outward.
    pub segments: Vec<Segment>,
    /// `A`, row-major, `segments × coordinates`: `θ = A q + θ₀`.
    pub angle_map: Vec<f64>,
    /// `θ₀` (rad).
    pub angle_offset: Vec<f64>,
    /// Position of the first joint (m).
    pub base: [f64; 2],
    /// Gravitational acceleration (m/s²), world axes.
    pub gravity: [f64; 2],
    /// Point masses.
    pub point_masses: Vec<PointMass>,
    /// Constant point forces.
    pub point_forces: Vec<PointForce>,
    /// Named points.
    pub points: Vec<NamedPoint>,
}

/// Rotates local `s` by θ given `e(θ)`, `n(θ)`: `s₀ e + s₁ n`.
#[inline]
fn rotate<T: Real>(s: [f64; 2], e: [T; 2], n: [T; 2]) -> [T; 2] {
    [e[0] * s[0] + n[0] * s[1], e[1] * s[0] + n[1] * s[1]]
}

#[inline]
fn cross<T: Real>(a: [T; 2], b: [T; 2]) -> T {
    a[0] * b[1] - a[1] * b[0]
}

/// Absolute angles, rates and accelerations of every segment and the joint
/// positions, velocities and accelerations: the forward pass.
/// Per-segment values on the stack for chains of up to 8 segments: the
/// derivatives evaluate the dynamics once per dual direction, and heap
/// buffers here were a tenth of Ipopt's run time (malloc and free, `perf` on
/// the sagittal arm at N_t = 2048).
type PerSegment<T> = SmallVec<[T; 8]>;

struct Kinematics<T> {
    e: PerSegment<[T; 2]>,
    n: PerSegment<[T; 2]>,
    rate: PerSegment<T>,
    accel: PerSegment<T>,
    joint: PerSegment<[T; 2]>,
    joint_vel: PerSegment<[T; 2]>,
    joint_acc: PerSegment<[T; 2]>,
}

impl Chain {
    /// Number of generalised coordinates `N_d`.
    pub fn n_dof(&self) -> usize {
        self.coordinates.len()
    }

    /// Index of a named point.
    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.points.iter().position(|p| p.name == name)
    }

    fn map_angles<T: Real>(&self, q: &[T], offset: bool) -> PerSegment<T> {
        let nd = self.n_dof();
        (0..self.segments.len())
            .map(|k| {
                let row = &self.angle_map[k * nd..(k + 1) * nd];
                let start = T::cst(if offset { self.angle_offset[k] } else { 0.0 });
                row.iter()
                    .zip(q)
                    .filter(|(a, _)| **a != 0.0)
                    .fold(start, |s, (a, qi)| s + *qi * *a)
            })
            .collect()
    }

    fn kinematics<T: Real>(&self, q: &[T], v: &[T], a: &[T]) -> Kinematics<T> {
        let theta = self.map_angles(q, true);
        let rate = self.map_angles(v, false);
        let accel = self.map_angles(a, false);
        let ns = self.segments.len();
        let zero = T::cst(0.0);
        let mut k = Kinematics {
            e: PerSegment::with_capacity(ns),
            n: PerSegment::with_capacity(ns),
            rate,
            accel,
            joint: smallvec![[T::cst(self.base[0]), T::cst(self.base[1])]],
            joint_vel: smallvec![[zero, zero]],
            joint_acc: smallvec![[zero, zero]],
        };
        for (i, seg) in self.segments.iter().enumerate() {
            let (c, s) = (theta[i].cos(), theta[i].sin());
            let e = [c, s];
            let n = [-s, c];
            let (w, wd) = (k.rate[i], k.accel[i]);
            let l = seg.length;
            let p = k.joint[i];
            let pv = k.joint_vel[i];
            let pa = k.joint_acc[i];
            k.joint.push([p[0] + e[0] * l, p[1] + e[1] * l]);
            k.joint_vel
                .push([pv[0] + n[0] * w * l, pv[1] + n[1] * w * l]);
            let (tang, cent) = (wd * l, w * w * l);
            k.joint_acc.push([
                pa[0] + n[0] * tang - e[0] * cent,
                pa[1] + n[1] * tang - e[1] * cent,
            ]);
            k.e.push(e);
            k.n.push(n);
        }
        k
    }

    /// Position, velocity and acceleration of a point fixed on a segment.
    fn point_motion<T: Real>(kin: &Kinematics<T>, at: &Attachment) -> ([T; 2], [T; 2], [T; 2]) {
        let i = at.segment;
        let (e, n) = (kin.e[i], kin.n[i]);
        let r = rotate(at.local, e, n);
        // d/dt (R s) = θ̇ R J s with J s = (−s₁, s₀); R J s = (−n, e) applied = n s₀ − e s₁.
        let rj = rotate([-at.local[1], at.local[0]], e, n);
        let (w, wd) = (kin.rate[i], kin.accel[i]);
        let (p, pv, pa) = (kin.joint[i], kin.joint_vel[i], kin.joint_acc[i]);
        let pos = [p[0] + r[0], p[1] + r[1]];
        let vel = [pv[0] + rj[0] * w, pv[1] + rj[1] * w];
        let acc = [
            pa[0] + rj[0] * wd - r[0] * (w * w),
            pa[1] + rj[1] * wd - r[1] * (w * w),
        ];
        (pos, vel, acc)
    }

    /// Every mass-carrying body: segment centres of mass and point masses,
    /// with their mass.
    fn bodies(&self) -> impl Iterator<Item = (Attachment, f64)> + '_ {
        let segs = self.segments.iter().enumerate().map(|(k, s)| {
            (
                Attachment {
                    segment: k,
                    local: s.com,
                },
                s.mass,
            )
        });
        segs.chain(self.point_masses.iter().map(|p| (p.at.clone(), p.mass)))
    }

    /// Inverse dynamics: the generalised forces `M(q) a + f(q, v) − p(q)`
    /// that the actuators must supply for accelerations `a`, written once for
    /// any scalar (so that duals give exact derivatives).
    ///
    /// Backward recursion: the force that segments `k+1..` exert on `k` and
    /// the moment about joint `k` give the generalised force of the absolute
    /// angle `θ_k`; `A` maps those to the coordinates.
    pub fn inverse_dynamics<T: Real>(&self, q: &[T], v: &[T], a: &[T], out: &mut [T]) {
        let kin = self.kinematics(q, v, a);
        let ns = self.segments.len();
        let zero = T::cst(0.0);
        // Net "inertial minus applied" force on each segment and its moment about the proximal joint.
        let mut force: PerSegment<[T; 2]> = smallvec![[zero, zero]; ns];
        let mut moment: PerSegment<T> = (0..ns)
            .map(|k| kin.accel[k] * self.segments[k].inertia)
            .collect();
        let g = self.gravity;
        for (at, m) in self.bodies() {
            if m == 0.0 {
                continue;
            }
            let (pos, _, acc) = Self::point_motion(&kin, &at);
            let f = [(acc[0] - T::cst(g[0])) * m, (acc[1] - T::cst(g[1])) * m];
            let p = kin.joint[at.segment];
            let arm = [pos[0] - p[0], pos[1] - p[1]];
            let k = at.segment;
            force[k] = [force[k][0] + f[0], force[k][1] + f[1]];
            moment[k] = moment[k] + cross(arm, f);
        }
        for pf in &self.point_forces {
            let (pos, _, _) = Self::point_motion(&kin, &pf.at);
            let k = pf.at.segment;
            let p = kin.joint[k];
            let arm = [pos[0] - p[0], pos[1] - p[1]];
            let f = [T::cst(pf.force[0]), T::cst(pf.force[1])];
            force[k] = [force[k][0] - f[0], force[k][1] - f[1]];
            moment[k] = moment[k] - cross(arm, f);
        }
        let mut tau: PerSegment<T> = smallvec![zero; ns];
        let mut distal = [zero, zero];
        for k in (0..ns).rev() {
            let l = self.segments[k].length;
            let link = [kin.e[k][0] * l, kin.e[k][1] * l];
            tau[k] = moment[k] + cross(link, distal);
            distal = [distal[0] + force[k][0], distal[1] + force[k][1]];
        }
        let nd = self.n_dof();
        for (j, o) in out.iter_mut().enumerate().take(nd) {
            *o = (0..ns)
                .filter(|&k| self.angle_map[k * nd + j] != 0.0)
                .fold(zero, |s, k| s + tau[k] * self.angle_map[k * nd + j]);
        }
    }

    /// The force that the proximal joint of `segment` exerts on it, holding
    /// that segment and everything beyond it (world axes, N): the sum of
    /// `m (r̈ − g)` over those bodies minus the applied point forces on them.
    /// `segment = 0` is the base pin's reaction on the whole chain.
    pub fn joint_reaction<T: Real>(&self, segment: usize, q: &[T], v: &[T], a: &[T]) -> [T; 2] {
        let kin = self.kinematics(q, v, a);
        let mut total = [T::cst(0.0), T::cst(0.0)];
        for (at, m) in self.bodies() {
            if at.segment < segment || m == 0.0 {
                continue;
            }
            let (_, _, acc) = Self::point_motion(&kin, &at);
            total[0] = total[0] + (acc[0] - T::cst(self.gravity[0])) * m;
            total[1] = total[1] + (acc[1] - T::cst(self.gravity[1])) * m;
        }
        for pf in self.point_forces.iter().filter(|p| p.at.segment >= segment) {
            total[0] = total[0] - T::cst(pf.force[0]);
            total[1] = total[1] - T::cst(pf.force[1]);
        }
        total
    }

    /// The base pin's reaction on the chain, [`Chain::joint_reaction`] of segment 0.
    pub fn base_reaction<T: Real>(&self, q: &[T], v: &[T], a: &[T]) -> [T; 2] {
        self.joint_reaction(0, q, v, a)
    }

    /// Kinetic plus potential energy (gravity and the constant point forces), J.
    pub fn energy(&self, q: &[f64], v: &[f64]) -> f64 {
        let zeros = vec![0.0; q.len()];
        let kin = self.kinematics(q, v, &zeros);
        let mut e = 0.0;
        for (k, seg) in self.segments.iter().enumerate() {
            e += 0.5 * seg.inertia * kin.rate[k] * kin.rate[k];
        }
        for (at, m) in self.bodies() {
            let (pos, vel, _) = Self::point_motion(&kin, &at);
            e += 0.5 * m * (vel[0] * vel[0] + vel[1] * vel[1])
                - m * (pos[0] * self.gravity[0] + pos[1] * self.gravity[1]);
        }
        for pf in &self.point_forces {
            let (pos, _, _) = Self::point_motion(&kin, &pf.at);
            e -= pos[0] * pf.force[0] + pos[1] * pf.force[1];
        }
        e
    }

    /// Relative joint angles `φ_k = θ_k − θ_{k−1}` (`θ_0` alone for the base), rad.
    pub fn joint_angles(&self, q: &[f64]) -> Vec<f64> {
        let theta = self.segment_angles(q);
        (0..theta.len())
            .map(|k| {
                if k == 0 {
                    theta[0]
                } else {
                    theta[k] - theta[k - 1]
                }
            })
            .collect()
    }

    /// Absolute segment angles θ = A q + θ₀, rad.
    pub fn segment_angles(&self, q: &[f64]) -> Vec<f64> {
        self.map_angles(q, true).into_vec()
    }

    /// The Lagrangian `T − V` (kinetic minus potential energy of gravity and
    /// the constant point forces): an independent route to the equations of
    /// motion, used to test [`Chain::inverse_dynamics`].
    pub fn lagrangian<T: Real>(&self, q: &[T], v: &[T]) -> T {
        let zeros = vec![T::cst(0.0); q.len()];
        let kin = self.kinematics(q, v, &zeros);
        let mut kinetic = T::cst(0.0);
        let mut potential = T::cst(0.0);
        for (k, seg) in self.segments.iter().enumerate() {
            kinetic = kinetic + kin.rate[k] * kin.rate[k] * (0.5 * seg.inertia);
        }
        for (at, m) in self.bodies() {
            let (pos, vel, _) = Self::point_motion(&kin, &at);
            kinetic = kinetic + (vel[0] * vel[0] + vel[1] * vel[1]) * (0.5 * m);
            potential = potential - (pos[0] * self.gravity[0] + pos[1] * self.gravity[1]) * m;
        }
        for pf in &self.point_forces {
            let (pos, _, _) = Self::point_motion(&kin, &pf.at);
            potential = potential - (pos[0] * pf.force[0] + pos[1] * pf.force[1]);
        }
        kinetic - potential
    }

    /// Position and velocity of a named point.
    pub fn point_state<T: Real>(&self, point: usize, q: &[T], v: &[T]) -> ([T; 2], [T; 2]) {
        let zeros = vec![T::cst(0.0); q.len()];
        let kin = self.kinematics(q, v, &zeros);
        let (p, vel, _) = Self::point_motion(&kin, &self.points[point].at);
        (p, vel)
    }

    /// Positions of all joints, base first, distal end of the last segment last.
    pub fn joint_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let zeros = vec![0.0; q.len()];
        self.kinematics(q, &zeros, &zeros).joint.into_vec()
    }

    /// Whole-body centre of mass position and velocity.
    pub fn center_of_mass(&self, q: &[f64], v: &[f64]) -> ([f64; 2], [f64; 2]) {
        let zeros = vec![0.0; q.len()];
        let kin = self.kinematics(q, v, &zeros);
        let (mut p, mut w, mut total) = ([0.0; 2], [0.0; 2], 0.0);
        for (at, m) in self.bodies() {
            let (pos, vel, _) = Self::point_motion(&kin, &at);
            for d in 0..2 {
                p[d] += m * pos[d];
                w[d] += m * vel[d];
            }
            total += m;
        }
        if total > 0.0 {
            for d in 0..2 {
                p[d] /= total;
                w[d] /= total;
            }
        }
        (p, w)
    }
}
