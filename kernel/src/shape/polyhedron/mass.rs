//! Exact mass properties of a rounded polyhedron (closed form): the swept body is the disjoint
//! union of the core, one prism (slab) on each face, one cylindrical wedge on each edge and one
//! spherical sector (cap) at each vertex; their volumes and first and second moments add up.
//! Also the principal axes of a symmetric tensor (cyclic Jacobi). See `docs/polyhedra.md`.
//!
//! Calls only the shape's own queries ([`super`]).

use super::{ConvexPolyhedron, MAX_EDGES};
use core::f64::consts::PI;
use glam::{DMat3, DVec3};

/// Zeroth, first and second moments of a body: `∫dV`, `∫x dV`, `∫x xᵀ dV`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Moments {
    pub volume: f64,
    pub first: DVec3,
    pub second: DMat3,
    pub core_volume: f64,
    pub core_area: f64,
    pub mean_curvature: f64,
}

#[inline]
pub(super) fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[inline]
fn sym_outer(a: DVec3, b: DVec3) -> DMat3 {
    outer(a, b) + outer(b, a)
}

impl ConvexPolyhedron {
    /// Exact moments of the swept body in its current coordinates.
    pub(super) fn moments(&self) -> Moments {
        let r = self.rounding;
        let verts = self.vertices();
        let mut vol = 0.0;
        let mut first = DVec3::ZERO;
        let mut second = DMat3::ZERO;
        // Core: fan tetrahedra from the origin.
        let mut core_volume = 0.0;
        let mut core_area = 0.0;
        for f in 0..self.face_count() {
            let fv = self.face_vertices(f);
            let p0 = verts[fv[0] as usize];
            let nrm = self.normals[f];
            let mut area = 0.0;
            let mut pf = DVec3::ZERO;
            let mut qf = DMat3::ZERO;
            for k in 1..fv.len() - 1 {
                let p1 = verts[fv[k] as usize];
                let p2 = verts[fv[k + 1] as usize];
                let v6 = p0.dot(p1.cross(p2));
                let tv = v6 / 6.0;
                let s = p0 + p1 + p2;
                core_volume += tv;
                first += s * (tv / 4.0);
                second +=
                    (outer(p0, p0) + outer(p1, p1) + outer(p2, p2) + outer(s, s)) * (tv / 20.0);
                // Face polygon integrals (for the slab).
                let a = 0.5 * (p1 - p0).cross(p2 - p0).dot(nrm);
                area += a;
                pf += s * (a / 3.0);
                qf += (outer(p0, p0) + outer(p1, p1) + outer(p2, p2) + outer(s, s)) * (a / 12.0);
            }
            core_area += area;
            // Face slab: x = y + t n, t ∈ [0, r].
            vol += area * r;
            first += pf * r + nrm * (area * r * r / 2.0);
            second += qf * r
                + sym_outer(pf, nrm) * (r * r / 2.0)
                + outer(nrm, nrm) * (area * r * r * r / 3.0);
        }
        vol += core_volume;
        // Edge wedges.
        let mut phis = [0.0f64; MAX_EDGES];
        let mut c1s = [DVec3::ZERO; MAX_EDGES];
        let mut mean_curvature = 0.0;
        for (i, e) in self.edges().iter().enumerate() {
            let a = verts[e.vertices[0] as usize];
            let b = verts[e.vertices[1] as usize];
            let d = b - a;
            let l = d.length();
            let u = d / l;
            let e1 = self.normals[e.faces[0] as usize];
            let n2 = self.normals[e.faces[1] as usize];
            let e2 = u.cross(e1);
            let phi = libm::atan2(n2.dot(e2), n2.dot(e1)).max(0.0);
            let (s, c) = (libm::sin(phi), libm::cos(phi));
            let c1 = e1 * s + e2 * (1.0 - c);
            phis[i] = phi;
            c1s[i] = c1;
            mean_curvature += 0.5 * l * phi;
            let s2 = libm::sin(2.0 * phi);
            let c2 = outer(e1, e1) * (phi / 2.0 + s2 / 4.0)
                + outer(e2, e2) * (phi / 2.0 - s2 / 4.0)
                + sym_outer(e1, e2) * (s * s / 2.0);
            let y1 = a * l + u * (l * l / 2.0);
            let y2 =
                outer(a, a) * l + sym_outer(a, u) * (l * l / 2.0) + outer(u, u) * (l * l * l / 3.0);
            let w = phi * r * r / 2.0;
            vol += w * l;
            first += y1 * w + c1 * (l * r * r * r / 3.0);
            second +=
                y2 * w + sym_outer(y1, c1) * (r * r * r / 3.0) + c2 * (l * r * r * r * r / 4.0);
        }
        // Vertex caps.
        for v in 0..self.nv as usize {
            let p = verts[v];
            // Solid angle of the normal cone: 2π − Σ face angles at v.
            let mut omega = 2.0 * PI;
            for &f in self.vertex_faces(v) {
                let fv = self.face_vertices(f as usize);
                let k = fv.iter().position(|&x| x as usize == v).unwrap_or(0);
                let prev = verts[fv[(k + fv.len() - 1) % fv.len()] as usize];
                let next = verts[fv[(k + 1) % fv.len()] as usize];
                let (x, y) = (prev - p, next - p);
                omega -= libm::atan2(x.cross(y).length(), x.dot(y));
            }
            let mut d1 = DVec3::ZERO;
            let mut d2 = DMat3::from_diagonal(DVec3::splat(omega / 3.0));
            for &e in self.vertex_edges(v) {
                let ed = self.edges[e as usize];
                let other = if ed.vertices[0] as usize == v {
                    ed.vertices[1]
                } else {
                    ed.vertices[0]
                };
                let u = (verts[other as usize] - p).normalize();
                d1 -= u * (phis[e as usize] / 2.0);
                d2 -= outer(c1s[e as usize] / 3.0, u);
            }
            let d2 = (d2 + d2.transpose()) * 0.5;
            let w = omega * r * r * r / 3.0;
            vol += w;
            first += p * w + d1 * (r * r * r * r / 4.0);
            second += outer(p, p) * w
                + sym_outer(p, d1) * (r * r * r * r / 4.0)
                + d2 * (r * r * r * r * r / 5.0);
        }
        Moments {
            volume: vol,
            first,
            second,
            core_volume,
            core_area,
            mean_curvature,
        }
    }

    /// Full inertia tensor per unit density about the body origin (for tests), m⁵.
    pub fn inertia_tensor_unit_density(&self) -> DMat3 {
        let m = self.moments();
        let c = m.first / m.volume;
        let jc = m.second - outer(c, c) * m.volume;
        let tr = jc.x_axis.x + jc.y_axis.y + jc.z_axis.z;
        DMat3::from_diagonal(DVec3::splat(tr)) - jc
    }

    /// Centroid of the swept body in the body frame (zero up to rounding; for tests).
    pub fn centroid(&self) -> DVec3 {
        let m = self.moments();
        m.first / m.volume
    }
}

/// Rotation whose columns are the principal axes of the symmetric tensor `j` (cyclic Jacobi).
/// A tensor already diagonal to 1e-13 of its trace keeps the identity (isotropic bodies such as
/// the regular tetrahedron keep their construction axes).
pub(super) fn principal_axes(j: &DMat3) -> DMat3 {
    let mut a = [[0.0f64; 3]; 3];
    for (r, row) in a.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = 0.5 * (j.col(c)[r] + j.col(r)[c]);
        }
    }
    let scale = libm::fabs(a[0][0]) + libm::fabs(a[1][1]) + libm::fabs(a[2][2]);
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..64 {
        let off = libm::fabs(a[0][1]) + libm::fabs(a[0][2]) + libm::fabs(a[1][2]);
        if off <= 1e-13 * scale {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if libm::fabs(a[p][q]) <= 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (libm::fabs(theta) + libm::sqrt(theta * theta + 1.0));
            let c = 1.0 / libm::sqrt(t * t + 1.0);
            let s = t * c;
            for row in a.iter_mut() {
                let akp = row[p];
                let akq = row[q];
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let vp = row[p];
                let vq = row[q];
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // v[row][col]: columns are eigenvectors.
    DMat3::from_cols(
        DVec3::new(v[0][0], v[1][0], v[2][0]),
        DVec3::new(v[0][1], v[1][1], v[2][1]),
        DVec3::new(v[0][2], v[1][2], v[2][2]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_topology_and_volume() {
        let c = ConvexPolyhedron::cube(1.0, 0.0).unwrap();
        assert_eq!(c.vertices().len(), 8);
        assert_eq!(c.face_count(), 6);
        assert_eq!(c.edges().len(), 12);
        assert!((c.volume() - 8.0).abs() < 1e-12);
        let r = 0.1;
        let c = ConvexPolyhedron::cube(1.0, r).unwrap();
        let steiner =
            8.0 + 24.0 * r + 0.5 * 12.0 * 2.0 * (PI / 2.0) * r * r + 4.0 / 3.0 * PI * r * r * r;
        assert!(
            (c.volume() - steiner).abs() < 1e-12,
            "{} {}",
            c.volume(),
            steiner
        );
    }
}
