//! Block costs of the candidates of one reference pixel, for the diamond search: the full S×S
//! cost (Eq 4.117–4.119, raw sums, see [`super::cost`]) and its exact incremental updates (integer
//! arithmetic): from the same candidate of the pixel above (one block row in, one out) or of the
//! previous pixel of the row (one block column in, one out).

use super::cost::{pixel_cost, Blocks};

/// Block costs of one reference pixel (x, y). `right_ref = false`: left block (x, y) against
/// right block (x − d, y + dy); `true`: right block (x, y) against left block (x + d, y − dy).
pub(crate) struct PixelCost<'a, const SQ: bool> {
    pub ld: &'a [u8],
    pub rd: &'a [u8],
    pub w: usize,
    pub r: usize,
    pub x: usize,
    pub y: usize,
    pub right_ref: bool,
}

impl<const SQ: bool> PixelCost<'_, SQ> {
    /// Block centres (left, right) of candidate (d, dy).
    #[inline(always)]
    fn centres(&self, d: i32, dy: i32) -> ((usize, usize), (usize, usize)) {
        let (x, y) = (self.x as i64, self.y as i64);
        let (d, dy) = (d as i64, dy as i64);
        let (l, r) = if self.right_ref {
            ((x + d, y - dy), (x, y))
        } else {
            ((x, y), (x - d, y + dy))
        };
        ((l.0 as usize, l.1 as usize), (r.0 as usize, r.1 as usize))
    }

    /// The left and right blocks of candidate (d, dy).
    #[inline(always)]
    fn blocks(&self, d: i32, dy: i32) -> Blocks<'_> {
        let (l, r) = self.centres(d, dy);
        Blocks {
            left: self.ld,
            right: self.rd,
            width: self.w,
            l,
            r,
            radius: self.r,
        }
    }

    /// Full block cost.
    #[inline]
    pub fn block(&self, d: i32, dy: i32) -> u32 {
        self.blocks(d, dy).cost::<SQ>()
    }

    /// Exact cost from the exact cost `prev` of the same candidate at the pixel above (x, y − 1):
    /// both blocks moved one row down (two block rows instead of S).
    #[inline(always)]
    pub fn down(&self, prev: u32, d: i32, dy: i32) -> u32 {
        self.blocks(d, dy).cost_down::<SQ>(prev)
    }

    /// Cost of one block column at horizontal offset `dx` from the block centres.
    #[inline]
    fn column(&self, l: (usize, usize), r: (usize, usize), dx: isize) -> u32 {
        let (w, rad) = (self.w, self.r);
        let lc = (l.0 as isize + dx) as usize;
        let rc = (r.0 as isize + dx) as usize;
        let a = self.ld[(l.1 - rad) * w + lc..].iter().step_by(w);
        let b = self.rd[(r.1 - rad) * w + rc..].iter().step_by(w);
        a.zip(b)
            .take(2 * rad + 1)
            .map(|(&a, &b)| pixel_cost::<SQ>(a, b))
            .sum()
    }

    /// Whether the column update is cheaper than a full block: not for blocks up to 16 wide on
    /// x86-64, whose full SSE2 cost (one vector row each) beats two strided columns.
    #[inline]
    pub fn shift_pays(&self) -> bool {
        !cfg!(target_arch = "x86_64") || 2 * self.r + 1 > 16
    }

    /// Exact cost from the exact cost of the same candidate at the previous pixel (x − 1, y):
    /// both blocks moved one column right, so add the new right column and drop the old left one.
    #[inline]
    pub fn shift(&self, prev: u32, d: i32, dy: i32) -> u32 {
        let (l, r) = self.centres(d, dy);
        let rad = self.r as isize;
        prev + self.column(l, r, rad) - self.column(l, r, -rad - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The incremental column and row updates reproduce the full block cost exactly, both
    /// references.
    #[test]
    fn shifted_cost_equals_direct_cost() {
        let (w, h) = (60, 30);
        let (left, right) = super::super::cost::random_pair(12345, w * h);
        for right_ref in [false, true] {
            for (d, dy) in [(0, 0), (5, 1), (12, -1), (3, 0)] {
                let at = |x: usize| PixelCost::<true> {
                    ld: &left,
                    rd: &right,
                    w,
                    r: 3,
                    x,
                    y: 10,
                    right_ref,
                };
                let x0 = 20;
                let prev = at(x0).block(d, dy);
                let shifted = at(x0 + 1).shift(prev, d, dy);
                assert_eq!(shifted, at(x0 + 1).block(d, dy));
                let below = PixelCost::<true> { y: 11, ..at(x0) };
                assert_eq!(below.down(prev, d, dy), below.block(d, dy));
            }
        }
    }
}
