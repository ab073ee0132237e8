//! The initial tuples of a closed loop (DESIGN.md section 6: the search starts from every tuple
//! of regions that is not a collision pair), stored flat and shared.
//!
//! Three followers at the paper's resolution have 32.3 M initial tuples. As one vector per
//! tuple they took 88 bytes each (2.8 GB) and, once freed, left the allocator's heap in
//! fragments it never returned; every closed loop built from them kept a copy besides. Here
//! they are one allocation, shared by every clone ([`Arc`]): a closed loop, the loop flown with
//! the local supervisors, and the lockstep between them hold the same tuples once.

use std::sync::Arc;

use crate::partition::Region;

/// Tuples of regions, one region per follower, in order: tuple `i` is
/// `regions[i * width..(i + 1) * width]`. Cloning shares the regions.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tuples {
    width: usize,
    regions: Arc<[Region]>,
}

impl Tuples {
    /// The tuples of `width` regions in `regions`, tuple after tuple (`regions.len()` must be a
    /// multiple of `width`).
    pub fn from_flat(width: usize, regions: Vec<Region>) -> Self {
        assert!(
            (width > 0 && regions.len() % width == 0) || regions.is_empty(),
            "{} regions are not tuples of {width}",
            regions.len()
        );
        Self {
            width,
            regions: regions.into(),
        }
    }

    /// The number of regions of a tuple (the followers).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The number of tuples.
    pub fn len(&self) -> usize {
        self.regions.len().checked_div(self.width).unwrap_or(0)
    }

    /// Whether there is no tuple.
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }

    /// The tuples in order.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, Region> {
        self.regions.chunks_exact(self.width.max(1))
    }

    /// The regions, tuple after tuple.
    pub fn flat(&self) -> &[Region] {
        &self.regions
    }

    /// The tuples as one vector each (for small sets: tests, reports).
    pub fn to_vecs(&self) -> Vec<Vec<Region>> {
        self.iter().map(<[Region]>::to_vec).collect()
    }

    /// The tuples for which `keep` holds, in order.
    pub fn filter(&self, mut keep: impl FnMut(&[Region]) -> bool) -> Self {
        let regions = self.iter().filter(|t| keep(t)).flatten().copied().collect();
        Self::from_flat(self.width, regions)
    }
}

impl<'a> IntoIterator for &'a Tuples {
    type Item = &'a [Region];
    type IntoIter = std::slice::ChunksExact<'a, Region>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl From<Vec<Vec<Region>>> for Tuples {
    /// The tuples of a list (all of one width; an empty list has width 0).
    fn from(tuples: Vec<Vec<Region>>) -> Self {
        let width = tuples.first().map_or(0, Vec::len);
        assert!(
            tuples.iter().all(|t| t.len() == width),
            "tuples of different widths"
        );
        Self {
            width,
            regions: tuples.concat().into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tuples_are_the_lists_they_were_made_of() {
        let r = |ring, sector| Region { ring, sector };
        let list = vec![vec![r(1, 1), r(2, 3)], vec![r(4, 5), r(1, 2)]];
        let t = Tuples::from(list.clone());
        assert_eq!((t.width(), t.len(), t.is_empty()), (2, 2, false));
        assert_eq!(t.iter().nth(1), Some(&list[1][..]));
        assert_eq!(t.to_vecs(), list);
        assert_eq!(t.iter().count(), 2);
        let kept = t.filter(|x| x[0].ring == 4);
        assert_eq!(kept.to_vecs(), vec![list[1].clone()]);
        assert_eq!(Tuples::from(Vec::new()).len(), 0);
        // Clones share the regions.
        let c = t.clone();
        assert!(std::ptr::eq(c.flat(), t.flat()));
    }
}
