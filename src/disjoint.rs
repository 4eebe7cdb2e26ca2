//! Disjoint sets (union–find): the template builder joins strokes by their nearest pairs until
//! all are connected, the interpolation pins one vertex of each connected part of a mesh, the
//! generic morph groups shapes linked across two glyphs.

/// Sets of the elements `0..n`, joined two at a time.
pub struct DisjointSets {
    parent: Vec<usize>,
}

impl DisjointSets {
    /// Every element in a set of its own.
    pub fn new(n: usize) -> DisjointSets {
        DisjointSets {
            parent: (0..n).collect(),
        }
    }

    /// The element that stands for `x`'s set (the path to it shortened on the way).
    pub fn find(&mut self, x: usize) -> usize {
        let mut r = x;
        while self.parent[r] != r {
            r = self.parent[r];
        }
        let mut y = x;
        while self.parent[y] != r {
            let next = self.parent[y];
            self.parent[y] = r;
            y = next;
        }
        r
    }

    /// Joins the sets of `a` and `b`; false if they were one already.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        self.parent[ra] = rb;
        ra != rb
    }

    /// The elements `keep` accepts, grouped by set: the sets in the order of their first
    /// element, each set's elements ascending.
    pub fn groups(&mut self, keep: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
        let mut group_of = vec![usize::MAX; self.parent.len()];
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for v in 0..self.parent.len() {
            if !keep(v) {
                continue;
            }
            let r = self.find(v);
            if group_of[r] == usize::MAX {
                group_of[r] = groups.len();
                groups.push(Vec::new());
            }
            groups[group_of[r]].push(v);
        }
        groups
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Joined pairs end in one set, the rest stay apart; a second join of a set with itself says
    /// so; groups come in the order of their first element.
    #[test]
    fn joined_elements_share_a_set() {
        let mut s = DisjointSets::new(6);
        assert!(s.union(4, 1));
        assert!(s.union(1, 5));
        assert!(!s.union(5, 4));
        assert!(s.union(0, 2));
        assert_eq!(s.find(4), s.find(5));
        assert_ne!(s.find(0), s.find(1));
        assert_eq!(s.groups(|_| true), vec![vec![0, 2], vec![1, 4, 5], vec![3]]);
        assert_eq!(s.groups(|v| v != 0), vec![vec![1, 4, 5], vec![2], vec![3]]);
    }
}
