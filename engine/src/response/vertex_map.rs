//! A per-vertex value for the few vertices one step touches: a dense array indexed by vertex
//! and the list of the vertices set, so that a lookup is an index and clearing costs what was
//! set, not the mesh.

/// Values of the vertices set since the last [`VertexMap::clear`], in the order they were set.
#[derive(Debug, Default)]
pub(crate) struct VertexMap<T> {
    value: Vec<T>,
    set: Vec<bool>,
    keys: Vec<u32>,
}

impl<T: Copy + Default> VertexMap<T> {
    /// Forgets every value (keeping the room for `n` vertices, growing it if needed).
    pub(crate) fn clear(&mut self, n: usize) {
        for &v in &self.keys {
            self.set[v as usize] = false;
            self.value[v as usize] = T::default();
        }
        self.keys.clear();
        if self.set.len() < n {
            self.set.resize(n, false);
            self.value.resize(n, T::default());
        }
    }

    /// The value of `v`, set to `T::default()` first if it was not set. `v` must be below the
    /// room made by [`VertexMap::clear`] (the largest `n` passed to it).
    #[inline]
    pub(crate) fn entry(&mut self, v: u32) -> &mut T {
        let i = v as usize;
        if !self.set[i] {
            self.set[i] = true;
            self.keys.push(v);
        }
        &mut self.value[i]
    }

    /// The value of `v`, if set.
    #[inline]
    pub(crate) fn get(&self, v: u32) -> Option<T> {
        let i = v as usize;
        if self.set.get(i).copied().unwrap_or(false) {
            Some(self.value[i])
        } else {
            None
        }
    }

    /// The vertices set and their values, in the order they were first set.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (u32, T)> + '_ {
        self.keys.iter().map(|&v| (v, self.value[v as usize]))
    }

    /// The vertices set, in the order they were first set.
    pub(crate) fn keys(&self) -> &[u32] {
        &self.keys
    }
}

#[cfg(test)]
mod tests {
    use super::VertexMap;

    #[test]
    fn values_are_kept_in_the_order_set_and_clearing_forgets_them() {
        let mut m = VertexMap::<f64>::default();
        m.clear(10);
        *m.entry(7) += 1.0;
        *m.entry(2) += 2.0;
        *m.entry(7) += 3.0;
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![(7, 4.0), (2, 2.0)]);
        assert_eq!((m.get(7), m.get(3), m.get(99)), (Some(4.0), None, None));
        m.clear(20);
        assert_eq!(m.iter().count(), 0);
        assert_eq!(m.get(7), None);
        *m.entry(15) += 1.0;
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![(15, 1.0)]);
    }
}
