//! A share of a pass's work among processes that run it together or apart (`--part K/N`,
//! MPI's ranks): part `index` (from 0) of `count`, taking its items either as one block
//! (pass 1's chunks) or interleaved (pass 2's rows, where the haze's rows cost more than the
//! empty ones around them). The parts of any count take every item once.
//!
//! Processes that run a pass together ([`Together`], MPI's ranks) each fill their part's
//! items of an array, leave the others 0 and add the arrays: x + 0 = x exactly, so the sum
//! is, bit for bit, the array one process would have filled.

/// Part `index` (from 0) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Part {
    pub index: u64,
    pub count: u64,
}

impl Default for Part {
    fn default() -> Part {
        Part::WHOLE
    }
}

impl Part {
    /// All of the work.
    pub const WHOLE: Part = Part { index: 0, count: 1 };

    /// This part's block of `items`: floor(index n / count) to floor((index + 1) n / count) - 1,
    /// so that the blocks differ in size by one item at most.
    pub fn block(self, items: u64) -> std::ops::Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(items) / u128::from(self.count)) as u64;
        at(self.index)..at(self.index + 1)
    }

    /// Whether item k of an interleaved share is this part's: k mod count = index.
    pub fn owns(self, k: u64) -> bool {
        k % self.count == self.index
    }

    /// How many of `items` an interleaved share gives this part.
    pub fn owned(self, items: u64) -> u64 {
        items / self.count + u64::from(items % self.count > self.index)
    }

    /// Whether this is a part at all: 0 <= index < count.
    pub fn is_valid(self) -> bool {
        self.index < self.count
    }
}

/// Processes that run a pass together: this one's part, and the sums over all of them of
/// an array each fills (left in every process's array), called from one thread.
pub trait Together {
    fn part(&self) -> Part;
    fn add_integers(&self, values: &mut [i128]);
    fn add_counts(&self, values: &mut [u64]);
    fn add_floats(&self, values: &mut [f32]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parts_of_any_count_take_every_item_once() {
        for items in [0u64, 1, 5, 30, 61] {
            for count in 1..=9 {
                let parts = (0..count).map(|index| Part { index, count });
                let blocks: Vec<u64> = parts.clone().flat_map(|p| p.block(items)).collect();
                assert_eq!(blocks, (0..items).collect::<Vec<_>>(), "{items} in {count}");
                let sizes: Vec<u64> = parts
                    .clone()
                    .map(|p| p.block(items).count() as u64)
                    .collect();
                assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
                for k in 0..items {
                    assert_eq!(parts.clone().filter(|p| p.owns(k)).count(), 1);
                }
                for p in parts.clone() {
                    assert_eq!(
                        p.owned(items),
                        (0..items).filter(|&k| p.owns(k)).count() as u64
                    );
                }
            }
        }
    }
}
