//! Cell lists in rows that slide with the mean flow, so crossings follow the peculiar motion.
//!
//! Row `r` moves rigidly with the streaming velocity at its centre. Interface `r` joins row
//! `r` to row `r+1` (the last one joins the top row to the Lees–Edwards image of row 0); its
//! integer offset `k_r` (in columns, mod `ncols`) changes only in that interface's slide event.
//! Cell `(r, c)` neighbours cells `c-1..=c+1` of its own row and, across interface `r`, cells
//! `c-k_r-2 ..= c-k_r+1` of row `r+1` (three cells, `c-k_r-1 ..= c-k_r+1`, when rows are at rest).
//! The relation is symmetric, which one-event-per-particle scheduling needs.

use super::pages;
use crate::model::boundary::fold;

/// "No particle" / "no cell" marker in intrusive lists.
pub(crate) const NONE: u32 = u32::MAX;

/// Up to 11 neighbour cells (own row 3, rows above and below 4 each), as up to three row
/// segments of consecutive columns (wrapping), so that differences of windows are cheap.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Window {
    /// Per segment: row, first column and number of columns.
    rows: [u32; 3],
    starts: [u32; 3],
    lens: [u32; 3],
    segments: usize,
    ncols: u32,
}

impl Window {
    /// The cells, segment by segment, each from its first column on.
    #[inline]
    pub(crate) fn cells(self) -> Cells {
        let mut out = Cells {
            cells: [NONE; 11],
            len: 0,
        };
        let n = self.ncols;
        for s in 0..self.segments {
            let base = self.rows[s] * n;
            let mut c = self.starts[s];
            for _ in 0..self.lens[s] {
                out.cells[out.len] = base + c;
                out.len += 1;
                c = if c + 1 == n { 0 } else { c + 1 };
            }
        }
        out
    }

    /// Columns from `start` on to `col`, wrapping (both in `0..ncols`).
    #[inline(always)]
    fn columns_after(&self, start: u32, col: u32) -> u32 {
        let d = col + self.ncols - start;
        if d >= self.ncols { d - self.ncols } else { d }
    }

    /// Whether the window holds the cell at `(row, col)`.
    #[inline]
    fn holds(&self, row: u32, col: u32) -> bool {
        (0..self.segments)
            .any(|s| self.rows[s] == row && self.columns_after(self.starts[s], col) < self.lens[s])
    }

    pub(crate) fn contains(&self, cell: u32) -> bool {
        self.holds(cell / self.ncols, cell % self.ncols)
    }

    /// This window's cells that `old` does not hold, in this window's order.
    #[inline]
    pub(crate) fn entering(self, old: Window) -> Entering {
        Entering { new: self, old }
    }
}

/// The cells of window `new` that window `old` does not hold, in `new`'s order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Entering {
    new: Window,
    old: Window,
}

impl CellSet for Entering {
    #[inline(always)]
    fn each(self, mut f: impl FnMut(u32)) {
        let (new, old) = (self.new, self.old);
        let n = new.ncols;
        for s in 0..new.segments {
            // The old segment of the same row, as (start, length); none: length 0.
            let (start, olen) = (0..old.segments)
                .find(|&o| old.rows[o] == new.rows[s])
                .map_or((0, 0), |o| (old.starts[o], old.lens[o]));
            let base = new.rows[s] * n;
            let mut col = new.starts[s];
            for _ in 0..new.lens[s] {
                if new.columns_after(start, col) >= olen {
                    f(base + col);
                }
                col = if col + 1 == n { 0 } else { col + 1 };
            }
        }
    }
}

/// Cells visited in a fixed order: a window, or a few cells listed.
pub(crate) trait CellSet: Copy {
    /// Calls `f` with each cell, in order.
    fn each(self, f: impl FnMut(u32));
}

impl CellSet for Window {
    /// Segment by segment, each from its first column on (the order of [`Window::cells`]).
    #[inline(always)]
    fn each(self, mut f: impl FnMut(u32)) {
        let n = self.ncols;
        let segments = self.rows.iter().zip(&self.starts).zip(&self.lens);
        for ((&row, &start), &len) in segments.take(self.segments) {
            let base = row * n;
            let mut c = start;
            for _ in 0..len {
                f(base + c);
                c = if c + 1 == n { 0 } else { c + 1 };
            }
        }
    }
}

impl CellSet for &[u32] {
    #[inline(always)]
    fn each(self, f: impl FnMut(u32)) {
        self.iter().copied().for_each(f);
    }
}

/// A few cells, by value.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cells {
    cells: [u32; 11],
    len: usize,
}

impl IntoIterator for Cells {
    type Item = u32;
    type IntoIter = std::iter::Take<std::array::IntoIter<u32, 11>>;
    fn into_iter(self) -> Self::IntoIter {
        self.cells.into_iter().take(self.len)
    }
}

/// `x mod n` for `x < 3n`.
#[inline(always)]
fn reduce(x: u32, n: u32) -> u32 {
    let x = if x >= n { x - n } else { x };
    if x >= n { x - n } else { x }
}

/// The sliding-row cell grid.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct Grid {
    pub ncols: usize,
    pub nrows: usize,
    /// Cell width and height.
    pub w: f64,
    pub h: f64,
    lx: f64,
    sheared: bool,
    /// Rows wrap in y (no walls).
    wrap: bool,
    /// Row x-offset at clock zero and row velocity: `x_r(t) = phase_r + speed_r t`.
    pub phase: Vec<f64>,
    pub speed: Vec<f64>,
    /// Integer offset of each interface, mod `ncols`.
    pub offset: Vec<u32>,
}

impl Grid {
    /// A grid of `ncols × nrows` cells on the box; rows at rest unless `shear_rate != 0`.
    /// Rows wrap in y (periodic and Lees–Edwards boxes).
    pub(crate) fn new(size: [f64; 2], ncols: usize, nrows: usize, shear_rate: f64) -> Self {
        let h = size[1] / nrows as f64;
        let speeds = (shear_rate != 0.0).then(|| {
            (0..nrows)
                .map(|r| shear_rate * ((r as f64 + 0.5) * h - 0.5 * size[1]))
                .collect()
        });
        Self::with_rows(size, ncols, nrows, speeds, true)
    }

    /// A grid whose rows move at `speeds` (`None`: at rest, never sliding), wrapping in y or
    /// not (walls at the bottom and top).
    pub(crate) fn with_rows(
        size: [f64; 2],
        ncols: usize,
        nrows: usize,
        speeds: Option<Vec<f64>>,
        wrap: bool,
    ) -> Self {
        let (w, h) = (size[0] / ncols as f64, size[1] / nrows as f64);
        let sheared = speeds.is_some();
        let speed = speeds.unwrap_or_else(|| vec![0.0; nrows]);
        // Stagger the interfaces' phases (differences of triangular multiples of the golden
        // ratio are spread over [0, 1)) so that their slide events do not fall together.
        let golden = 0.618_033_988_749_894_9;
        let phase: Vec<f64> = (0..nrows)
            .map(|r| {
                if sheared {
                    let tri = (r * (r + 1) / 2) as f64;
                    w * (tri * golden).fract()
                } else {
                    0.0
                }
            })
            .collect();
        Self {
            ncols,
            nrows,
            w,
            h,
            lx: size[0],
            sheared,
            wrap,
            phase,
            speed,
            offset: vec![0; nrows],
        }
    }

    /// The always-empty cell (one past the grid's: the stand-in for a row beyond a wall).
    #[inline(always)]
    pub(crate) fn empty_cell(&self) -> u32 {
        (self.ncols * self.nrows) as u32
    }

    /// Cells including the always-empty one.
    pub(crate) fn cell_count(&self) -> usize {
        self.ncols * self.nrows + 1
    }

    /// Whether interface `ifc` (between rows `ifc` and `ifc + 1`) exists: the wrap interface
    /// does not in a box with walls.
    #[inline(always)]
    pub(crate) fn has_interface(&self, ifc: usize) -> bool {
        self.wrap || ifc + 1 < self.nrows
    }

    /// Sets new row speeds from time `t` on, keeping every row's position continuous.
    pub(crate) fn set_speeds(&mut self, t: f64, speeds: &[f64]) {
        for (r, &s) in speeds.iter().enumerate() {
            let x = self.row_x(r, t);
            self.speed[r] = s;
            self.phase[r] = x - s * t;
        }
    }

    #[inline(always)]
    pub(crate) fn cell(&self, row: usize, col: usize) -> u32 {
        (row * self.ncols + col) as u32
    }

    /// x position of row `r`'s column-0 edge at time `t`.
    #[inline(always)]
    pub(crate) fn row_x(&self, row: usize, t: f64) -> f64 {
        self.phase[row] + self.speed[row] * t
    }

    /// Row holding height `y` (clamped into the grid).
    #[inline]
    pub(crate) fn row_of(&self, y: f64) -> usize {
        ((y / self.h).floor().max(0.0) as usize).min(self.nrows - 1)
    }

    /// Column of row `row` holding `x` at time `t`.
    #[inline]
    pub(crate) fn col_of(&self, row: usize, x: f64, t: f64) -> usize {
        let xi = fold(x - self.row_x(row, t), self.lx);
        ((xi / self.w) as usize).min(self.ncols - 1)
    }

    /// Column index folded into `0..ncols`, for `c` within one period outside.
    #[inline(always)]
    fn wrap_col(&self, c: i64) -> usize {
        let n = self.ncols as i64;
        (if c < 0 {
            c + n
        } else if c >= n {
            c - n
        } else {
            c
        }) as usize
    }

    /// The row above `r` (wrapping).
    #[inline(always)]
    pub(crate) fn above(&self, r: usize) -> usize {
        if r + 1 == self.nrows { 0 } else { r + 1 }
    }

    /// The row below `r` (wrapping).
    #[inline(always)]
    pub(crate) fn below(&self, r: usize) -> usize {
        if r == 0 { self.nrows - 1 } else { r - 1 }
    }

    /// Cells a particle in cell `(r, c)` can touch: columns `c-1 ..= c+1` of its row, then
    /// the row above's stencil, then the row below's (each from its first column on).
    #[inline]
    pub(crate) fn window(&self, r: usize, c: usize) -> Window {
        let (n, c) = (self.ncols as u32, c as u32);
        // Stencil across an interface: `reach` columns behind the offset column, one ahead.
        let (reach, len) = if self.sheared { (2, 4) } else { (1, 3) };
        let mut win = Window {
            rows: [r as u32, 0, 0],
            starts: [reduce(c + n - 1, n), 0, 0],
            lens: [3, 0, 0],
            segments: 1,
            ncols: n,
        };
        if self.has_interface(r) {
            // Columns c − k_r − reach ..= c − k_r + 1 of the row above.
            win.rows[1] = self.above(r) as u32;
            win.starts[1] = reduce(c + 2 * n - self.offset[r] - reach, n);
            win.lens[1] = len;
            win.segments = 2;
        }
        let below = self.below(r);
        if self.has_interface(below) {
            // Columns c + k_b − 1 ..= c + k_b + reach of the row below (k_b: its interface).
            let s = win.segments;
            win.rows[s] = below as u32;
            win.starts[s] = reduce(c + self.offset[below] + n - 1, n);
            win.lens[s] = len;
            win.segments = s + 1;
        }
        win
    }

    /// The cells that enter the window of a particle that moves from column `c` to `c ± 1`
    /// within row `r` (`dir` = ±1): one per row, at the leading edge of each row's stencil.
    #[inline]
    pub(crate) fn entering_after_x_move(&self, r: usize, c: usize, dir: i64) -> [u32; 3] {
        let (n, c) = (self.ncols as i64, c as i64);
        let (above, below) = (self.above(r), self.below(r));
        let ca = self.wrap_col(c - self.offset[r] as i64) as i64;
        let cb = self.wrap_col(c + self.offset[below] as i64 - n) as i64;
        // Stencil extents relative to ca / cb: above [lo, hi], below [-hi, -lo].
        let (lo, hi) = if self.sheared { (-2, 1) } else { (-1, 1) };
        let (own, up, down) = if dir > 0 {
            (c + 2, ca + hi + 1, cb - lo + 1)
        } else {
            (c - 2, ca + lo - 1, cb - hi - 1)
        };
        [
            self.cell(r, self.wrap_col(own)),
            if self.has_interface(r) {
                self.cell(above, self.wrap_col(up))
            } else {
                self.empty_cell()
            },
            if self.has_interface(below) {
                self.cell(below, self.wrap_col(down))
            } else {
                self.empty_cell()
            },
        ]
    }

    /// x offset of the row above interface `ifc` relative to the row below, at time `t`,
    /// given the Lees–Edwards shift `shift` (used only by the wrap interface).
    pub(crate) fn interface_offset(&self, ifc: usize, t: f64, shift: f64) -> f64 {
        let above = self.above(ifc);
        let wrap = if above == 0 { shift } else { 0.0 };
        self.row_x(above, t) + wrap - self.row_x(ifc, t)
    }

    /// Time until interface `ifc` next slides, from its offset `o` now and relative speed `rel`.
    pub(crate) fn time_to_slide(&self, ifc: usize, o: f64, rel: f64) -> f64 {
        if rel == 0.0 {
            return f64::INFINITY;
        }
        let k = self.offset[ifc] as f64;
        let target = if rel > 0.0 {
            (k + 1.0) * self.w
        } else {
            k * self.w
        };
        let d = fold(rel.signum() * (target - o), self.lx);
        // Just past a slide, round-off shows as a distance of almost a full box.
        let d = if d > self.lx - 0.5 * self.w { 0.0 } else { d };
        d / rel.abs()
    }

    /// Sets interface offsets from the current geometry (at start-up only).
    pub(crate) fn init_offsets(&mut self, t: f64, shift: f64) {
        for ifc in 0..self.nrows {
            let o = fold(self.interface_offset(ifc, t, shift), self.lx);
            self.offset[ifc] = ((o / self.w) as usize).min(self.ncols - 1) as u32;
        }
    }

    /// Advances interface `ifc` by one column in the direction `dir` (±1) and returns, for each
    /// column `c` of the lower row, the cell of the upper row that has just become adjacent.
    pub(crate) fn slide(&mut self, ifc: usize, dir: i64) -> impl Iterator<Item = (u32, u32)> + '_ {
        let k = (self.offset[ifc] as i64 + dir).rem_euclid(self.ncols as i64);
        self.offset[ifc] = k as u32;
        let above = self.above(ifc);
        let entering = if dir > 0 { -2 } else { 1 };
        (0..self.ncols).map(move |c| {
            let upper = self.wrap_col(self.wrap_col(c as i64 - k) as i64 + entering);
            (self.cell(ifc, c), self.cell(above, upper))
        })
    }

    /// Rebases the row phases to a new clock zero at `t`.
    pub(crate) fn rebase(&mut self, t: f64) {
        for r in 0..self.nrows {
            self.phase[r] = fold(self.row_x(r, t), self.lx);
        }
    }

    pub(crate) fn memory_bytes(&self) -> usize {
        20 * self.nrows
    }
}

/// Which particles each cell holds: singly linked lists, newest first, in two compact arrays
/// of their own (a list walk reads 4-byte links, not the particles' cache lines, so that the
/// particles' loads in a pair test do not wait on one another).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct CellLists {
    head: Vec<u32>,
    next: Vec<u32>,
}

impl CellLists {
    /// `cells` empty cells for up to `particles` particles.
    pub(crate) fn new(cells: usize, particles: usize) -> Self {
        Self {
            head: pages::filled(cells, NONE),
            next: pages::filled(particles, NONE),
        }
    }

    /// Moves the arrays onto huge pages if large (after a restore).
    pub(crate) fn renew(&mut self) {
        pages::renew(&mut self.head);
        pages::renew(&mut self.next);
    }

    /// Whether the arrays fit `cells` cells and `particles` particles (restored state).
    pub(crate) fn fits(&self, cells: usize, particles: usize) -> bool {
        self.head.len() == cells && self.next.len() == particles
    }

    /// Puts particle `i` first in `cell`.
    #[inline]
    pub(crate) fn insert(&mut self, cell: u32, i: u32) {
        self.next[i as usize] = self.head[cell as usize];
        self.head[cell as usize] = i;
    }

    /// Takes particle `i` out of `cell` (which must hold it); the others keep their order.
    #[inline]
    pub(crate) fn remove(&mut self, cell: u32, i: u32) {
        let after = self.next[i as usize];
        let mut j = self.head[cell as usize];
        if j == i {
            self.head[cell as usize] = after;
            return;
        }
        while self.next[j as usize] != i {
            j = self.next[j as usize];
        }
        self.next[j as usize] = after;
    }

    /// The first particle of `cell` (`NONE`: empty); with [`Self::after`], a walk that holds
    /// no borrow.
    #[inline(always)]
    pub(crate) fn first(&self, cell: u32) -> u32 {
        self.head[cell as usize]
    }

    /// Starts loading `cell`'s list head into cache.
    #[inline(always)]
    pub(crate) fn prefetch(&self, cell: u32) {
        crate::engine::prefetch::prefetch(&self.head[cell as usize]);
    }

    /// The particle after `i` in its cell (`NONE`: the last).
    #[inline(always)]
    pub(crate) fn after(&self, i: u32) -> u32 {
        self.next[i as usize]
    }

    /// The particles of `cell`, newest first.
    #[inline]
    pub(crate) fn iter(&self, cell: u32) -> impl Iterator<Item = u32> + '_ {
        let mut j = self.first(cell);
        std::iter::from_fn(move || {
            (j != NONE).then(|| {
                let i = j;
                j = self.after(i);
                i
            })
        })
    }

    /// Every particle, cell by cell in cell order (each cell newest first).
    pub(crate) fn in_cell_order(&self) -> Vec<u32> {
        let mut order = Vec::with_capacity(self.next.len());
        for cell in 0..self.head.len() as u32 {
            order.extend(self.iter(cell));
        }
        order
    }

    /// Renames particles after a permutation: `order[new]` is the old index, `remap` takes
    /// an old index (or `NONE`) to the new one.
    pub(crate) fn renumber(&mut self, order: &[u32], remap: impl Fn(u32) -> u32) {
        for h in &mut self.head {
            *h = remap(*h);
        }
        pages::permute(&mut self.next, order);
        for n in &mut self.next {
            *n = remap(*n);
        }
    }

    pub(crate) fn memory_bytes(&self) -> usize {
        4 * (self.head.capacity() + self.next.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: cells (r, c) and (r+1, j) can hold particles closer than one cell width
    /// (measured along x between the cells' extents, rows offset by `o`).
    fn touching(c: usize, j: usize, o: f64, w: f64, lx: f64) -> bool {
        let (a0, a1) = (c as f64 * w, (c + 1) as f64 * w);
        let (b0, b1) = (o + j as f64 * w, o + (j + 1) as f64 * w);
        (-2..=2).any(|m: i32| {
            let s = m as f64 * lx;
            let gap = (b0 + s - a1).max(a0 - (b1 + s));
            gap < w * (1.0 - 1e-12)
        })
    }

    #[test]
    fn sheared_window_covers_every_touching_cell_and_is_symmetric() {
        let ncols = 7;
        let mut grid = Grid::new([7.0, 5.0], ncols, 5, 1.0);
        for step in 0..100 {
            let o = step as f64 * 0.0713 * grid.w;
            grid.offset[2] = ((o / grid.w) as usize % ncols) as u32;
            for c in 0..ncols {
                let win = grid.window(2, c);
                for j in 0..ncols {
                    if touching(c, j, o % 7.0, grid.w, 7.0) {
                        assert!(win.contains(grid.cell(3, j)), "o={o} c={c} j={j}");
                    }
                    // Symmetry: j's window (looking down) contains c iff c's contains j.
                    let back = grid.window(3, j);
                    assert_eq!(
                        win.contains(grid.cell(3, j)),
                        back.contains(grid.cell(2, c))
                    );
                }
            }
        }
    }

    #[test]
    fn x_moves_report_exactly_the_entering_cells() {
        for sheared in [0.0, 1.0] {
            let ncols = 8;
            let mut grid = Grid::new([8.0, 6.0], ncols, 6, sheared);
            grid.offset = vec![3, 5, 0, 7, 2, 6];
            if sheared == 0.0 {
                grid.offset = vec![0; 6];
            }
            for r in 0..6 {
                for c in 0..ncols {
                    for dir in [1i64, -1] {
                        let c2 = (c as i64 + dir).rem_euclid(ncols as i64) as usize;
                        let (old, new) = (grid.window(r, c), grid.window(r, c2));
                        let mut fresh: Vec<u32> = new
                            .cells()
                            .into_iter()
                            .filter(|&x| !old.contains(x))
                            .collect();
                        let mut fast = grid.entering_after_x_move(r, c, dir).to_vec();
                        fresh.sort_unstable();
                        fast.sort_unstable();
                        assert_eq!(fresh, fast, "sheared {sheared} r {r} c {c} dir {dir}");
                    }
                }
            }
        }
    }

    #[test]
    fn slide_reports_exactly_the_cells_that_enter_the_window() {
        let ncols = 9;
        let mut grid = Grid::new([9.0, 6.0], ncols, 6, 1.0);
        for dir in [1, -1] {
            for _ in 0..12 {
                let before: Vec<Window> = (0..ncols).map(|c| grid.window(1, c)).collect();
                let entered: Vec<(u32, u32)> = grid.slide(1, dir).collect();
                for (c, (lower, upper)) in entered.into_iter().enumerate() {
                    assert_eq!(lower, grid.cell(1, c));
                    let after = grid.window(1, c);
                    assert!(after.contains(upper) && !before[c].contains(upper));
                    let new_above = after
                        .cells()
                        .into_iter()
                        .skip(3)
                        .take(4)
                        .filter(|&x| !before[c].contains(x))
                        .count();
                    assert_eq!(new_above, 1);
                }
            }
        }
    }
}
