//! The transmitting objects a ray is inside, innermost last: a refracted ray that enters
//! an object pushes it, one that leaves pops it, so an air bubble inside glass filters by
//! the bubble inside it and by the glass between it and the glass's surface.

use crate::scene::ObjectId;
use crate::shading::MaterialId;

/// Deeper nesting than this is not tracked (the outermost media are kept). Every path
/// ray carries its media, so this is kept small: at 4 a path ray takes 96 bytes, at 8 it
/// took 136. (The packet tracer, when it still queued path rays, rendered scene 3 more
/// slowly at 8; its queues now index a table of each batch's media instead.)
pub const MAX_NESTING: usize = 4;

#[derive(Clone, Copy, Debug, Default)]
pub struct Media {
    objects: [(ObjectId, MaterialId); MAX_NESTING],
    /// 32 bits, not 8, though it takes no more room: a path copied right after its
    /// length changed then loads the length as it was stored (an 8-bit store followed
    /// by a 32-bit load of the copy stalled the shading pass, store forwarding failing).
    len: u32,
}

/// Media are equal when the objects a ray is inside are, in order (what lies beyond
/// them, left by an object left, is no part of them).
impl PartialEq for Media {
    fn eq(&self, other: &Media) -> bool {
        self.len == other.len
            && self.objects[..self.len as usize] == other.objects[..other.len as usize]
    }
}

impl Eq for Media {}

/// By the objects it holds, as `==` compares.
impl std::hash::Hash for Media {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.objects[..self.len as usize].hash(state);
    }
}

impl Media {
    /// The material of the innermost medium, `None` in the open (air, vacuum).
    pub fn current(&self) -> Option<MaterialId> {
        (self.len as usize)
            .checked_sub(1)
            .map(|i| self.objects[i].1)
    }

    /// The media after entering `object`.
    pub fn entered(mut self, object: ObjectId, material: MaterialId) -> Media {
        self.enter(object, material);
        self
    }

    /// Enters `object`, of material `material`.
    #[inline(always)]
    pub fn enter(&mut self, object: ObjectId, material: MaterialId) {
        if (self.len as usize) < MAX_NESTING {
            self.objects[self.len as usize] = (object, material);
            self.len += 1;
        }
    }

    /// The media after going through the surface of `object` (of material
    /// `material`): entering it from the `front` (the side of the outward normal), else
    /// leaving it.
    #[inline(always)]
    pub fn cross(&mut self, front: bool, object: ObjectId, material: MaterialId) {
        match front {
            true => self.enter(object, material),
            false => self.leave(object),
        }
    }

    /// The media after leaving `object`; leaving one the ray was not known to be in
    /// (a ray that started inside it) changes nothing.
    pub fn left(mut self, object: ObjectId) -> Media {
        self.leave(object);
        self
    }

    /// Leaves `object`, as [`Media::left`] says.
    #[inline(always)]
    pub fn leave(&mut self, object: ObjectId) {
        let len = self.len as usize;
        if let Some(i) = self.objects[..len].iter().rposition(|&(o, _)| o == object) {
            // Element by element: `copy_within` called memmove for these few bytes.
            for k in i..len - 1 {
                self.objects[k] = self.objects[k + 1];
            }
            self.len = len as u32 - 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_media_unwind_in_order() {
        let glass = Media::default().entered(1, 10);
        let bubble = glass.entered(2, 20);
        assert_eq!(bubble.current(), Some(20));
        assert_eq!(bubble.left(2).current(), Some(10));
        assert_eq!(bubble.left(2).left(1).current(), None);
        assert_eq!(Media::default().left(5), Media::default());
        let deep = (1..=5).fold(Media::default(), |m, o| m.entered(o, 10 * o));
        assert_eq!(deep.current(), Some(40), "the fifth is not tracked");
        assert_eq!(deep.left(4).current(), Some(30));
    }
}
