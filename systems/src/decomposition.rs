//! How a bed is split over processes: blocks in x–y, each holding the bed's whole height (issue
//! 14; LIGGGHTS' `processors * * 1` grid).
//!
//! The box is cut into `p_x × p_y` blocks of equal widths `w_x = L_x / p_x`, `w_y = L_y / p_y`.
//! A process owns the particles whose centre lies in its block, and holds as ghosts the particles
//! of other blocks whose centre lies within the listing reach `r` of its block in x–y: a pair is
//! listed when its centres are less than `r = L_max + 2 s_max` apart (the neighbour grid's cell,
//! [`crate::neighbours`]), so every listed pair with an owned particle has its partner owned or a
//! ghost. Ownership is settled at neighbour-list builds, when particles migrate; between builds a
//! particle may leave its block by no more than its share of the skin, and the list (ghosts
//! included) stays valid, as the serial list does.
//!
//! A block must be at least as wide as the largest reach a build can have, `L_max + 2 · 1.5 ·
//! skin` ([`largest_reach`]), so that ghosts only ever come from the eight blocks around it.

use crate::domain::Domain;
use crate::neighbours::LARGEST_SHARE;
use glam::{DVec2, DVec3};
use std::fmt;

/// The blocks of a bed split over `p_x × p_y` processes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decomposition {
    /// The box's corner at lowest x and y (m).
    origin: DVec2,
    /// The width of each block in x and y (m).
    width: DVec2,
    /// Blocks along x and y, `p_x` and `p_y`.
    blocks: [usize; 2],
}

/// Why a bed cannot be split over the processes asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecompositionError {
    /// No process at all.
    NoProcesses,
    /// Every split of `ranks` processes leaves a block thinner than the reach; `blocks` is the
    /// split that comes closest, `width` its narrower width.
    TooThin {
        /// Processes asked for.
        ranks: usize,
        /// The split with the widest narrow side, `p_x × p_y`.
        blocks: [usize; 2],
        /// That split's narrower block width (m).
        width: f64,
        /// The largest listing reach, the least width (m).
        reach: f64,
    },
}

impl fmt::Display for DecompositionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NoProcesses => write!(f, "a bed needs at least one process"),
            Self::TooThin {
                ranks,
                blocks,
                width,
                reach,
            } => write!(
                f,
                "{ranks} processes cannot split this box: the best split, {} × {} blocks in x–y, leaves a block {width:.4e} m \
                 wide, thinner than the contact reach {reach:.4e} m (L + 3 skin); use fewer processes or a wider box",
                blocks[0], blocks[1]
            ),
        }
    }
}

impl std::error::Error for DecompositionError {}

/// The largest centre distance a neighbour-list build can list a pair at: `L_max + 2 s_max`
/// with the largest share `s_max = 1.5 · skin` ([`LARGEST_SHARE`]), for particles whose longest
/// length (tip to tip) is `length`.
pub fn largest_reach(length: f64, skin: f64) -> f64 {
    length + 2.0 * LARGEST_SHARE * skin
}

impl Decomposition {
    /// The split of `domain` over `ranks` processes whose blocks are all at least `reach` wide
    /// and whose ghost shells are smallest: of the splits `p_x × p_y = ranks`, the one with the
    /// least ghost area per block area, `((w_x + 2r)(w_y + 2r) − w_x w_y) / (w_x w_y)`; of equal
    /// ones, the one with more blocks along x.
    pub fn plan(domain: &Domain, ranks: usize, reach: f64) -> Result<Self, DecompositionError> {
        if ranks == 0 {
            return Err(DecompositionError::NoProcesses);
        }
        let size = domain.size();
        let width_of = |px: usize| DVec2::new(size.x / px as f64, size.y / (ranks / px) as f64);
        let splits: Vec<usize> = (1..=ranks).rev().filter(|&px| ranks.is_multiple_of(px)).collect();
        let shell = |w: DVec2| ((w.x + 2.0 * reach) * (w.y + 2.0 * reach) - w.x * w.y) / (w.x * w.y);
        let best = splits
            .iter()
            .map(|&px| (px, width_of(px)))
            .filter(|(_, w)| w.min_element() >= reach)
            .min_by(|a, b| shell(a.1).total_cmp(&shell(b.1)));
        match best {
            Some((px, width)) => Ok(Self {
                origin: domain.min.truncate(),
                width,
                blocks: [px, ranks / px],
            }),
            None => {
                let (px, w) = splits
                    .iter()
                    .map(|&px| (px, width_of(px)))
                    .max_by(|a, b| a.1.min_element().total_cmp(&b.1.min_element()))
                    .expect("ranks ≥ 1 has the split 1 × ranks");
                Err(DecompositionError::TooThin {
                    ranks,
                    blocks: [px, ranks / px],
                    width: w.min_element(),
                    reach,
                })
            }
        }
    }

    /// Number of processes, `p_x p_y`.
    pub fn ranks(&self) -> usize {
        self.blocks[0] * self.blocks[1]
    }

    /// Blocks along x and y.
    pub fn blocks(&self) -> [usize; 2] {
        self.blocks
    }

    /// Width of every block in x and y (m).
    pub fn block_width(&self) -> DVec2 {
        self.width
    }

    /// The block `(b_x, b_y)` of process `rank`: ranks count along x first.
    pub fn block_of_rank(&self, rank: usize) -> [usize; 2] {
        [rank % self.blocks[0], rank / self.blocks[0]]
    }

    /// The lowest and highest corners of process `rank`'s block in x–y (m).
    pub fn bounds(&self, rank: usize) -> (DVec2, DVec2) {
        let [bx, by] = self.block_of_rank(rank);
        let low = self.origin + self.width * DVec2::new(bx as f64, by as f64);
        (low, low + self.width)
    }

    /// The process owning a particle centred at `position`: the block holding it, a centre
    /// outside the box going to the nearest block.
    pub fn owner(&self, position: DVec3) -> usize {
        let rel = (position.truncate() - self.origin) / self.width;
        let index = |r: f64, blocks: usize| if r.is_nan() || r < 0.0 { 0 } else { (r as usize).min(blocks - 1) };
        index(rel.x, self.blocks[0]) + self.blocks[0] * index(rel.y, self.blocks[1])
    }

    /// Whether a centre at `position` lies within `reach` of process `rank`'s block in x–y
    /// (inside it included): the particles a process holds as ghosts, when another owns them.
    pub fn is_within_reach(&self, rank: usize, position: DVec3, reach: f64) -> bool {
        let (low, high) = self.bounds(rank);
        let p = position.truncate();
        let outside = (low - p).max(p - high).max(DVec2::ZERO);
        outside.length_squared() < reach * reach
    }

    /// The processes whose blocks touch process `rank`'s (the eight around it, fewer at the box's
    /// sides), in increasing rank: the only ones it exchanges ghosts with.
    pub fn neighbours(&self, rank: usize) -> Vec<usize> {
        let [bx, by] = self.block_of_rank(rank);
        let span = |b: usize, blocks: usize| b.saturating_sub(1)..=(b + 1).min(blocks - 1);
        let mut near: Vec<usize> = span(by, self.blocks[1])
            .flat_map(|y| span(bx, self.blocks[0]).map(move |x| x + self.blocks[0] * y))
            .filter(|&r| r != rank)
            .collect();
        near.sort_unstable();
        near
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's box, 0.15 × 0.15 × 0.99 m.
    fn paper_box() -> Domain {
        Domain {
            min: DVec3::ZERO,
            max: DVec3::new(0.15, 0.15, 0.99),
        }
    }

    /// The paper's rod (L = 12 mm tip to tip) with the default 0.5 mm skin lists pairs up to
    /// 13.5 mm apart.
    const PAPER_REACH: f64 = 0.012 + 3.0 * 0.0005;

    /// A square box splits into square blocks: 4 → 2 × 2, 2 → 2 × 1 and 6 → 3 × 2 (equal shells,
    /// more along x), 1 → the whole box; the laptop bed's box, thin in y, splits along x only.
    #[test]
    fn splits_have_the_smallest_ghost_shells() {
        let plan = |ranks| Decomposition::plan(&paper_box(), ranks, PAPER_REACH).unwrap().blocks();
        assert_eq!([plan(1), plan(2), plan(4), plan(6)], [[1, 1], [2, 1], [2, 2], [3, 2]]);
        let thin = Domain {
            min: DVec3::ZERO,
            max: DVec3::new(0.15, 0.045, 0.99),
        };
        assert_eq!(Decomposition::plan(&thin, 4, PAPER_REACH).unwrap().blocks(), [4, 1]);
    }

    /// Eight processes split the paper's box 4 × 2 (8 × 1 would give blocks 18.75 mm wide, wider
    /// than the reach, but larger shells); 144 cannot split it at all (12 × 12 leaves 12.5 mm, and
    /// every other split less), and the refusal names that split and both widths.
    #[test]
    fn blocks_thinner_than_the_reach_are_refused_with_the_numbers() {
        assert_eq!(Decomposition::plan(&paper_box(), 8, PAPER_REACH).unwrap().blocks(), [4, 2]);
        assert_eq!(Decomposition::plan(&paper_box(), 121, PAPER_REACH).unwrap().blocks(), [11, 11]);
        let refused = Decomposition::plan(&paper_box(), 144, PAPER_REACH).unwrap_err();
        assert_eq!(
            refused,
            DecompositionError::TooThin {
                ranks: 144,
                blocks: [12, 12],
                width: 0.15 / 12.0,
                reach: PAPER_REACH,
            }
        );
        let message = refused.to_string();
        assert!(message.contains("1.2500e-2") && message.contains("1.3500e-2"), "{message}");
        assert_eq!(
            Decomposition::plan(&paper_box(), 0, PAPER_REACH),
            Err(DecompositionError::NoProcesses)
        );
    }

    /// Every point of the box has one owner, whose block holds it; points outside go to the
    /// nearest block; a point is within reach of its own block and of a neighbour's only when
    /// nearer than the reach to it, and ghosts come from the eight blocks around.
    #[test]
    fn owners_and_ghost_shells_follow_the_blocks() {
        let d = Decomposition::plan(&paper_box(), 4, PAPER_REACH).unwrap();
        for k in 0..400 {
            let p = DVec3::new((k % 20) as f64 * 0.0075 + 0.001, (k / 20) as f64 * 0.0075 + 0.002, 0.3);
            let owner = d.owner(p);
            let (low, high) = d.bounds(owner);
            assert!(
                p.x >= low.x && p.x < high.x && p.y >= low.y && p.y < high.y,
                "{p} not in block {owner}"
            );
            assert!(d.is_within_reach(owner, p, PAPER_REACH));
        }
        assert_eq!(d.owner(DVec3::new(-1.0, 0.2, 0.0)), 2);
        assert_eq!(d.owner(DVec3::new(f64::NAN, 0.0, 0.0)), 0);
        // Block 1 spans x in [0.075, 0.15): a centre 13 mm left of it is a ghost, 14 mm is not.
        assert!(d.is_within_reach(1, DVec3::new(0.075 - 0.013, 0.01, 0.5), PAPER_REACH));
        assert!(!d.is_within_reach(1, DVec3::new(0.075 - 0.014, 0.01, 0.5), PAPER_REACH));
        // The corner distance is Euclidean: 9.6 mm off in both x and y is 13.58 mm away.
        assert!(!d.is_within_reach(3, DVec3::new(0.075 - 0.0096, 0.075 - 0.0096, 0.5), PAPER_REACH));
        assert!(d.is_within_reach(3, DVec3::new(0.075 - 0.0095, 0.075 - 0.0095, 0.5), PAPER_REACH));
        assert_eq!(d.neighbours(0), vec![1, 2, 3]);
        let nine = Decomposition::plan(&paper_box(), 9, 0.01).unwrap();
        assert_eq!(nine.neighbours(4), vec![0, 1, 2, 3, 5, 6, 7, 8]);
        assert_eq!(nine.neighbours(0), vec![1, 3, 4]);
    }
}
