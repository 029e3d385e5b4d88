//! The scene's primitives as structure-of-arrays buffers, built once per render from the
//! scene model for the packet tracer: one buffer per kind, one array per parameter
//! (spheres as `cx[] cy[] cz[] r2[]`, triangles as `v0 v1 v2` coordinate arrays, …), so a
//! traversal loop reads plain floats, chases no pointer and calls no trait object. Each
//! kind holds its world-space primitives apart from the transformed ones, which keep their
//! object-space parameters and world-to-object map (also as arrays); consecutive ones
//! that share a map (a mesh's faces) form a span, into whose space a packet is carried
//! once; the spans keep the scene model's order, the order the reference tracer tests in.
//!
//! Traversal ([`Soa::closest`], [`Soa::occluded`]) runs one packet of rays against every
//! primitive with the lane-generic `hit` kernels of [`crate::geometry`], the very
//! functions the reference tracer calls on one lane.

use std::ops::Range;

use crate::geometry::{Cuboid, Cylinder, Plane, Sphere, Triangle};
use crate::geometry::{MISS, Shape, boxes, cylinder, plane, sphere, triangle};
use crate::math::lanes::{Affine, LaneMask, Lanes, Rays, V3};
use crate::scene::{Hit, Kind, Object, Objects};

/// One kind's primitives as arrays, and its lane-generic intersection test.
pub trait Primitives: Default {
    type Shape: Shape;
    fn push(&mut self, shape: &Self::Shape);
    fn len(&self) -> usize;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Kernel of primitive `i`: each lane's nearest `t` in `(0, t_max)`, else [`MISS`].
    fn hit<L: Lanes>(&self, i: usize, rays: &Rays<V3<L>>, t_max: L) -> L;
}

#[inline(always)]
fn v3<L: Lanes>(x: &[f32], y: &[f32], z: &[f32], i: usize) -> V3<L> {
    V3::new(L::splat(x[i]), L::splat(y[i]), L::splat(z[i]))
}

#[derive(Clone, Debug, Default)]
pub struct Spheres {
    pub cx: Vec<f32>,
    pub cy: Vec<f32>,
    pub cz: Vec<f32>,
    /// Squared radii.
    pub r2: Vec<f32>,
}

impl Primitives for Spheres {
    type Shape = Sphere;
    fn push(&mut self, s: &Sphere) {
        self.cx.push(s.center.x);
        self.cy.push(s.center.y);
        self.cz.push(s.center.z);
        self.r2.push(s.radius * s.radius);
    }
    fn len(&self) -> usize {
        self.r2.len()
    }
    #[inline(always)]
    fn hit<L: Lanes>(&self, i: usize, rays: &Rays<V3<L>>, t_max: L) -> L {
        let center = v3(&self.cx, &self.cy, &self.cz, i);
        sphere::hit(center, L::splat(self.r2[i]), rays, t_max)
    }
}

#[derive(Clone, Debug, Default)]
pub struct Planes {
    pub nx: Vec<f32>,
    pub ny: Vec<f32>,
    pub nz: Vec<f32>,
    pub d: Vec<f32>,
}

impl Primitives for Planes {
    type Shape = Plane;
    fn push(&mut self, p: &Plane) {
        self.nx.push(p.normal.x);
        self.ny.push(p.normal.y);
        self.nz.push(p.normal.z);
        self.d.push(p.d);
    }
    fn len(&self) -> usize {
        self.d.len()
    }
    #[inline(always)]
    fn hit<L: Lanes>(&self, i: usize, rays: &Rays<V3<L>>, t_max: L) -> L {
        let normal = v3(&self.nx, &self.ny, &self.nz, i);
        plane::hit(normal, L::splat(self.d[i]), rays, t_max)
    }
}

/// Axis-aligned boxes (rotated ones are these under a transform).
#[derive(Clone, Debug, Default)]
pub struct Boxes {
    pub min: [Vec<f32>; 3],
    pub max: [Vec<f32>; 3],
}

impl Primitives for Boxes {
    type Shape = Cuboid;
    fn push(&mut self, b: &Cuboid) {
        for axis in 0..3 {
            self.min[axis].push(b.min[axis]);
            self.max[axis].push(b.max[axis]);
        }
    }
    fn len(&self) -> usize {
        self.min[0].len()
    }
    #[inline(always)]
    fn hit<L: Lanes>(&self, i: usize, rays: &Rays<V3<L>>, t_max: L) -> L {
        let [x0, y0, z0] = &self.min;
        let [x1, y1, z1] = &self.max;
        boxes::hit(v3(x0, y0, z0, i), v3(x1, y1, z1, i), rays, t_max)
    }
}

#[derive(Clone, Debug, Default)]
pub struct Cylinders {
    pub cx: Vec<f32>,
    pub cy: Vec<f32>,
    pub cz: Vec<f32>,
    pub r2: Vec<f32>,
    pub half_height: Vec<f32>,
    pub open: Vec<bool>,
}

impl Primitives for Cylinders {
    type Shape = Cylinder;
    fn push(&mut self, c: &Cylinder) {
        self.cx.push(c.center.x);
        self.cy.push(c.center.y);
        self.cz.push(c.center.z);
        self.r2.push(c.radius * c.radius);
        self.half_height.push(c.half_height);
        self.open.push(c.open);
    }
    fn len(&self) -> usize {
        self.r2.len()
    }
    #[inline(always)]
    fn hit<L: Lanes>(&self, i: usize, rays: &Rays<V3<L>>, t_max: L) -> L {
        let center = v3(&self.cx, &self.cy, &self.cz, i);
        let (r2, h) = (L::splat(self.r2[i]), L::splat(self.half_height[i]));
        cylinder::hit(center, r2, h, self.open[i], rays, t_max)
    }
}

/// Triangles as their three vertices (the watertight test needs them, not edges).
#[derive(Clone, Debug, Default)]
pub struct Triangles {
    pub v0: [Vec<f32>; 3],
    pub v1: [Vec<f32>; 3],
    pub v2: [Vec<f32>; 3],
}

impl Primitives for Triangles {
    type Shape = Triangle;
    fn push(&mut self, t: &Triangle) {
        for axis in 0..3 {
            self.v0[axis].push(t.v0[axis]);
            self.v1[axis].push(t.v1[axis]);
            self.v2[axis].push(t.v2[axis]);
        }
    }
    fn len(&self) -> usize {
        self.v0[0].len()
    }
    #[inline(always)]
    fn hit<L: Lanes>(&self, i: usize, rays: &Rays<V3<L>>, t_max: L) -> L {
        let [vx, vy, vz] = &self.v0;
        let [ax, ay, az] = &self.v1;
        let [bx, by, bz] = &self.v2;
        triangle::hit(
            v3(vx, vy, vz, i),
            v3(ax, ay, az, i),
            v3(bx, by, bz, i),
            rays,
            t_max,
        )
    }
}

/// World-to-object maps as twelve arrays, `m[c][r][i]` = row r of column c of map i.
#[derive(Clone, Debug, Default)]
pub struct Affines {
    m: [[Vec<f32>; 3]; 4],
}

impl Affines {
    fn push(&mut self, a: &Affine) {
        for (col, values) in self.m.iter_mut().zip(&a.cols) {
            for (row, &v) in col.iter_mut().zip(values) {
                row.push(v);
            }
        }
    }

    #[inline(always)]
    fn get(&self, i: usize) -> Affine {
        Affine {
            cols: self.m.each_ref().map(|c| c.each_ref().map(|r| r[i])),
        }
    }
}

/// The primitives of one kind: those in world space, and those under a transform.
#[derive(Clone, Debug, Default)]
pub struct KindBuffer<P> {
    pub world: P,
    /// Index in the scene model's list of this kind, per world-space primitive.
    pub world_index: Vec<u32>,
    pub placed: P,
    pub placed_index: Vec<u32>,
    pub to_object: Affines,
    /// Both lists in the scene model's order, as spans of consecutive primitives: world
    /// ones, or placed ones that share one transform (a mesh's faces, say), so that a
    /// packet is carried into their space once per span. Traversed in this order, the
    /// primitives are tested in the order the reference tracer tests them, and of two
    /// hits at exactly the same distance (coincident surfaces) both keep the first.
    pub spans: Vec<Span>,
}

/// The rows of `span` of a buffer of `primitives` and their `index`, bounded by both
/// lengths (which they never pass). That lets the compiler drop the checks of `index`
/// and of the array that gives `len`; each other array's load keeps its check, one
/// compare a primitive. (Slicing every array to the span instead, once per packet,
/// costs more than the checks it saves where spans are short.)
#[inline(always)]
fn span_rows<P: Primitives>(span: &Range<usize>, primitives: &P, index: &[u32]) -> Range<usize> {
    span.start..span.end.min(primitives.len()).min(index.len())
}

/// Consecutive primitives of a [`KindBuffer`]: rows of its world buffer, or of its placed
/// buffer under one transform.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Span {
    World(Range<usize>),
    Placed(Range<usize>),
}

impl<P: Primitives> KindBuffer<P> {
    fn new(objects: &[Object<P::Shape>]) -> KindBuffer<P> {
        let mut b = KindBuffer::<P>::default();
        for (index, o) in objects.iter().enumerate() {
            match &o.transform {
                None => {
                    let i = b.world.len();
                    match b.spans.last_mut() {
                        Some(Span::World(span)) => span.end = i + 1,
                        _ => b.spans.push(Span::World(i..i + 1)),
                    }
                    b.world.push(&o.shape);
                    b.world_index.push(index as u32);
                }
                Some(xf) => {
                    let to_object = Affine::from_mat4(&xf.to_object);
                    let i = b.placed.len();
                    match b.spans.last_mut() {
                        Some(Span::Placed(span)) if b.to_object.get(span.start) == to_object => {
                            span.end = i + 1
                        }
                        _ => b.spans.push(Span::Placed(i..i + 1)),
                    }
                    b.placed.push(&o.shape);
                    b.placed_index.push(index as u32);
                    b.to_object.push(&to_object);
                }
            }
        }
        b
    }

    pub fn len(&self) -> usize {
        self.world.len() + self.placed.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Narrows `closest` to this kind's primitives, recording `kind` where they win.
    #[inline(always)]
    fn closest<L: Lanes>(&self, kind: Kind, rays: &Rays<V3<L>>, closest: &mut Closest<L>) {
        for span in &self.spans {
            match span {
                Span::World(span) => {
                    for i in span_rows(span, &self.world, &self.world_index) {
                        let t = self.world.hit(i, rays, closest.t);
                        closest.update(t, kind, self.world_index[i]);
                    }
                }
                Span::Placed(span) => {
                    let local = self.to_object.get(span.start).rays(rays);
                    for i in span_rows(span, &self.placed, &self.placed_index) {
                        let t = self.placed.hit(i, &local, closest.t);
                        closest.update(t, kind, self.placed_index[i]);
                    }
                }
            }
        }
    }

    /// Adds to `blocked` the lanes this kind's primitives block before `t_max`; stops as
    /// soon as every lane of `done` is set.
    #[inline(always)]
    fn occlude<L: Lanes>(&self, rays: &Rays<V3<L>>, t_max: L, blocked: &mut L::Mask, full: u32) {
        let miss = L::splat(MISS);
        for span in &self.spans {
            if blocked.bits() == full {
                return;
            }
            match span {
                Span::World(span) => {
                    for i in span_rows(span, &self.world, &self.world_index) {
                        *blocked = *blocked | self.world.hit(i, rays, t_max).lt(miss);
                        if blocked.bits() == full {
                            return;
                        }
                    }
                }
                Span::Placed(span) => {
                    let local = self.to_object.get(span.start).rays(rays);
                    for i in span_rows(span, &self.placed, &self.placed_index) {
                        *blocked = *blocked | self.placed.hit(i, &local, t_max).lt(miss);
                        if blocked.bits() == full {
                            return;
                        }
                    }
                }
            }
        }
    }
}

/// The nearest hit so far of each lane: `t` (the search bound, [`MISS`] or the lane's
/// `t_max` when nothing is hit yet) and the primitive's id ([`hit_id`]).
#[derive(Clone, Copy, Debug)]
pub struct Closest<L> {
    pub t: L,
    /// [`hit_id`] of the primitive each lane hit, or [`NO_HIT`]'s bits.
    pub id: L,
}

/// A lane's primitive id when nothing was hit.
pub const NO_HIT: u32 = u32::MAX;

/// The id of primitive `index` of `kind` as [`Closest`] carries it: 3 bits of kind and 29
/// of index, as the bits of an f32 (carried through `select` and compared by
/// [`Lanes::same_bits`], never used as a number).
#[inline(always)]
pub fn hit_id(kind: Kind, index: u32) -> f32 {
    debug_assert!(index < 1 << 29, "primitive {index} beyond the id's 29 bits");
    f32::from_bits((kind as u32) << 29 | index)
}

/// The hit of one lane of a [`Closest`], at distance `t` with id `id`.
#[inline(always)]
pub fn hit_of(t: f32, id: f32) -> Option<Hit> {
    let id = id.to_bits();
    (id != NO_HIT).then(|| Hit {
        t,
        kind: KINDS[(id >> 29) as usize],
        index: id & ((1 << 29) - 1),
    })
}

impl<L: Lanes> Closest<L> {
    pub fn new(t_max: L) -> Closest<L> {
        Closest {
            t: t_max,
            id: L::splat(f32::from_bits(NO_HIT)),
        }
    }

    /// Keeps `t` in the lanes where it is nearer, and the id ([`hit_id`]) with it.
    #[inline(always)]
    fn update(&mut self, t: L, kind: Kind, index: u32) {
        let nearer = t.lt(self.t);
        self.t = L::select(nearer, t, self.t);
        self.id = L::select(nearer, L::splat(hit_id(kind, index)), self.id);
    }
}

/// The kinds by number, as [`hit_id`] packs them.
const KINDS: [Kind; 5] = [
    Kind::Sphere,
    Kind::Plane,
    Kind::Box,
    Kind::Cylinder,
    Kind::Triangle,
];

const _: () = {
    let mut i = 0;
    while i < KINDS.len() {
        assert!(KINDS[i] as usize == i, "KINDS lists the kinds by number");
        i += 1;
    }
};

/// Every primitive of a scene, by kind.
#[derive(Clone, Debug, Default)]
pub struct Soa {
    pub spheres: KindBuffer<Spheres>,
    pub planes: KindBuffer<Planes>,
    pub boxes: KindBuffer<Boxes>,
    pub cylinders: KindBuffer<Cylinders>,
    pub triangles: KindBuffer<Triangles>,
}

impl Soa {
    /// The buffers of `objects`. Each kind may hold up to 2²⁹ primitives (the loader's
    /// budget refuses far fewer).
    pub fn new(objects: &Objects) -> Soa {
        Soa {
            spheres: KindBuffer::new(&objects.spheres),
            planes: KindBuffer::new(&objects.planes),
            boxes: KindBuffer::new(&objects.boxes),
            cylinders: KindBuffer::new(&objects.cylinders),
            triangles: KindBuffer::new(&objects.triangles),
        }
    }

    /// The nearest hit of each lane of `rays` before its `t_max`.
    #[inline(always)]
    pub fn closest<L: Lanes>(&self, rays: &Rays<V3<L>>, t_max: L) -> Closest<L> {
        let mut c = Closest::new(t_max);
        self.spheres.closest(Kind::Sphere, rays, &mut c);
        self.planes.closest(Kind::Plane, rays, &mut c);
        self.boxes.closest(Kind::Box, rays, &mut c);
        self.cylinders.closest(Kind::Cylinder, rays, &mut c);
        self.triangles.closest(Kind::Triangle, rays, &mut c);
        c
    }

    /// The lanes of `rays` blocked before their `t_max`. Lanes already set in `blocked`
    /// (inactive ones, say) count as done; the test stops once every lane is.
    #[inline(always)]
    pub fn occluded<L: Lanes>(
        &self,
        rays: &Rays<V3<L>>,
        t_max: L,
        mut blocked: L::Mask,
    ) -> L::Mask {
        let full = if L::WIDTH == 32 {
            u32::MAX
        } else {
            (1u32 << L::WIDTH) - 1
        };
        self.spheres.occlude(rays, t_max, &mut blocked, full);
        self.planes.occlude(rays, t_max, &mut blocked, full);
        self.boxes.occlude(rays, t_max, &mut blocked, full);
        self.cylinders.occlude(rays, t_max, &mut blocked, full);
        self.triangles.occlude(rays, t_max, &mut blocked, full);
        blocked
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Transform, Vec3};

    /// Ids come back as the hits they were made of, those that are −0, an infinity or a
    /// NaN as floats included, and none is the miss's.
    #[test]
    fn hit_ids_round_trip() {
        let max = (1 << 29) - 1;
        for kind in KINDS {
            for index in [0, 1, 7, 1 << 22, 0x1F80_0000, 0x1F80_0001, max] {
                let id = hit_id(kind, index);
                assert_ne!(id.to_bits(), NO_HIT);
                assert_eq!(
                    hit_of(2.5, id),
                    Some(Hit {
                        t: 2.5,
                        kind,
                        index
                    })
                );
            }
        }
        assert_eq!(hit_id(Kind::Triangle, 0).to_bits(), (-0.0f32).to_bits());
        assert!(hit_id(Kind::Cylinder, 0x1F80_0000).is_infinite());
        assert!(hit_id(Kind::Cylinder, 0x1F80_0001).is_nan());
        assert_eq!(hit_of(1.0, f32::from_bits(NO_HIT)), None);
    }

    #[test]
    fn spans_keep_the_model_order_and_faces_under_one_transform_form_one() {
        let moved = |x: f32| {
            let m = Mat4::from_translation(glam::Vec3::new(x, 0.0, 0.0));
            Some(Transform::from_matrix(m).unwrap())
        };
        let face = |k: f32| {
            Triangle::new(
                Vec3::new(k, 0.0, -1.0),
                Vec3::new(k + 1.0, 0.0, -1.0),
                Vec3::new(k, 1.0, -1.0),
            )
        };
        // Three faces of one mesh, one face elsewhere, one under the first transform
        // again, then two in world space between two more of the mesh's: spans are of
        // consecutive faces, in the model's order.
        let faces = [
            (0.0, moved(0.0)),
            (1.0, moved(0.0)),
            (2.0, moved(0.0)),
            (0.0, moved(5.0)),
            (3.0, moved(0.0)),
            (4.0, None),
            (5.0, None),
            (6.0, moved(0.0)),
        ];
        let objects: Vec<Object<Triangle>> = faces
            .into_iter()
            .enumerate()
            .map(|(id, (k, transform))| Object {
                shape: face(k),
                transform,
                material: 0,
                id: id as u32,
            })
            .collect();
        let buffer = KindBuffer::<Triangles>::new(&objects);
        assert_eq!(
            buffer.spans,
            [
                Span::Placed(0..3),
                Span::Placed(3..4),
                Span::Placed(4..5),
                Span::World(0..2),
                Span::Placed(5..6)
            ]
        );
        assert_eq!(buffer.placed_index, [0, 1, 2, 3, 4, 7]);
        assert_eq!(buffer.world_index, [5, 6]);
    }
}
