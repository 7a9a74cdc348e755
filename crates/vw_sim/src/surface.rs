//! The terrain as a rapier collider of our own: a regular grid of heights, two triangles
//! per cell (the same triangulation as the triangle-mesh collider), whose ball contacts
//! are computed directly on the grid instead of through a BVH and per-triangle manifolds.
//!
//! A ball's cells are found by index from its position, cells that cannot come within
//! reach are skipped by their highest corner, and the closest point of each remaining
//! triangle is exact. Contacts of one ball are merged by normal, one per distinct contact
//! region (ground, rock face), so the solver sees one contact where the surface is
//! smooth and two in a crease, as with a continuous surface.

use std::sync::Arc;

use rapier3d::parry::bounding_volume::{Aabb, BoundingSphere};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::parry::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use rapier3d::parry::shape::{FeatureId, Shape, ShapeType, Triangle, TypedShape};
use rapier3d::prelude::{Real, Vector};
use vw_terrain::Heightmap;

/// Contacts of one ball whose normals differ by less than this (cosine) merge into one.
const MERGE_COS: f32 = 0.9;
/// At most this many contact regions per ball.
pub(crate) const MAX_REGIONS: usize = 3;

/// One point of the surface near a ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SurfaceContact {
    /// Closest point on the surface (terrain frame).
    pub point: Vector,
    /// Unit normal from the surface toward the ball's centre.
    pub normal: Vector,
    /// Distance from the ball's centre to the surface (negative: centre below it).
    pub distance: f32,
    /// Triangle index (`2 * cell + k`).
    pub triangle: u32,
}

/// Heights on a regular grid, with each cell's highest corner for pruning.
#[derive(Debug, Clone)]
struct Grid {
    nx: usize,
    ny: usize,
    x0: f32,
    y0: f32,
    dx: f32,
    dy: f32,
    heights: Vec<f32>,
    /// Highest of each cell's four corners, `(nx - 1) * (ny - 1)`.
    cell_max: Vec<f32>,
    min_z: f32,
    max_z: f32,
}

/// The terrain surface shape (see the module docs). Cloning shares the grid.
#[derive(Debug, Clone)]
pub struct TerrainSurface {
    grid: Arc<Grid>,
}

impl TerrainSurface {
    /// The surface of `map` on its own grid (at least 2 x 2 samples).
    pub fn new(map: &Heightmap) -> Self {
        let (nx, ny) = (map.nx(), map.ny());
        let [dx, dy] = map.cell_size();
        let [x0, y0] = map.sample_position(0, 0);
        let heights = map.heights().to_vec();
        let mut cell_max = Vec::with_capacity((nx - 1) * (ny - 1));
        for iy in 0..ny - 1 {
            for ix in 0..nx - 1 {
                let h = |i: usize, j: usize| heights[j * nx + i];
                let m = h(ix, iy)
                    .max(h(ix + 1, iy))
                    .max(h(ix, iy + 1))
                    .max(h(ix + 1, iy + 1));
                cell_max.push(m);
            }
        }
        let (min_z, max_z) = (map.min(), map.max());
        let grid = Grid {
            nx,
            ny,
            x0,
            y0,
            dx,
            dy,
            heights,
            cell_max,
            min_z,
            max_z,
        };
        Self {
            grid: Arc::new(grid),
        }
    }

    /// Triangle `k` (0 or 1) of cell `(ix, iy)`: `[a, b, c]` or `[a, c, d]` with `a` the
    /// cell's lower-left corner, counter-clockwise seen from above.
    fn triangle(&self, ix: usize, iy: usize, k: usize) -> Triangle {
        let g = &*self.grid;
        let v = |i: usize, j: usize| {
            Vector::new(
                g.x0 + i as f32 * g.dx,
                g.y0 + j as f32 * g.dy,
                g.heights[j * g.nx + i],
            )
        };
        let (a, c) = (v(ix, iy), v(ix + 1, iy + 1));
        if k == 0 {
            Triangle::new(a, v(ix + 1, iy), c)
        } else {
            Triangle::new(a, c, v(ix, iy + 1))
        }
    }

    /// Cell index range (inclusive) covering `[lo, hi]` along one axis.
    fn cell_range(
        lo: f32,
        hi: f32,
        origin: f32,
        step: f32,
        cells: usize,
    ) -> Option<(usize, usize)> {
        let a = ((lo - origin) / step).floor();
        let b = ((hi - origin) / step).floor();
        if b < 0.0 || a > (cells - 1) as f32 || !(a.is_finite() && b.is_finite()) {
            return None;
        }
        Some((a.max(0.0) as usize, (b as usize).min(cells - 1)))
    }

    /// Height of the triangulated surface at `(x, y)`; `None` off the grid.
    fn height(&self, x: f32, y: f32) -> Option<f32> {
        let g = &*self.grid;
        let (u, v) = ((x - g.x0) / g.dx, (y - g.y0) / g.dy);
        let max_u = (g.nx - 1) as f32;
        let max_v = (g.ny - 1) as f32;
        if !(u >= 0.0 && v >= 0.0 && u <= max_u && v <= max_v) {
            return None;
        }
        let (ix, iy) = ((u as usize).min(g.nx - 2), (v as usize).min(g.ny - 2));
        let (fu, fv) = (u - ix as f32, v - iy as f32);
        let h = |i: usize, j: usize| g.heights[j * g.nx + i];
        let (a, c) = (h(ix, iy), h(ix + 1, iy + 1));
        // Triangle [a, b, c] below the diagonal (fu >= fv), [a, c, d] above it.
        Some(if fu >= fv {
            a + fu * (h(ix + 1, iy) - a) + fv * (c - h(ix + 1, iy))
        } else {
            a + fv * (h(ix, iy + 1) - a) + fu * (c - h(ix, iy + 1))
        })
    }

    /// Every triangle within `reach` of `centre`, with its closest point, appended to
    /// `out` (cleared first). Distances are negative when the centre is under the
    /// surface (then every normal points toward the surface, the way out).
    fn near_triangles(&self, centre: Vector, reach: f32, out: &mut Vec<SurfaceContact>) {
        out.clear();
        let g = &*self.grid;
        let inside = self
            .height(centre.x, centre.y)
            .is_some_and(|h| centre.z < h);
        if centre.z - reach > g.max_z {
            return;
        }
        let Some((ix0, ix1)) =
            Self::cell_range(centre.x - reach, centre.x + reach, g.x0, g.dx, g.nx - 1)
        else {
            return;
        };
        let Some((iy0, iy1)) =
            Self::cell_range(centre.y - reach, centre.y + reach, g.y0, g.dy, g.ny - 1)
        else {
            return;
        };
        for iy in iy0..=iy1 {
            let (ylo, yhi) = (g.y0 + iy as f32 * g.dy, g.y0 + (iy + 1) as f32 * g.dy);
            let ddy = (ylo - centre.y).max(centre.y - yhi).max(0.0);
            for ix in ix0..=ix1 {
                let (xlo, xhi) = (g.x0 + ix as f32 * g.dx, g.x0 + (ix + 1) as f32 * g.dx);
                let ddx = (xlo - centre.x).max(centre.x - xhi).max(0.0);
                let d2 = ddx * ddx + ddy * ddy;
                if d2 > reach * reach {
                    continue;
                }
                // The lowest point of the reach sphere over this cell.
                let floor = centre.z - (reach * reach - d2).sqrt();
                if g.cell_max[iy * (g.nx - 1) + ix] < floor {
                    continue;
                }
                for k in 0..2 {
                    let tri = self.triangle(ix, iy, k);
                    if let Some(c) = closest_on(&tri, centre, inside)
                        && c.distance.abs() <= reach
                    {
                        let id = 2 * (iy * (g.nx - 1) + ix) + k;
                        out.push(SurfaceContact {
                            triangle: id as u32,
                            ..c
                        });
                    }
                }
            }
        }
    }

    /// The contact regions of a ball of `radius` at `centre` (terrain frame) that come
    /// within `prediction` of the surface: the closest point of each region, nearest
    /// first, at most [`MAX_REGIONS`]. `scratch` is reused between calls.
    pub(crate) fn ball_contacts(
        &self,
        centre: Vector,
        radius: f32,
        prediction: f32,
        scratch: &mut Vec<SurfaceContact>,
        out: &mut Vec<SurfaceContact>,
    ) {
        out.clear();
        self.near_triangles(centre, radius + prediction, scratch);
        scratch.sort_by(|a, b| a.distance.abs().total_cmp(&b.distance.abs()));
        for c in scratch.iter() {
            if out.len() == MAX_REGIONS {
                break;
            }
            if out.iter().all(|o| o.normal.dot(c.normal) < MERGE_COS) {
                out.push(*c);
            }
        }
    }

    /// The closest surface point to `pt` found by widening the search until it is
    /// provably the closest (the vertical distance bounds it from above on the map).
    fn closest_point(&self, pt: Vector) -> Option<SurfaceContact> {
        let g = &*self.grid;
        let mut reach = (pt.z - g.min_z)
            .abs()
            .max(pt.z - g.max_z)
            .max(g.dx.max(g.dy));
        let mut scratch = Vec::new();
        let span = (g.nx as f32 * g.dx).hypot(g.ny as f32 * g.dy) + (g.max_z - g.min_z);
        loop {
            self.near_triangles(pt, reach, &mut scratch);
            if let Some(best) = scratch
                .iter()
                .min_by(|a, b| a.distance.abs().total_cmp(&b.distance.abs()))
            {
                return Some(*best);
            }
            if reach > 2.0 * span + pt.length() {
                return None;
            }
            reach *= 2.0;
        }
    }
}

/// The closest point of `tri` to `p`, with the normal from the surface toward `p` and
/// the distance, both reversed when `p` is `inside` the terrain (under the surface).
fn closest_on(tri: &Triangle, p: Vector, inside: bool) -> Option<SurfaceContact> {
    let q = closest_point_on_triangle(tri, p);
    let face = tri.normal()?;
    let d = p - q;
    let len = d.length();
    let normal = if len > 1e-7 {
        if inside { -d / len } else { d / len }
    } else {
        face
    };
    Some(SurfaceContact {
        point: q,
        normal,
        distance: if inside { -len } else { len },
        triangle: 0,
    })
}

/// Closest point of a triangle to `p` (Ericson, *Real-Time Collision Detection* 5.1.5).
fn closest_point_on_triangle(t: &Triangle, p: Vector) -> Vector {
    let (a, b, c) = (t.a, t.b, t.c);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

impl PointQuery for TerrainSurface {
    fn project_local_point(&self, pt: Vector, solid: bool) -> PointProjection {
        self.project_local_point_and_get_feature(pt)
            .0
            .with_solid(solid, pt)
    }

    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        match self.closest_point(pt) {
            Some(c) => (
                PointProjection::new(c.distance < 0.0, c.point),
                FeatureId::Face(c.triangle),
            ),
            None => (PointProjection::new(false, pt), FeatureId::Unknown),
        }
    }
}

/// A solid projection of a point inside the surface is the point itself.
trait WithSolid {
    fn with_solid(self, solid: bool, pt: Vector) -> Self;
}

impl WithSolid for PointProjection {
    fn with_solid(self, solid: bool, pt: Vector) -> Self {
        if solid && self.is_inside {
            PointProjection::new(true, pt)
        } else {
            self
        }
    }
}

impl RayCast for TerrainSurface {
    /// The first triangle the ray crosses: cells are walked in order along the ray's
    /// horizontal path (every cell of a vertical ray's column at once).
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        solid: bool,
    ) -> Option<RayIntersection> {
        let g = &*self.grid;
        let end = ray.point_at(max_time_of_impact.min(1e6));
        let (lo, hi) = (ray.origin.min(end), ray.origin.max(end));
        let (ix0, ix1) = Self::cell_range(lo.x, hi.x, g.x0, g.dx, g.nx - 1)?;
        let (iy0, iy1) = Self::cell_range(lo.y, hi.y, g.y0, g.dy, g.ny - 1)?;
        let mut best: Option<RayIntersection> = None;
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                for k in 0..2 {
                    let tri = self.triangle(ix, iy, k);
                    let hit = tri.cast_local_ray_and_get_normal(ray, max_time_of_impact, solid);
                    if let Some(mut h) = hit
                        && best.is_none_or(|b| h.time_of_impact < b.time_of_impact)
                    {
                        h.feature = FeatureId::Face((2 * (iy * (g.nx - 1) + ix) + k) as u32);
                        best = Some(h);
                    }
                }
            }
        }
        best
    }
}

impl Shape for TerrainSurface {
    fn compute_local_aabb(&self) -> Aabb {
        let g = &*self.grid;
        Aabb::new(
            Vector::new(g.x0, g.y0, g.min_z),
            Vector::new(
                g.x0 + (g.nx - 1) as f32 * g.dx,
                g.y0 + (g.ny - 1) as f32 * g.dy,
                g.max_z,
            ),
        )
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.compute_local_aabb().bounding_sphere()
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, _scale: Vector, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        None
    }

    /// The terrain is static: no mass.
    fn mass_properties(&self, _density: Real) -> MassProperties {
        MassProperties::new(Vector::ZERO, 0.0, Vector::ZERO)
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.grid.dx.min(self.grid.dy)
    }

    fn ccd_angular_thickness(&self) -> Real {
        std::f32::consts::FRAC_PI_4
    }
}

impl TerrainSurface {
    /// The triangle with index `t`, for tests.
    #[cfg(test)]
    fn triangle_by_id(&self, t: u32) -> Triangle {
        let cells_x = self.grid.nx - 1;
        let cell = t as usize / 2;
        self.triangle(cell % cells_x, cell / cells_x, t as usize % 2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bumpy() -> Heightmap {
        Heightmap::from_fn(41, 31, [0.8, 0.6], |x, y| {
            0.05 * (9.0 * x).sin() * (7.0 * y).cos() + if x > 0.1 { 0.06 } else { 0.0 }
        })
        .unwrap()
    }

    /// Brute force over every triangle agrees with the pruned search.
    #[test]
    fn ball_contacts_find_the_closest_triangle_of_the_whole_surface() {
        let map = bumpy();
        let s = TerrainSurface::new(&map);
        let n = 2 * (map.nx() - 1) * (map.ny() - 1);
        let (mut scratch, mut out) = (Vec::new(), Vec::new());
        for i in 0..200 {
            let f = i as f32;
            let centre = Vector::new(
                0.35 * (0.37 * f).sin(),
                0.25 * (0.53 * f).cos(),
                0.06 * (0.29 * f).sin() + 0.06,
            );
            s.ball_contacts(centre, 0.06, 0.01, &mut scratch, &mut out);
            let inside = s.height(centre.x, centre.y).is_some_and(|h| centre.z < h);
            let brute = (0..n as u32)
                .filter_map(|t| closest_on(&s.triangle_by_id(t), centre, inside))
                .min_by(|a, b| a.distance.abs().total_cmp(&b.distance.abs()));
            let brute = brute.unwrap();
            if brute.distance.abs() <= 0.07 {
                let got = out.first().expect("a contact within reach");
                assert!(
                    (got.distance - brute.distance).abs() < 1e-5,
                    "{i}: {got:?} {brute:?}"
                );
            } else {
                assert!(out.is_empty(), "{i}: {out:?}");
            }
        }
    }

    #[test]
    fn a_ball_against_a_step_touches_the_ground_and_the_face() {
        // A 6 cm step at x = 0.1 m on a 2 cm grid; a ball of 6 cm resting on the low side
        // against it.
        let map = Heightmap::from_fn(41, 31, [0.8, 0.6], |x, _| if x > 0.1 { 0.06 } else { 0.0 })
            .unwrap();
        let s = TerrainSurface::new(&map);
        let (mut scratch, mut out) = (Vec::new(), Vec::new());
        s.ball_contacts(
            Vector::new(0.06, 0.0, 0.061),
            0.06,
            0.005,
            &mut scratch,
            &mut out,
        );
        assert_eq!(out.len(), 2, "{out:?}");
        assert!(out.iter().any(|c| c.normal.z > 0.99), "ground: {out:?}");
        assert!(
            out.iter().any(|c| c.normal.x < -0.5),
            "the face pushes back: {out:?}"
        );
    }

    #[test]
    fn point_and_ray_queries_agree_with_the_surface_height() {
        let map = bumpy();
        let s = TerrainSurface::new(&map);
        let hit = s
            .cast_local_ray_and_get_normal(
                &Ray::new(Vector::new(0.13, -0.07, 1.0), Vector::new(0.0, 0.0, -1.0)),
                10.0,
                true,
            )
            .unwrap();
        let h = map.height_at(0.13, -0.07).unwrap();
        assert!(
            (1.0 - hit.time_of_impact - h).abs() < 0.01,
            "{} vs {h}",
            hit.time_of_impact
        );
        let below = s.project_local_point(Vector::new(0.13, -0.07, h - 0.01), false);
        assert!(below.is_inside);
        let above = s.project_local_point(Vector::new(0.13, -0.07, h + 0.2), false);
        assert!(!above.is_inside && (above.point.z - h).abs() < 0.05);
    }
}
