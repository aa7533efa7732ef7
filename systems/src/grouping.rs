//! Grouping indices by a key on every thread: the stable counting sort, and the prefix sums it
//! rests on.
//!
//! For items `0..m` with keys `k_0 … k_{m−1}` in `0..G`, the grouping is the CSR pair
//! `offsets[g] = #{i : k_i < g}` (`G + 1` entries, `offsets[G] = m`) and `members`, the item
//! indices in increasing key and, within a key, in increasing index. Both are defined by the keys
//! alone, so however the work is split over threads the result is the one a single-thread counting
//! sort gives, bit for bit.
//!
//! The items are split into parts, one per thread. Each part counts its keys (`c_p[g]`); the
//! starts `s_p[g] = offsets[g] + Σ_{q<p} c_q[g]` then let every part place its own items, in
//! order, where no other part writes. [`split_by`] cuts a list into the consecutive pieces
//! that parallel loops over such groups write.

use crate::serial_time::on_one_thread;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Fewest items in a part: below this one thread does the counting alone (and the time is
/// counted as serial, [`on_one_thread`]).
const MIN_PART: usize = 4_096;

/// Entries per block of the parallel prefix sum.
const SCAN_BLOCK: usize = 8_192;

/// The exclusive prefix sums of `counts`: `sums[i] = Σ_{j<i} counts[j]`, with `counts.len() + 1`
/// entries (the last is the total). Blocks are summed in parallel, their starts added up in
/// order, then each block written from its start.
pub fn exclusive_scan(counts: &[u32]) -> Vec<u32> {
    let block_sums: Vec<u32> = counts.par_chunks(SCAN_BLOCK).map(|b| b.iter().sum()).collect();
    let mut sums = vec![0u32; counts.len() + 1];
    let mut start = 0;
    let starts: Vec<u32> = on_one_thread(|| {
        block_sums
            .iter()
            .map(|&s| {
                let here = start;
                start += s;
                here
            })
            .collect()
    });
    sums[counts.len()] = start;
    sums[..counts.len()]
        .par_chunks_mut(SCAN_BLOCK)
        .zip(counts.par_chunks(SCAN_BLOCK))
        .zip(starts)
        .for_each(|((out, block), mut running)| {
            for (o, &c) in out.iter_mut().zip(block) {
                *o = running;
                running += c;
            }
        });
    sums
}

/// The parts the items are split into: equal ranges, one per thread, none shorter than
/// [`MIN_PART`] (so a short list is one part).
fn parts(len: usize) -> Vec<std::ops::Range<usize>> {
    let count = rayon::current_num_threads().min(len / MIN_PART).max(1);
    (0..count).map(|p| p * len / count..(p + 1) * len / count).collect()
}

/// Each part's count of each key in `0..groups`.
fn part_counts<T: Sync>(items: &[T], groups: usize, key: &(impl Fn(&T) -> u32 + Sync), parts: &[std::ops::Range<usize>]) -> Vec<Vec<u32>> {
    let count = |range: &std::ops::Range<usize>| {
        let mut counts = vec![0u32; groups];
        for item in &items[range.clone()] {
            counts[key(item) as usize] += 1;
        }
        counts
    };
    match parts {
        [one] => on_one_thread(|| vec![count(one)]),
        _ => parts.par_iter().map(count).collect(),
    }
}

/// Each key's total over the parts.
fn totals(counts: &[Vec<u32>], groups: usize) -> Vec<u32> {
    (0..groups)
        .into_par_iter()
        .with_min_len(SCAN_BLOCK)
        .map(|g| counts.iter().map(|c| c[g]).sum())
        .collect()
}

/// The offsets of the grouping of `items` by `key` into `0..groups` (see the module text); the
/// members are not formed. Every key must be below `groups`.
pub fn group_offsets<T: Sync>(items: &[T], groups: usize, key: impl Fn(&T) -> u32 + Sync) -> Vec<u32> {
    let counts = part_counts(items, groups, &key, &parts(items.len()));
    match counts.as_slice() {
        [one] => exclusive_scan(one),
        _ => exclusive_scan(&totals(&counts, groups)),
    }
}

/// The grouping of `items` by `key` into `0..groups`: `(offsets, members)` as the module text
/// defines them. Every key must be below `groups`.
pub fn group<T: Sync>(items: &[T], groups: usize, key: impl Fn(&T) -> u32 + Sync) -> (Vec<u32>, Vec<u32>) {
    let parts = parts(items.len());
    let mut counts = part_counts(items, groups, &key, &parts);
    let offsets = exclusive_scan(&totals(&counts, groups));
    // Each part's count of a key becomes the place its first item of that key goes.
    let mut running = offsets[..groups].to_vec();
    for part in counts.iter_mut() {
        running
            .par_iter_mut()
            .zip(part.par_iter_mut())
            .with_min_len(SCAN_BLOCK)
            .for_each(|(r, c)| {
                let n = *c;
                *c = *r;
                *r += n;
            });
    }
    // The starts make every place belong to one item: each slot is stored exactly once.
    let members: Vec<AtomicU32> = (0..items.len()).into_par_iter().map(|_| AtomicU32::new(0)).collect();
    let place = |(range, mut next): (std::ops::Range<usize>, Vec<u32>)| {
        for (i, item) in items[range.clone()].iter().enumerate() {
            let slot = &mut next[key(item) as usize];
            members[*slot as usize].store((range.start + i) as u32, Ordering::Relaxed);
            *slot += 1;
        }
    };
    if parts.len() == 1 {
        on_one_thread(|| parts.into_iter().zip(counts).for_each(place));
    } else {
        parts.into_par_iter().zip(counts).for_each(place);
    }
    (offsets, members.into_par_iter().map(AtomicU32::into_inner).collect())
}

/// Split `items` into consecutive pieces of the given lengths.
pub fn split_by<T>(mut items: &mut [T], lengths: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    lengths
        .map(|len| {
            let (head, tail) = std::mem::take(&mut items).split_at_mut(len);
            items = tail;
            head
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The single-thread counting sort the grouping must equal: counts, their prefix sums, and a
    /// scatter in item order.
    fn counting_sort(keys: &[u32], groups: usize) -> (Vec<u32>, Vec<u32>) {
        let mut offsets = vec![0u32; groups + 1];
        for &k in keys {
            offsets[k as usize + 1] += 1;
        }
        for g in 0..groups {
            offsets[g + 1] += offsets[g];
        }
        let mut fill = offsets.clone();
        let mut members = vec![0u32; keys.len()];
        for (i, &k) in keys.iter().enumerate() {
            members[fill[k as usize] as usize] = i as u32;
            fill[k as usize] += 1;
        }
        (offsets, members)
    }

    /// Pseudo-random keys in `0..groups` (a 64-bit linear congruential generator, its top bits).
    fn keys(len: usize, groups: u64, mut seed: u64) -> Vec<u32> {
        (0..len)
            .map(|_| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((seed >> 33) % groups) as u32
            })
            .collect()
    }

    /// On 1, 2, 3 and 7 threads, lists long enough to split into parts and short ones, with keys
    /// spread over few and over many groups (some empty), the grouping equals the counting sort
    /// exactly, and the offsets alone equal its offsets.
    #[test]
    fn grouping_equals_the_counting_sort_on_any_thread_count() {
        for threads in [1, 2, 3, 7] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                for (len, groups) in [(0, 5), (10, 3), (100_000, 7), (100_000, 250_000), (70_001, 30_000)] {
                    let k = keys(len, groups as u64, len as u64 + groups as u64);
                    let expected = counting_sort(&k, groups);
                    assert_eq!(
                        group(&k, groups, |&k| k),
                        expected,
                        "{threads} threads, {len} keys in {groups} groups"
                    );
                    assert_eq!(
                        group_offsets(&k, groups, |&k| k),
                        expected.0,
                        "{threads} threads, {len} keys in {groups} groups"
                    );
                }
            });
        }
    }

    /// The prefix sums of counts across several blocks equal the running sum.
    #[test]
    fn scan_is_the_running_sum() {
        let counts = keys(3 * SCAN_BLOCK + 17, 9, 42);
        let sums = exclusive_scan(&counts);
        let mut running = 0;
        for (i, &c) in counts.iter().enumerate() {
            assert_eq!(sums[i], running, "entry {i}");
            running += c;
        }
        assert_eq!(sums[counts.len()], running);
        assert_eq!(exclusive_scan(&[]), vec![0]);
    }
}
