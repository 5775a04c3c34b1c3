//! Which shape pairs are checked against each other and which shapes
//! against the floor: adjacent bodies never, pairs allowed by the spec or an
//! SRDF never, and shapes whose place or height no joint changes once.

use std::collections::HashSet;

use nalgebra::Vector3;

use crate::collision::Shape;
use crate::model::{Joint, Link};
use crate::urdf::chain::Graph;
use crate::urdf::{ChainSpec, UrdfError};

/// The link pairs never checked (indices into the model's links, smaller
/// first) and the links never checked against the floor.
pub(super) struct Allowed {
    pub(super) links: HashSet<(usize, usize)>,
    pub(super) floor: HashSet<usize>,
}

/// The pairs allowed by [`ChainSpec::allowed_pairs`] (`floor` names the
/// floor plane; any other unknown name is an error) and by the SRDF (whose
/// links must be links of the URDF; those outside the model are ignored).
pub(super) fn allowed(
    g: &Graph<'_>,
    links: &[Link],
    spec: &ChainSpec,
) -> Result<Allowed, UrdfError> {
    let mut allowed_self: HashSet<(usize, usize)> = HashSet::new();
    let mut floor_allowed: HashSet<usize> = HashSet::new();
    for (a, b) in &spec.allowed_pairs {
        let find = |n: &str| -> Result<Option<usize>, UrdfError> {
            if n == "floor" {
                return Ok(None);
            }
            links
                .iter()
                .position(|l| l.name == n)
                .map(Some)
                .ok_or_else(|| UrdfError::UnknownAllowedLink(n.to_owned()))
        };
        match (find(a)?, find(b)?) {
            (Some(x), Some(y)) => {
                allowed_self.insert((x.min(y), x.max(y)));
            }
            (Some(x), None) | (None, Some(x)) => {
                floor_allowed.insert(x);
            }
            (None, None) => {}
        }
    }
    if let Some(srdf) = &spec.srdf {
        for p in &srdf.pairs {
            for name in [&p.link1, &p.link2] {
                if !g.links.contains_key(name.as_str()) {
                    return Err(UrdfError::UnknownSrdfLink {
                        path: srdf.path.clone(),
                        line: p.line,
                        link: name.clone(),
                    });
                }
            }
            // Links of the URDF outside the model have no shapes to skip.
            let find = |n: &str| links.iter().position(|l| l.name == n);
            if let (Some(x), Some(y)) = (find(&p.link1), find(&p.link2)) {
                allowed_self.insert((x.min(y), x.max(y)));
            }
        }
    }
    Ok(Allowed {
        links: allowed_self,
        floor: floor_allowed,
    })
}

/// Every pair of shapes on bodies two or more apart whose links are not an
/// allowed pair.
pub(super) fn self_pairs(shapes: &[Shape], allowed: &HashSet<(usize, usize)>) -> Vec<(u16, u16)> {
    let mut self_pairs = Vec::new();
    for i in 0..shapes.len() {
        for k in i + 1..shapes.len() {
            let (si, sk) = (&shapes[i], &shapes[k]);
            if si.body.abs_diff(sk.body) < 2 {
                continue;
            }
            let key = (si.link.min(sk.link), si.link.max(sk.link));
            if allowed.contains(&key) {
                continue;
            }
            self_pairs.push((i as u16, k as u16));
        }
    }
    self_pairs
}

/// Marks the shapes whose place depends on no joint (see [`Shape`]'s
/// `fixed`): those of the base body, set at construction, and these.
pub(super) fn fix_on_axis(shapes: &mut [Shape], joints: &[Joint]) {
    // Shapes of the first body on the first joint's rotation axis keep their
    // place for every q: their body pose at q = 0 stands for all.
    if let Some(j0) = joints.first()
        && j0.kind.is_rotational()
    {
        let on_axis = |p: &Vector3<f64>| p.cross(&j0.axis).norm() <= 1e-12;
        for s in shapes.iter_mut().filter(|s| s.body == 1) {
            let (seg_a, seg_b, _) = s.capsule();
            if s.box_half().is_none() && s.hull().is_none() && on_axis(&seg_a) && on_axis(&seg_b) {
                s.fixed = Some(j0.origin);
            }
        }
    }
}

/// The shapes checked against the floor: those off the base body whose link
/// is not allowed to touch it and that can come low.
pub(super) fn floor_shapes(
    shapes: &[Shape],
    joints: &[Joint],
    spec: &ChainSpec,
    floor_allowed: &HashSet<usize>,
) -> Vec<u16> {
    // A shape of the first body turning about a vertical axis keeps its
    // height at every q: one that clears the floor at q = 0 always does.
    let never_low = |s: &Shape| -> bool {
        let (Some(j0), Some(fz)) = (joints.first(), spec.floor_z) else {
            return false;
        };
        s.body == 1
            && j0.kind.is_rotational()
            && (j0.origin.rot * j0.axis).xy().norm() <= 1e-12
            && s.lowest_z(&j0.origin) >= fz + spec.margin
    };
    shapes
        .iter()
        .enumerate()
        .filter(|(_, s)| s.body != 0 && !floor_allowed.contains(&s.link) && !never_low(s))
        .map(|(i, _)| i as u16)
        .collect()
}
