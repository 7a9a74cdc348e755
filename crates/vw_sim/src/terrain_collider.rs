//! Turning a [`Heightmap`] into a rapier collider.
//!
//! Two representations, both exact over the (optionally resampled) map's triangulation,
//! two triangles per grid cell: rapier's native heightfield (no per-triangle storage,
//! constant-time cell lookup) and a triangle mesh with internal-edge fixing (the default:
//! its BVH prunes far better under the wide chassis box). `vw bench sim --tradeoff`
//! measures both (see `docs/BENCHMARKS.md`).

use std::sync::Arc;

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use vw_terrain::Heightmap;

use crate::error::{Result, SimError};
use crate::surface::TerrainSurface;

/// Terrain collider representation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TerrainShape {
    /// rapier's heightfield (with internal-edge fixing).
    HeightField,
    /// A triangle mesh of the same grid (with internal-edge fixing). Default: its BVH
    /// culls the triangles under the chassis box much better (about 2x faster on the
    /// stage-4 course, see `docs/BENCHMARKS.md`).
    #[default]
    TriMesh,
    /// The same triangles as [`TerrainShape::TriMesh`], with the wheels' (ball) contacts
    /// computed on the grid by our own narrow phase ([`crate::surface`]) instead of
    /// parry's mesh queries. Wheels only: the chassis box keeps a triangle-mesh copy
    /// (`chassis_cell_size` must be set).
    Surface,
}

impl std::str::FromStr for TerrainShape {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "heightfield" | "height_field" => Ok(Self::HeightField),
            "trimesh" | "tri_mesh" => Ok(Self::TriMesh),
            "surface" => Ok(Self::Surface),
            other => Err(format!(
                "unknown terrain shape {other:?} (heightfield, trimesh, surface)"
            )),
        }
    }
}

/// How the terrain collides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainColliderConfig {
    /// Representation; default [`TerrainShape::TriMesh`].
    pub shape: TerrainShape,
    /// Coulomb friction of the ground; default 1.0 (rubber on rock/wood, dry).
    pub friction: f32,
    /// Restitution; default 0.
    pub restitution: f32,
    /// If set, the collider samples the map (bilinearly) on a grid about this many metres
    /// apart instead of using the map's own grid, when that is finer; default 0.02. The
    /// paper-scale maps have 1 cm cells; rocks are ~0.3 m, and collision cost grows with
    /// the number of cells under the wheels and chassis.
    pub cell_size: Option<f32>,
    /// If set, the chassis box collides with a second, coarser copy of the terrain on a
    /// grid this many metres apart (the wheels keep `cell_size`); default 0.04. Box vs
    /// triangle tests under the 0.42 x 0.18 m chassis are half of all the physics time
    /// on a 2 cm grid; belly contact with 0.3 m rocks does not need 2 cm detail.
    pub chassis_cell_size: Option<f32>,
}

/// Membership of the terrain the wheels touch.
const G_TERRAIN: Group = Group::GROUP_1;
/// Membership of the wheels.
const G_WHEELS: Group = Group::GROUP_2;
/// Membership of the coarse terrain copy the chassis touches.
const G_CHASSIS_TERRAIN: Group = Group::GROUP_3;
/// Membership of the chassis.
const G_CHASSIS: Group = Group::GROUP_4;

/// Collision groups of the wheels: touch only the (fine) terrain, not each other.
pub(crate) const WHEEL_GROUPS: InteractionGroups =
    InteractionGroups::new(G_WHEELS, G_TERRAIN, InteractionTestMode::And);
/// Collision groups of the chassis: touch whichever terrain accepts them.
pub(crate) const CHASSIS_GROUPS: InteractionGroups = InteractionGroups::new(
    G_CHASSIS,
    G_TERRAIN.union(G_CHASSIS_TERRAIN),
    InteractionTestMode::And,
);

impl Default for TerrainColliderConfig {
    fn default() -> Self {
        Self {
            shape: TerrainShape::TriMesh,
            friction: 1.0,
            restitution: 0.0,
            cell_size: Some(0.02),
            chassis_cell_size: Some(0.04),
        }
    }
}

impl TerrainColliderConfig {
    /// Builds the collider for `map` (z up, the map's x/y in world metres).
    pub fn build(&self, map: &Heightmap) -> Result<Collider> {
        vw_range::non_negative("terrain.friction", self.friction)?;
        vw_range::unit("terrain.restitution", self.restitution)?;
        if self.shape == TerrainShape::Surface && self.chassis_cell_size.is_none() {
            return Err(SimError::InvalidConfig {
                field: "terrain.chassis_cell_size".into(),
                value: "unset".into(),
                reason: "must be set with shape = \"surface\" (the chassis box collides with a mesh copy)".into(),
            });
        }
        let filter = if self.chassis_cell_size.is_some() {
            G_WHEELS
        } else {
            G_WHEELS.union(G_CHASSIS)
        };
        self.collider(
            map,
            self.cell_size,
            "terrain.cell_size",
            InteractionGroups::new(G_TERRAIN, filter, InteractionTestMode::And),
        )
    }

    /// The coarse copy of the terrain the chassis collides with, if configured.
    pub fn build_chassis(&self, map: &Heightmap) -> Result<Option<Collider>> {
        let Some(cell) = self.chassis_cell_size else {
            return Ok(None);
        };
        let shape = match self.shape {
            TerrainShape::Surface => TerrainShape::TriMesh,
            other => other,
        };
        Self { shape, ..*self }
            .collider(
                map,
                Some(cell),
                "terrain.chassis_cell_size",
                InteractionGroups::new(G_CHASSIS_TERRAIN, G_CHASSIS, InteractionTestMode::And),
            )
            .map(Some)
    }

    fn collider(
        &self,
        map: &Heightmap,
        cell: Option<f32>,
        field: &str,
        groups: InteractionGroups,
    ) -> Result<Collider> {
        let resampled = resample(map, cell, field)?;
        let map = resampled.as_ref().unwrap_or(map);
        let builder = match self.shape {
            TerrainShape::HeightField => heightfield(map),
            TerrainShape::TriMesh => trimesh(map)?,
            TerrainShape::Surface => {
                ColliderBuilder::new(SharedShape(Arc::new(TerrainSurface::new(map))))
            }
        };
        Ok(builder
            .friction(self.friction)
            .restitution(self.restitution)
            .collision_groups(groups)
            .build())
    }
}

/// The map resampled to `cell`, if that is coarser than the map's own grid.
fn resample(map: &Heightmap, cell: Option<f32>, field: &str) -> Result<Option<Heightmap>> {
    let Some(cell) = cell else {
        return Ok(None);
    };
    vw_range::positive(field, cell)?;
    let [dx, dy] = map.cell_size();
    if cell <= dx.max(dy) * 1.01 {
        return Ok(None);
    }
    let [ex, ey] = map.extent();
    let n = |e: f32| ((e / cell).round() as usize).max(1) + 1;
    Heightmap::from_fn(n(ex), n(ey), [ex, ey], |x, y| map.height_at_clamped(x, y))
        .map(Some)
        .map_err(|e| SimError::Terrain(e.to_string()))
}

/// parry's 3D heightfield is y-up with rows along z and columns along x, centred on the
/// origin and spanning `scale.x` by `scale.z`. Rotating it +90 deg about x maps its y
/// (height) to our z and its z to our -y, so heightfield row `i` is map row `ny-1-i`.
fn heightfield(map: &Heightmap) -> ColliderBuilder {
    let (nx, ny) = (map.nx(), map.ny());
    let h = map.heights();
    // Column-major (i + j * nrows), rows = local z, columns = x.
    let mut data = Vec::with_capacity(nx * ny);
    for j in 0..nx {
        for i in 0..ny {
            data.push(h[(ny - 1 - i) * nx + j]);
        }
    }
    let heights = Array2::new(ny, nx, data);
    let [ex, ey] = map.extent();
    ColliderBuilder::heightfield_with_flags(
        heights,
        Vector::new(ex, 1.0, ey),
        HeightFieldFlags::FIX_INTERNAL_EDGES,
    )
    .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
}

fn trimesh(map: &Heightmap) -> Result<ColliderBuilder> {
    let (nx, ny) = (map.nx(), map.ny());
    let h = map.heights();
    let mut vertices = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let [x, y] = map.sample_position(ix, iy);
            vertices.push(Vector::new(x, y, h[iy * nx + ix]));
        }
    }
    let mut indices = Vec::with_capacity(2 * (nx - 1) * (ny - 1));
    let idx = |ix: usize, iy: usize| (iy * nx + ix) as u32;
    for iy in 0..ny - 1 {
        for ix in 0..nx - 1 {
            let (a, b, c, d) = (
                idx(ix, iy),
                idx(ix + 1, iy),
                idx(ix + 1, iy + 1),
                idx(ix, iy + 1),
            );
            // Counter-clockwise seen from above: normals point up.
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    ColliderBuilder::trimesh_with_flags(vertices, indices, TriMeshFlags::FIX_INTERNAL_EDGES)
        .map_err(|e| SimError::Terrain(format!("cannot build terrain mesh: {e}")))
}
