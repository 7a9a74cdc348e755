//! The narrow phase for [`TerrainSurface`]: ball-vs-surface contact manifolds computed on
//! the grid, every other pair left to parry's default dispatcher (chain it after this).

use std::cell::RefCell;

use rapier3d::parry::query::details::ShapeCastOptions;
use rapier3d::parry::query::details::{NormalConstraints, TypedWorkspaceData, WorkspaceData};
use rapier3d::parry::query::{
    ClosestPoints, Contact, ContactManifold, ContactManifoldsWorkspace, NonlinearRigidMotion,
    PersistentQueryDispatcher, QueryDispatcher, ShapeCastHit, ShapeDistance, ShapeIntersection,
    TrackedContact, Unsupported,
};
use rapier3d::parry::shape::{PackedFeatureId, Shape};
use rapier3d::prelude::{Pose, Real, Vector};

use crate::surface::{SurfaceContact, TerrainSurface};

thread_local! {
    /// Candidate triangles and contact regions of the current ball, reused.
    static SCRATCH: RefCell<(Vec<SurfaceContact>, Vec<SurfaceContact>)> =
        const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Ball-vs-[`TerrainSurface`] contacts; `Unsupported` for everything else.
#[derive(Debug, Clone, Copy, Default)]
pub struct SurfaceDispatcher;

/// Marks a pair as composite for rapier: its manifold list is rebuilt every update, so
/// the solver's contact graph must be too (rapier does that for pairs with a workspace).
#[derive(Debug, Clone, Copy)]
struct SurfaceWorkspace;

impl WorkspaceData for SurfaceWorkspace {
    fn as_typed_workspace_data(&self) -> TypedWorkspaceData<'_> {
        TypedWorkspaceData::Custom
    }

    fn clone_dyn(&self) -> Box<dyn WorkspaceData> {
        Box::new(*self)
    }
}

/// The surface and the ball of a pair, and whether the ball is the first shape.
fn surface_ball<'a>(
    g1: &'a dyn Shape,
    g2: &'a dyn Shape,
) -> Option<(&'a TerrainSurface, f32, bool)> {
    let as_surface = |g: &'a dyn Shape| g.as_shape::<TerrainSurface>();
    if let (Some(s), Some(b)) = (as_surface(g1), g2.as_ball()) {
        return Some((s, b.radius, false));
    }
    if let (Some(b), Some(s)) = (g1.as_ball(), as_surface(g2)) {
        return Some((s, b.radius, true));
    }
    None
}

impl QueryDispatcher for SurfaceDispatcher {
    fn intersection_test(
        &self,
        _pos12: &Pose,
        _g1: &dyn Shape,
        _g2: &dyn Shape,
    ) -> Result<ShapeIntersection, Unsupported> {
        Err(Unsupported)
    }

    fn distance(
        &self,
        _pos12: &Pose,
        _g1: &dyn Shape,
        _g2: &dyn Shape,
    ) -> Result<ShapeDistance, Unsupported> {
        Err(Unsupported)
    }

    fn contact(
        &self,
        _pos12: &Pose,
        _g1: &dyn Shape,
        _g2: &dyn Shape,
        _prediction: Real,
    ) -> Result<Option<Contact>, Unsupported> {
        Err(Unsupported)
    }

    fn closest_points(
        &self,
        _pos12: &Pose,
        _g1: &dyn Shape,
        _g2: &dyn Shape,
        _max_dist: Real,
    ) -> Result<ClosestPoints, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes(
        &self,
        _pos12: &Pose,
        _local_vel12: Vector,
        _g1: &dyn Shape,
        _g2: &dyn Shape,
        _options: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes_nonlinear(
        &self,
        _motion1: &NonlinearRigidMotion,
        _g1: &dyn Shape,
        _motion2: &NonlinearRigidMotion,
        _g2: &dyn Shape,
        _start_time: Real,
        _end_time: Real,
        _stop_at_penetration: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }
}

impl<ManifoldData, ContactData> PersistentQueryDispatcher<ManifoldData, ContactData>
    for SurfaceDispatcher
where
    ManifoldData: Default + Clone + Send + Sync,
    ContactData: Default + Copy + Send + Sync,
{
    /// One single-point manifold per contact region of the ball; each new region takes
    /// the solver's warm-start data of the previous step's region with the nearest normal.
    fn contact_manifolds(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold<ManifoldData, ContactData>>,
        workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        let Some((surface, radius, ball_first)) = surface_ball(g1, g2) else {
            return Err(Unsupported);
        };
        if workspace.is_none() {
            *workspace = Some(SurfaceWorkspace.into());
        }
        // The ball's pose in the surface's frame.
        let ball_pose = if ball_first { pos12.inverse() } else { *pos12 };
        // Buffers reused across calls on this thread: the narrow phase runs this for every
        // wheel at every physics step.
        let regions = SCRATCH.with_borrow_mut(|(scratch, regions)| {
            surface.ball_contacts(ball_pose.translation, radius, prediction, scratch, regions);
            std::mem::take(regions)
        });
        let old = std::mem::take(manifolds);
        for c in &regions {
            // Normal and points in each shape's frame (1: surface, 2: ball, unflipped).
            let n_surface = c.normal;
            let n_ball = ball_pose.rotation.inverse() * -n_surface;
            let p_ball = n_ball * radius;
            let contact = TrackedContact::flipped(
                c.point,
                p_ball,
                PackedFeatureId::face(c.triangle),
                PackedFeatureId::face(0),
                c.distance - radius,
                ball_first,
            );
            let mut m = ContactManifold::with_data(0, 0, ManifoldData::default());
            (m.local_n1, m.local_n2) = if ball_first {
                (n_ball, n_surface)
            } else {
                (n_surface, n_ball)
            };
            let warm = old
                .iter()
                .filter(|o| !o.points.is_empty())
                .max_by(|a, b| {
                    a.local_n1
                        .dot(m.local_n1)
                        .total_cmp(&b.local_n1.dot(m.local_n1))
                })
                .filter(|o| o.local_n1.dot(m.local_n1) > 0.9);
            let mut contact = contact;
            if let Some(o) = warm {
                contact.data = o.points[0].data;
            }
            m.points.push(contact);
            manifolds.push(m);
        }
        SCRATCH.with_borrow_mut(|(_, r)| *r = regions);
        Ok(())
    }

    fn contact_manifold_convex_convex(
        &self,
        _pos12: &Pose,
        _g1: &dyn Shape,
        _g2: &dyn Shape,
        _normal_constraints1: Option<&dyn NormalConstraints>,
        _normal_constraints2: Option<&dyn NormalConstraints>,
        _prediction: Real,
        _manifold: &mut ContactManifold<ManifoldData, ContactData>,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }
}
