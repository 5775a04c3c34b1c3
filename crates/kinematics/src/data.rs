//! The per-thread workspace.

use nalgebra::{SMatrix, Vector3};

use crate::model::{MAX_DOF, Model};
use crate::spatial::Pose;

/// A joint vector of at most [`MAX_DOF`] entries, stored inline.
#[derive(Clone, Copy, PartialEq)]
pub struct JointVec {
    len: u8,
    v: [f64; MAX_DOF],
}

impl JointVec {
    /// `n` zeros. Panics if `n > MAX_DOF`.
    pub fn zeros(n: usize) -> Self {
        assert!(n <= MAX_DOF, "{n} joints exceed MAX_DOF = {MAX_DOF}");
        Self {
            len: n as u8,
            v: [0.0; MAX_DOF],
        }
    }

    /// A copy of `q`. Panics if `q.len() > MAX_DOF`.
    pub fn from_slice(q: &[f64]) -> Self {
        let mut out = Self::zeros(q.len());
        out.v[..q.len()].copy_from_slice(q);
        out
    }
}

impl std::ops::Deref for JointVec {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.v[..self.len as usize]
    }
}

impl std::ops::DerefMut for JointVec {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.v[..self.len as usize]
    }
}

impl std::fmt::Debug for JointVec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// The per-thread workspace of a [`Model`]: body placements, the Jacobian
/// and solver scratch. Make one with [`Model::new_data`]; it is plain stack
/// data (a few KiB), so the algorithms that fill it allocate nothing.
#[derive(Clone)]
pub struct Data {
    /// Body frames in the base frame: `bodies[0]` is the base (identity),
    /// `bodies[i]` the child of joint `i - 1`.
    pub(crate) bodies: [Pose; MAX_DOF + 1],
    /// Joint axes in the base frame.
    pub(crate) axes: [Vector3<f64>; MAX_DOF],
    pub(crate) tcp: Pose,
    /// Jacobian of the TCP, `Frame::BaseAligned`; first `n` columns used.
    pub(crate) jac: SMatrix<f64, 6, MAX_DOF>,
}

impl Data {
    pub(crate) fn new(_model: &Model) -> Self {
        Self {
            bodies: [Pose::IDENTITY; MAX_DOF + 1],
            axes: [Vector3::zeros(); MAX_DOF],
            tcp: Pose::IDENTITY,
            jac: SMatrix::zeros(),
        }
    }

    /// The TCP pose in the base frame from the last
    /// [`forward_kinematics`](crate::forward_kinematics) call.
    pub fn tcp(&self) -> &Pose {
        &self.tcp
    }

    /// The frame of body `i` in the base frame (0 = base, `i` = child of
    /// joint `i - 1`) from the last forward kinematics call.
    pub fn body(&self, i: usize) -> &Pose {
        &self.bodies[i]
    }
}

impl Model {
    /// A fresh per-thread workspace for this model.
    pub fn new_data(&self) -> Data {
        Data::new(self)
    }
}
