//! The transmitting objects a ray is inside, innermost last: a refracted ray that enters
//! an object pushes it, one that leaves pops it, so an air bubble inside glass filters by
//! the bubble inside it and by the glass between it and the glass's surface.

use crate::scene::ObjectId;
use crate::shading::MaterialId;

/// Deeper nesting than this is not tracked (the outermost media are kept).
const MAX_NESTING: usize = 8;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Media {
    objects: [(ObjectId, MaterialId); MAX_NESTING],
    len: usize,
}

impl Media {
    /// The material of the innermost medium, `None` in the open (air, vacuum).
    pub fn current(&self) -> Option<MaterialId> {
        self.len.checked_sub(1).map(|i| self.objects[i].1)
    }

    /// The media after entering `object`.
    pub fn entered(mut self, object: ObjectId, material: MaterialId) -> Media {
        if self.len < MAX_NESTING {
            self.objects[self.len] = (object, material);
            self.len += 1;
        }
        self
    }

    /// The media after leaving `object`; leaving one the ray was not known to be in
    /// (a ray that started inside it) changes nothing.
    pub fn left(mut self, object: ObjectId) -> Media {
        if let Some(i) = self.objects[..self.len]
            .iter()
            .rposition(|&(o, _)| o == object)
        {
            self.objects.copy_within(i + 1..self.len, i);
            self.len -= 1;
        }
        self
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
    }
}
