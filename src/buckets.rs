//! Items filed under small integer keys, gathered key after key into one array by a counting
//! sort: the cutting step's grids file outline samples and edges under their cells, the
//! skeleton files triangle sides under their lower corner. One array instead of a vector per
//! key keeps neighbouring keys' items in neighbouring memory and allocates once.

/// `filed`'s items gathered by key (each below `keys`), each key's in the order they were
/// filed: key k's items are `items[start[k]..start[k + 1]]`.
pub fn buckets<T: Clone>(keys: usize, filed: Vec<(u32, T)>) -> (Vec<u32>, Vec<T>) {
    let mut start = vec![0u32; keys + 1];
    let Some(first) = filed.first() else {
        return (start, Vec::new());
    };
    for (k, _) in &filed {
        start[*k as usize + 1] += 1;
    }
    for k in 0..keys {
        start[k + 1] += start[k];
    }
    let mut at: Vec<u32> = start[..keys].to_vec();
    // Sized to take them; every entry is overwritten below.
    let mut items = vec![first.1.clone(); filed.len()];
    for (k, item) in filed {
        let slot = &mut at[k as usize];
        items[*slot as usize] = item;
        *slot += 1;
    }
    (start, items)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_are_gathered_by_key_in_filing_order() {
        let (start, items) = buckets(4, vec![(2, 'a'), (0, 'b'), (2, 'c'), (3, 'd'), (0, 'e')]);
        assert_eq!(start, vec![0, 2, 2, 4, 5]);
        assert_eq!(items, vec!['b', 'e', 'a', 'c', 'd']);
        assert_eq!(buckets::<char>(3, Vec::new()), (vec![0; 4], Vec::new()));
    }
}
