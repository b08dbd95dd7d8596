//! Cell-linked list (Hockney & Eastwood 1988; Monaghan & Lattanzio 1985), rebuilt every step.
//!
//! Cells are squares of side >= half the search radius, so the neighbours of a particle lie
//! in the 5 x 5 block of cells around it (25 cells of side h cover 25 h^2 against 36 h^2 for
//! 3 x 3 cells of side 2h: a third fewer candidates for the same neighbours). The grid has a
//! two-cell margin, and the five cells of a row are consecutive in the cell order, so one row
//! is one contiguous range of `order`. The positions are kept in the same order
//! (`sorted_x`), so a row's candidates are filtered from two contiguous slices,
//! four at a time in vector lanes (`filter_neighbours`), and the corner cells of the outer
//! rows that lie wholly beyond the radius are cut from the rows (`candidate_rows`: 9.6 % of
//! the candidates at h = 1.3 dx).
//! Building is a sequential stable counting sort (deterministic; 2-4 % of a step); queries
//! are read-only and are called from parallel gather loops.

use crate::lanes::{GroupMasks, F4, LANES, M4};
use glam::DVec2;
use rayon::prelude::*;

/// The largest batch of neighbours `CellGrid::for_each_neighbour_batch` passes at once (a
/// particle with more takes several batches; the visit order is unchanged).
pub const NEIGHBOUR_BATCH: usize = 64;

// a row's and a batch's lanes are read in whole groups under `GroupMasks`, one bit per item
// of a u64 (`filter_neighbours`, and the liquid pair loop)
const _: () = assert!(NEIGHBOUR_BATCH <= 64);

/// Entries past the last particle in `order` and `sorted_x`, so that the
/// filter loads whole groups of four lanes at the end of a row (the lanes past the row
/// are masked).
const PAD: usize = LANES - 1;

/// The room a neighbour query's batches are built in (`CellGrid::for_each_neighbour_batch`),
/// kept by the caller from one query to the next so that none clears one: a batch and
/// four entries more (the filter's last store writes four).
pub struct NeighbourBuffer([u32; NEIGHBOUR_BATCH + LANES]);

impl Default for NeighbourBuffer {
    fn default() -> Self {
        NeighbourBuffer([0; NEIGHBOUR_BATCH + LANES])
    }
}

/// A uniform grid of cells over a bounding box.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    origin: DVec2,
    inv_cell: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    /// The largest cell column and row a position is clamped to, (nx - 3, ny - 3), as f64
    /// (converted once here rather than at every lookup).
    last_cell: DVec2,
    /// start[c]..start[c+1] indexes `order` for cell c (length nx*ny + 1).
    start: Vec<u32>,
    /// Particle indices sorted by cell (stable: increasing index inside a cell), and `PAD`
    /// entries u32::MAX.
    order: Vec<u32>,
    /// The positions in the same order (`sorted_x[k]` is the position of particle
    /// `order[k]`), and `PAD` zeros: the neighbour filter loads four candidates'
    /// positions as two contiguous 32-byte loads, without a load that waits for the index
    /// and without a bounds test per candidate (16 bytes per particle).
    sorted_x: Vec<DVec2>,
    /// Scratch of `spread_marks` (one bit per cell), kept from one build to the next.
    spread: Vec<u64>,
}

/// The part of a grid's geometry that finds a position's cell (`CellGrid::cell_map`), and
/// the one place that finds it (the grid's queries and its builds alike): a copy, so that
/// the build's passes can find cells while they write the grid.
#[derive(Clone, Copy)]
struct CellMap {
    origin: DVec2,
    inv_cell: f64,
    nx: usize,
    last_cell: DVec2,
}

impl CellMap {
    /// A position in cell units from the grid's origin, (x - origin) / cell.
    #[inline(always)]
    fn in_cells(&self, x: DVec2) -> DVec2 {
        (x - self.origin) * self.inv_cell
    }

    /// The cell column and row of a position f in cell units (`in_cells`), each clamped
    /// into [2, n - 3] (a NaN to 2; `clamped_cell`).
    #[inline(always)]
    fn cell_of(&self, f: DVec2) -> (usize, usize) {
        (
            clamped_cell(f.x, self.last_cell.x),
            clamped_cell(f.y, self.last_cell.y),
        )
    }

    /// The index of the cell of position x, row by row.
    #[inline(always)]
    fn index(&self, x: DVec2) -> usize {
        let (ix, iy) = self.cell_of(self.in_cells(x));
        iy * self.nx + ix
    }
}

impl CellGrid {
    /// Sets the grid to cover [lo, hi] for neighbours within `radius`: square cells of side
    /// radius/2 and a two-cell margin.
    pub fn set_bounds(&mut self, lo: DVec2, hi: DVec2, radius: f64) {
        assert!(radius > 0.0 && radius.is_finite());
        let cell = 0.5 * radius;
        let ext = (hi - lo).max(DVec2::splat(cell));
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.origin = lo - DVec2::splat(2.0 * cell);
        self.nx = (ext.x * self.inv_cell).ceil() as usize + 5;
        self.ny = (ext.y * self.inv_cell).ceil() as usize + 5;
        // cell coordinates go through u32 (clamped_cell)
        assert!(
            self.nx <= u32::MAX as usize && self.ny <= u32::MAX as usize,
            "a grid of {} x {} cells",
            self.nx,
            self.ny
        );
        self.last_cell = DVec2::new((self.nx - 3) as f64, (self.ny - 3) as f64);
    }

    /// Heap bytes held by the grid's buffers.
    pub fn heap_bytes(&self) -> usize {
        4 * (self.start.capacity() + self.order.capacity())
            + std::mem::size_of::<DVec2>() * self.sorted_x.capacity()
            + 8 * self.spread.capacity()
    }

    /// Number of cells.
    #[inline]
    pub fn n_cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Cell index of a position (clamped into the grid).
    #[inline]
    pub fn cell_index(&self, x: DVec2) -> usize {
        self.cell_map().index(x)
    }

    /// The cell column and row of a position, each floor((x - origin) / cell) clamped into
    /// [2, n - 3] (a NaN to 2).
    #[inline(always)]
    fn cell_coords(&self, x: DVec2) -> (usize, usize) {
        self.cell_of(self.in_cells(x))
    }

    /// A position in cell units from the grid's origin, (x - origin) / cell.
    #[inline(always)]
    fn in_cells(&self, x: DVec2) -> DVec2 {
        self.cell_map().in_cells(x)
    }

    /// The cell column and row of a position f in cell units (`in_cells`), clamped.
    #[inline(always)]
    fn cell_of(&self, f: DVec2) -> (usize, usize) {
        self.cell_map().cell_of(f)
    }

    /// The range of `order` holding the five cells centred on column ix of row jy (they are
    /// consecutive in the cell order, so one range).
    #[inline(always)]
    fn five_cells(&self, ix: usize, jy: usize) -> std::ops::Range<usize> {
        let c0 = jy * self.nx + ix - 2;
        self.start[c0] as usize..self.start[c0 + 5] as usize
    }

    /// Builds the list for positions `x` (all of them) by a stable counting sort.
    pub fn build(&mut self, x: &[DVec2]) {
        // the cell index computed in both passes rather than stored: a few flops per
        // particle against 4 bytes per particle of memory (0.2 % of a step)
        let map = self.cell_map();
        self.build_with(x, |_, xi| map.index(xi), |_, _| {});
    }

    /// `build`, and `marks` set to one bit per cell, set where the 5 x 5 cells around it hold
    /// a particle i with `mark(i)` (for `block_is_marked`): the cells marked in the build's
    /// own pass over the positions (a pass of its own took 0.05 ms of a 0.56 ms dam-break
    /// step), then spread to their blocks (`spread_marks`). The cells of
    /// the positions are found in parallel first, into `cells` (a scratch buffer of the
    /// caller's, resized to the positions' count), so that the sort's two passes, which are
    /// sequential, only read them.
    pub fn build_marking(
        &mut self,
        x: &[DVec2],
        mark: impl Fn(usize) -> bool + Sync,
        marks: &mut Vec<u64>,
        cells: &mut Vec<u32>,
    ) {
        marks.clear();
        marks.resize(self.n_cells().div_ceil(64), 0);
        cells.resize(x.len(), 0);
        const CHUNK: usize = 4096;
        let map = self.cell_map();
        cells
            .par_chunks_mut(CHUNK)
            .zip(x.par_chunks(CHUNK))
            .for_each(|(cells, x)| {
                for (c, &xi) in cells.iter_mut().zip(x) {
                    // n_cells < 2^32 (set_bounds: a u32 cell order)
                    *c = map.index(xi) as u32;
                }
            });
        let cells = &cells[..x.len()];
        self.build_with(
            x,
            |i, _| cells[i] as usize,
            |i, c| {
                if mark(i) {
                    marks[c / 64] |= 1 << (c % 64);
                }
            },
        );
        let mut rows = std::mem::take(&mut self.spread);
        self.spread_marks(marks, &mut rows);
        self.spread = rows;
    }

    /// Spreads one bit per cell to the 5 x 5 cells centred on it: afterwards bit c is set
    /// where any cell of the block around c was (for the cells a position can be clamped
    /// to, columns and rows 2 to n - 3). In two passes over the words, not per query:
    /// along the rows, bits c - 2 to c + 2 of the flat cell order (a block's columns lie
    /// in its row: the columns 0, 1, n - 2 and n - 1 that the flat order joins to the next
    /// row hold no particle, `clamped_cell`), into `rows`; then across them, the rows'
    /// bits shifted by -2 nx to 2 nx. A wall's search test is then one bit (it took five
    /// five-bit windows, 0.5 M instructions per dam-break evaluation for its 8,128 walls).
    fn spread_marks(&self, marks: &mut [u64], rows: &mut Vec<u64>) {
        let nw = marks.len();
        debug_assert_eq!(nw, self.n_cells().div_ceil(64));
        // `rows` holds the row pass's words between `pad` zero words on either side, so
        // that the column pass reads two whole rows up and down without a range test
        let nx = self.nx as isize;
        let pad = (2 * self.nx).div_ceil(64) + 1;
        rows.clear();
        rows.resize(nw + 2 * pad, 0);
        for w in 0..nw {
            let lo = if w > 0 { marks[w - 1] } else { 0 };
            let hi = if w + 1 < nw { marks[w + 1] } else { 0 };
            let m = marks[w];
            // bit b of the result holds bits b - 2 to b + 2 of the flat order
            rows[pad + w] =
                m | m << 1 | lo >> 63 | m << 2 | lo >> 62 | m >> 1 | hi << 63 | m >> 2 | hi << 62;
        }
        // the bits at flat offset s from word w: bits r.. of padded word w + q and the low
        // r of the one after it (s = 64 q + r), one funnel shift
        let offsets = [-2 * nx, -nx, nx, 2 * nx].map(|s| {
            let (q, r) = (s.div_euclid(64), s.rem_euclid(64) as u32);
            ((pad as isize + q) as usize, r)
        });
        for (w, m) in marks.iter_mut().enumerate() {
            let mut block = rows[pad + w];
            for &(base, r) in &offsets {
                let (lo, hi) = (rows[base + w], rows[base + w + 1]);
                block |= ((u128::from(hi) << 64 | u128::from(lo)) >> r) as u64;
            }
            *m = block;
        }
    }

    /// The grid's geometry, to find cells apart from the grid (`CellMap::index` is
    /// `cell_index`).
    #[inline(always)]
    fn cell_map(&self) -> CellMap {
        CellMap {
            origin: self.origin,
            inv_cell: self.inv_cell,
            nx: self.nx,
            last_cell: self.last_cell,
        }
    }

    /// `build`, with `cell(i, x_i)` the cell of position i (the same in both passes), calling
    /// `counted(i, c)` for each position i with its cell c in the counting pass.
    #[inline(always)]
    fn build_with(
        &mut self,
        x: &[DVec2],
        cell: impl Fn(usize, DVec2) -> usize + Send,
        counted: impl FnMut(usize, usize) + Send,
    ) {
        // sequential: the pool's other threads kept awake for the loops after it
        crate::particles::with_threads_spinning(|| self.count_and_scatter(x, cell, counted));
    }

    /// `build_with`'s counting sort (sequential). Out of line: inlined into the spinner's
    /// closure it took 13 % more instructions (the grid's fields reloaded through the
    /// closure at every position).
    #[inline(never)]
    fn count_and_scatter(
        &mut self,
        x: &[DVec2],
        cell: impl Fn(usize, DVec2) -> usize,
        mut counted: impl FnMut(usize, usize),
    ) {
        let nc = self.n_cells();
        self.start.clear();
        self.start.resize(nc + 1, 0);
        for (i, &xi) in x.iter().enumerate() {
            let c = cell(i, xi);
            self.start[c] += 1;
            counted(i, c);
        }
        // start[c] = the end of cell c in the order (inclusive prefix sums of the counts),
        // the running sum held in a register rather than read back from the cell before
        // (-14 % of the build's instructions)
        let mut end = 0;
        for s in &mut self.start[..nc] {
            end += *s;
            *s = end;
        }
        self.start[nc] = x.len() as u32;
        // the order filled from the back, each cell's end moving down to its start: the
        // particles of a cell in increasing index (a stable counting sort), and start[c]
        // left at the start of cell c with no shift of the array; the positions scattered
        // in the same loop (one pass, not a gather after it: -0.1 ms of a dam-break
        // step). The order and the positions keep their lengths between builds of as many
        // positions: every entry but the padding is written here, and the padding stays
        // u32::MAX and zero.
        if self.order.len() != x.len() + PAD {
            self.order.clear();
            self.order.resize(x.len() + PAD, u32::MAX);
            // the positions in the same order, written below with the order, and the
            // padding zeros; freed before a larger one is taken: the two are never held at
            // once
            if self.sorted_x.capacity() < x.len() + PAD {
                self.sorted_x = Vec::new();
                self.sorted_x.reserve_exact(x.len() + PAD);
            }
            self.sorted_x.clear();
            self.sorted_x.resize(x.len() + PAD, DVec2::ZERO);
        }
        // (taken out of the grid for the loop, which reads the grid's cell geometry)
        let mut sorted_x = std::mem::take(&mut self.sorted_x);
        for (i, &xi) in x.iter().enumerate().rev() {
            let c = cell(i, xi);
            let slot = &mut self.start[c];
            *slot -= 1;
            self.order[*slot as usize] = i as u32;
            sorted_x[*slot as usize] = xi;
        }
        self.sorted_x = sorted_x;
    }

    /// Number of positions (after the first) whose cell index is below that of the position
    /// before them: 0 when `x` is sorted by cell, and about the number of particles that have
    /// changed cell since the last sort otherwise (an integer sum: deterministic).
    pub fn cell_order_breaks(&self, x: &[DVec2]) -> usize {
        const CHUNK: usize = 4096;
        x.par_chunks(CHUNK)
            .enumerate()
            .map(|(k, chunk)| {
                // each chunk starts from the cell of the position before it
                let mut prev = match k {
                    0 => 0,
                    _ => self.cell_index(x[k * CHUNK - 1]),
                };
                let mut breaks = 0;
                for &xi in chunk {
                    let c = self.cell_index(xi);
                    breaks += (c < prev) as usize;
                    prev = c;
                }
                breaks
            })
            .sum()
    }

    /// Permutation that sorts positions by cell (stable), written into `perm`.
    /// Uses the same counting sort as `build`, which it leaves built for `x`.
    pub fn sort_permutation(&mut self, x: &[DVec2], perm: &mut Vec<u32>) {
        self.build(x);
        perm.clear();
        perm.extend_from_slice(self.order());
    }

    /// Particle indices in cell order (the particle at sort position k is `order()[k]`).
    pub fn order(&self) -> &[u32] {
        &self.order[..self.order.len().saturating_sub(PAD)]
    }

    /// Cells per row and rows of the grid (cell c is in column c % nx of row c / nx).
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Sort positions of the particles in cell c.
    pub fn cell_range(&self, c: usize) -> std::ops::Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    /// Calls `f(j)` for the half of the 5 x 5 candidates of the particle at sort position
    /// `k` (in cell `c`) that come after it: the rest of its own row of cells from position
    /// k + 1 on, and the two rows above. Over all k every unordered pair of candidates is
    /// visited exactly once (a pair within one row of cells by its earlier particle, across
    /// rows by its lower one): the candidates of an evaluation once per pair (Newton's third
    /// law) instead of twice.
    #[inline]
    pub fn for_each_later_candidate(&self, c: usize, k: usize, mut f: impl FnMut(usize)) {
        let (ix, iy) = (c % self.nx, c / self.nx);
        let own_end = self.start[c + 3] as usize;
        for &j in &self.order[k + 1..own_end] {
            f(j as usize);
        }
        for jy in iy + 1..=iy + 2 {
            for &j in &self.order[self.five_cells(ix, jy)] {
                f(j as usize);
            }
        }
    }

    /// Calls `f(batch, len)` with the neighbours j != `skip` of x (|x - x_j|^2 < `r2_max`,
    /// x_j the positions the grid was built with), in the order of `for_each_candidate`, in
    /// batches of up to `NEIGHBOUR_BATCH` indices (built in `room`), so that the caller can
    /// compute their pair terms several at a time: the batch's `len` neighbours are
    /// `batch[..len]`, and `batch` runs on to whole groups of four (`len` rounded up) with
    /// indices of particles of the grid (from earlier groups, or the room's initial zeros:
    /// `M4::compress_into` writes nothing else), so that the caller can read its last group
    /// of four whole and mask the lanes past `len`.
    ///
    /// The candidates are those of `candidate_rows` (the 5 x 5 cells less the corner cells
    /// out of reach: no neighbour is lost and the order is kept). They go into the batch
    /// without a branch (the distance test moves the write cursor).
    #[inline(always)]
    pub fn for_each_neighbour_batch(
        &self,
        x: DVec2,
        skip: usize,
        r2_max: f64,
        room: &mut NeighbourBuffer,
        mut f: impl FnMut(&[u32], usize),
    ) {
        let batch = &mut room.0;
        let rows = self.candidate_rows(x, r2_max);
        // the order and the positions cut to one length, so that a row's two slices take
        // one bounds test (they have the same length: `build`)
        let order = &self.order[..];
        let sorted_x = &self.sorted_x[..order.len()];
        // the `len` candidates from sort position `start` of a row filtered into the batch;
        // only the particle's own row of cells (the middle one, `own`) can hold it
        let filter_row = |own: bool, start: usize, len: usize, batch: &mut _, k: usize| {
            let lanes = start..start + len.next_multiple_of(LANES);
            let cands = Candidates {
                index: &order[lanes.clone()],
                pos: &sorted_x[lanes],
                len,
            };
            if own {
                filter_neighbours::<true>(&cands, x, r2_max, skip, batch, k)
            } else {
                filter_neighbours::<false>(&cands, x, r2_max, skip, batch, k)
            }
        };
        let mut k = 0;
        if rows.iter().map(|r| r.len()).sum::<usize>() <= NEIGHBOUR_BATCH {
            // all the candidates fit one batch (nearly always): each row filtered whole,
            // without the bookkeeping of a batch passed on in mid-row, and the self-test
            // compiled into the middle row's filter only (one loop over the five rows with
            // the test made per row: +2.5 % of a step's instructions)
            for r in &rows[..2] {
                k = filter_row(false, r.start, r.len(), batch, k);
            }
            k = filter_row(true, rows[2].start, rows[2].len(), batch, k);
            for r in &rows[3..] {
                k = filter_row(false, r.start, r.len(), batch, k);
            }
            f(&batch[..k.next_multiple_of(LANES)], k);
            return;
        }
        for (row, range) in rows.into_iter().enumerate() {
            let mut next = range.start;
            loop {
                // the rest of the row, as far as the batch has room for its candidates
                let take = (range.end - next).min(NEIGHBOUR_BATCH - k);
                k = filter_row(row == 2, next, take, batch, k);
                next += take;
                if next == range.end {
                    break;
                }
                // no room left: pass the batch on and go on in this row
                f(&batch[..k.next_multiple_of(LANES)], k);
                k = 0;
            }
        }
        f(&batch[..k.next_multiple_of(LANES)], k);
    }

    /// The ranges of `order` of the five rows of five cells around x (rows iy - 2 to
    /// iy + 2), less each corner cell of the outer rows that lies wholly beyond the
    /// radius sqrt(`r2_max`) of x. A corner of a 5 x 5 block of cells of side h is within
    /// 2h of a particle in the central cell only where that particle sits in the quarter
    /// of its cell nearest to it (within the circle of radius 2 about the corner's near
    /// vertex: 31.5 % of the cell's area), so on average 2.7 of the four corners go: 11 %
    /// of the candidates for uniformly spread particles at 1.69 per cell (h = 1.3 dx;
    /// counted on the dam-break bench: 9.6 %).
    ///
    /// The test is made in cell coordinates f = (x - origin) / cell: a particle in corner
    /// column ix + 2 has f_x >= ix + 2, so it is at least (ix + 2 - f.x) cells away in x
    /// (likewise for the other sides); a particle clamped into an edge cell lies beyond
    /// that cell's outer side, farther still. The cut is made only where the gap exceeds
    /// the radius by a relative 1e-9, far above the rounding of f (a few ulps of the cell
    /// count) and of the filter's distance, so a cut cell never holds a neighbour
    /// (tested: `corner_cuts_drop_only_cells_out_of_reach`, on cell edges too, and
    /// `neighbour_batches_are_the_filtered_candidates_in_order`).
    #[inline(always)]
    fn candidate_rows(&self, x: DVec2, r2_max: f64) -> [std::ops::Range<usize>; 5] {
        let f = self.in_cells(x);
        let (ix, iy) = self.cell_of(f);
        let reach2 = r2_max * (self.inv_cell * self.inv_cell) * (1.0 + 1e-9);
        let (ox, oy) = (f.x - ix as f64, f.y - iy as f64);
        // the gaps in x to the left and right corner columns, in y to the lower and upper
        // corner rows (cells)
        let (left, right) = ((ox + 1.0).max(0.0), (2.0 - ox).max(0.0));
        let (below, above) = ((oy + 1.0).max(0.0), (2.0 - oy).max(0.0));
        let out = |gx: f64, gy: f64| usize::from(gx * gx + gy * gy > reach2);
        // row jy's cells from ix - 2 + cut_left to ix + 2 - cut_right (one bounds test)
        let range = |jy: usize, cut_left: usize, cut_right: usize| {
            let c = jy * self.nx + ix - 2;
            let s = &self.start[c..c + 6];
            s[cut_left] as usize..s[5 - cut_right] as usize
        };
        [
            range(iy - 2, out(left, below), out(right, below)),
            range(iy - 1, 0, 0),
            range(iy, 0, 0),
            range(iy + 1, 0, 0),
            range(iy + 2, out(left, above), out(right, above)),
        ]
    }

    /// Calls `f(j, x - x_j, |x - x_j|^2)` for every particle j with |x - x_j|^2 < `r2_max`
    /// (x_j the positions the grid was built with; x itself included where it is one of
    /// them), in the order of `for_each_candidate`: the candidates of `candidate_rows`,
    /// their positions read in cell order (`sorted_x`).
    #[inline(always)]
    pub fn for_each_neighbour(&self, x: DVec2, r2_max: f64, mut f: impl FnMut(usize, DVec2, f64)) {
        for range in self.candidate_rows(x, r2_max) {
            let cands = &self.order[range.clone()];
            for (&j, &xj) in cands.iter().zip(&self.sorted_x[range]) {
                let xab = x - xj;
                let r2 = xab.length_squared();
                if r2 < r2_max {
                    f(j as usize, xab, r2);
                }
            }
        }
    }

    /// Whether any of the 5 x 5 cells around x (the cells of `for_each_candidate`) was
    /// marked, from the marks spread to the blocks (`build_marking`, `spread_marks`): the
    /// bit of x's cell. False means that no marked particle is among x's candidates.
    #[inline]
    pub fn block_is_marked(&self, marks: &[u64], x: DVec2) -> bool {
        let c = self.cell_index(x);
        marks[c / 64] >> (c % 64) & 1 != 0
    }

    /// Calls `f(j)` for every particle j in the 5 x 5 cells around x (a superset of the
    /// neighbours within the search radius), in a fixed order.
    #[inline]
    pub fn for_each_candidate(&self, x: DVec2, mut f: impl FnMut(usize)) {
        let (ix, iy) = self.cell_coords(x);
        for jy in iy - 2..=iy + 2 {
            for &j in &self.order[self.five_cells(ix, jy)] {
                f(j as usize);
            }
        }
    }
}

/// A run of candidates in cell order: `len` of them, both slices holding `len` rounded up
/// to whole lanes (the lanes past `len` are read and masked).
struct Candidates<'a> {
    index: &'a [u32],
    pos: &'a [DVec2],
    len: usize,
}

/// Appends to `batch[k..]` the candidates j = `c.index[q]` at positions `c.pos[q]` with
/// |x - x_j|^2 < `r2_max` (and, with `SKIP`, j != `skip`), in order, and
/// returns the new length (the caller leaves room for all `c.len` and four entries more:
/// the last store writes four). Four candidates at a time: their squared distances in
/// lanes, the same operations as glam's `(x - x_j).length_squared()` (dx dx + dy dy, each
/// exactly rounded), the test a mask, the selected indices moved to the front and stored
/// at once (`M4::compress_into`). The test j != skip is made only where it can fail, in
/// the particle's own row of cells (`SKIP`).
#[inline(always)]
fn filter_neighbours<const SKIP: bool>(
    c: &Candidates,
    x: DVec2,
    r2_max: f64,
    skip: usize,
    batch: &mut [u32; NEIGHBOUR_BATCH + LANES],
    mut k: usize,
) -> usize {
    let bound = F4::splat(r2_max);
    // the valid lanes of the row's groups (at most a batch of candidates; -1.0 % of a
    // step's instructions against a count and a table look-up per group)
    debug_assert!(c.len <= NEIGHBOUR_BATCH);
    let mut valid = GroupMasks::new(c.len);
    let groups = c.index.chunks_exact(LANES).zip(c.pos.chunks_exact(LANES));
    for (index, pos) in groups {
        let index: [u32; LANES] = std::array::from_fn(|l| index[l]);
        let pos: &[DVec2; LANES] = pos.try_into().expect("whole lanes");
        let mut keep = F4::distances2(x, pos)
            .less_mask(bound)
            .and(valid.next_group());
        if SKIP {
            // skip < 2^32: indices are u32
            keep = keep.and_not(M4::equal_u32(index, skip as u32));
        }
        k = keep.compress_into(index, batch, k);
    }
    k
}

/// The integer part of the cell coordinate f clamped into [2, hi] (hi = n - 3 >= 2, an
/// integer below 2^32), a NaN to 2: the clamp made on f before the conversion, so that the
/// conversion needs no saturation, and the conversion made to u32 without one (a single
/// cvttsd2si; the saturating `as` added range fixups the clamp makes dead: -0.9 % of a
/// dam-break step's instructions); the bound hi comes converted from the grid. The same
/// index for every f as clamping the converted value, NaN and infinities included:
/// `cells_clamp_as_before`.
#[inline(always)]
fn clamped_cell(f: f64, hi: f64) -> usize {
    debug_assert!((0.0..=f64::from(u32::MAX)).contains(&hi));
    // f64::max returns the non-NaN operand: a NaN becomes 2
    let clamped = f.max(2.0).min(hi);
    // SAFETY: `clamped` is finite and in [0, hi], hi in [0, 2^32) (the grid's n - 3,
    // bounded by `set_bounds`'s assert, or 0 before it; asserted above in debug builds),
    // so its integer part is a u32: the unchecked conversion (one cvttsd2si, without the
    // saturating form's range fixups; the same value) is defined here.
    unsafe { clamped.to_int_unchecked::<u32>() as usize }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::random::unit as rng;

    #[test]
    fn neighbours_equal_brute_force_on_random_sets() {
        let mut seed = 7u64;
        for trial in 0..5 {
            let n = 500 + 300 * trial;
            let w = 1.0 + trial as f64;
            let x: Vec<DVec2> = (0..n)
                .map(|_| DVec2::new(rng(&mut seed) * w - 0.3, rng(&mut seed) * 0.7 * w))
                .collect();
            let radius = 0.05 + 0.02 * trial as f64;
            let mut g = CellGrid::default();
            let lo = x.iter().fold(DVec2::splat(f64::MAX), |a, &b| a.min(b));
            let hi = x.iter().fold(DVec2::splat(f64::MIN), |a, &b| a.max(b));
            g.set_bounds(lo, hi, radius);
            g.build(&x);
            for i in 0..n {
                let mut found = Vec::new();
                g.for_each_candidate(x[i], |j| {
                    if x[i].distance(x[j]) < radius {
                        found.push(j)
                    }
                });
                found.sort();
                let brute: Vec<usize> = (0..n).filter(|&j| x[i].distance(x[j]) < radius).collect();
                assert_eq!(found, brute, "trial {trial} particle {i}");
            }
        }
    }

    /// A block is marked exactly when a marked particle is among its candidates.
    #[test]
    fn marked_blocks_are_the_blocks_with_a_marked_candidate() {
        let mut seed = 11u64;
        let x: Vec<DVec2> = (0..600)
            .map(|_| DVec2::new(rng(&mut seed), rng(&mut seed)))
            .collect();
        let mark = |i: usize| i.is_multiple_of(37);
        let mut grid = CellGrid::default();
        grid.set_bounds(DVec2::ZERO, DVec2::ONE, 0.05);
        let mut marks = Vec::new();
        // the scratch of the cells longer than the positions, and stale (the caller's
        // idle buffer): the build resizes it
        let mut cells = vec![u32::MAX; 1000];
        grid.build_marking(&x, mark, &mut marks, &mut cells);
        // the marking build's cells (found apart from the grid, in parallel) sort as the
        // plain build's: the same order, positions and cell ranges, positions outside
        // the grid (clamped) included
        let mut x_out = x.clone();
        x_out.extend([
            DVec2::new(-3.0, 0.5),
            DVec2::new(0.5, 7.0),
            DVec2::splat(f64::NAN),
        ]);
        let mut plain = grid.clone();
        plain.build(&x_out);
        let mut marking = grid.clone();
        marking.build_marking(&x_out, mark, &mut Vec::new(), &mut cells);
        assert_eq!(marking.order, plain.order);
        assert_eq!(marking.start, plain.start);
        assert!(marking
            .sorted_x
            .iter()
            .zip(&plain.sorted_x)
            .all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)));
        let (mut marked, mut clear) = (0, 0);
        for &xi in &x {
            let mut any = false;
            grid.for_each_candidate(xi, |j| any |= mark(j));
            assert_eq!(grid.block_is_marked(&marks, xi), any, "at {xi}");
            if any {
                marked += 1;
            } else {
                clear += 1;
            }
        }
        assert!(marked > 50 && clear > 50, "{marked} marked, {clear} clear");
        // every single marked cell against every block: spread (across word boundaries,
        // across the flat order's row ends, and at the grid's first and last rows), it marks
        // exactly the 5 x 5 blocks that hold the cell
        let (nx, ny) = (grid.nx, grid.ny);
        let nw = (nx * ny).div_ceil(64);
        let mut rows = Vec::new();
        for c in 0..nx * ny {
            let mut marks = vec![0u64; nw];
            marks[c / 64] = 1 << (c % 64);
            grid.spread_marks(&mut marks, &mut rows);
            let (cx, cy) = (c % nx, c / nx);
            for iy in 2..ny - 2 {
                for ix in 2..nx - 2 {
                    let xc = grid.origin + DVec2::new(ix as f64 + 0.5, iy as f64 + 0.5) * grid.cell;
                    let want = cx.abs_diff(ix) <= 2 && cy.abs_diff(iy) <= 2;
                    assert_eq!(
                        grid.block_is_marked(&marks, xc),
                        want,
                        "cell {c}, block ({ix}, {iy})"
                    );
                }
            }
        }
    }

    /// `clamped_cell` is the index the grid took before (the converted value clamped), for
    /// random coordinates around and far outside the grid, the cells' edges, NaN and both
    /// infinities.
    #[test]
    fn cells_clamp_as_before() {
        let before = |f: f64, n: usize| (f.max(0.0) as usize).clamp(2, n - 3);
        let mut seed = 9u64;
        let mut fs: Vec<f64> = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            1e300,
            -1e300,
        ];
        for k in -3..40 {
            let e = f64::from(k);
            fs.extend([e, e.next_up(), e.next_down()]);
        }
        for _ in 0..100_000 {
            fs.push((rng(&mut seed) - 0.2) * 60.0);
        }
        for n in [5, 6, 17, 40] {
            for &f in &fs {
                assert_eq!(
                    clamped_cell(f, (n - 3) as f64),
                    before(f, n),
                    "f = {f:e}, n = {n}"
                );
            }
        }
    }

    /// The batches hold exactly the neighbours of the filtered candidate visit, in its
    /// order, split into batches of at most NEIGHBOUR_BATCH: also where a particle has
    /// several times that many neighbours (a dense random set); `for_each_neighbour`
    /// visits the same neighbours in the same order, with their offsets and distances.
    #[test]
    fn neighbour_batches_are_the_filtered_candidates_in_order() {
        let mut seed = 3u64;
        // sparse (every particle's candidates fit one batch: the short path), about 64
        // candidates a particle (either path, particle by particle), dense (several batches)
        for (n, radius) in [(2000, 0.05), (3000, 0.062), (3000, 0.3)] {
            let x: Vec<DVec2> = (0..n)
                .map(|_| DVec2::new(rng(&mut seed), rng(&mut seed)))
                .collect();
            let mut g = CellGrid::default();
            g.set_bounds(DVec2::ZERO, DVec2::ONE, radius);
            g.build(&x);
            let r2 = radius * radius;
            let (mut most, mut paths) = (0, [0; 2]);
            // one room for all the queries, as the force pass keeps one per chunk
            let mut room = NeighbourBuffer::default();
            for i in (0..n).step_by(7) {
                // which path the query takes: the short one where its candidates fit one batch
                let candidates: usize = g.candidate_rows(x[i], r2).iter().map(|r| r.len()).sum();
                paths[usize::from(candidates > NEIGHBOUR_BATCH)] += 1;
                let mut want = Vec::new();
                g.for_each_candidate(x[i], |j| {
                    if j != i && (x[i] - x[j]).length_squared() < r2 {
                        want.push(j as u32);
                    }
                });
                let mut got = Vec::new();
                g.for_each_neighbour_batch(x[i], i, r2, &mut room, |b, len| {
                    assert!(len <= NEIGHBOUR_BATCH && b.len() == len.next_multiple_of(LANES));
                    // the entries past len are indices of particles of the grid
                    assert!(b.iter().all(|&j| (j as usize) < n));
                    got.extend_from_slice(&b[..len]);
                });
                assert_eq!(got, want, "particle {i}");
                let mut each = Vec::new();
                g.for_each_neighbour(x[i], r2, |j, xab, d2| {
                    assert_eq!((xab, d2), (x[i] - x[j], (x[i] - x[j]).length_squared()));
                    if j != i {
                        each.push(j as u32);
                    }
                });
                assert_eq!(each, want, "particle {i}, one by one");
                most = most.max(want.len());
            }
            if radius > 0.1 {
                assert!(
                    most > 3 * NEIGHBOUR_BATCH,
                    "the dense set must need several batches"
                );
            }
            // the sparse set takes the short path only, the middle one both, the dense one
            // the general path only
            let want_paths = match radius {
                r if r < 0.055 => [true, false],
                r if r < 0.1 => [true, true],
                _ => [false, true],
            };
            assert_eq!(
                paths.map(|p| p > 0),
                want_paths,
                "radius {radius}: {paths:?}"
            );
        }
    }

    /// The corner cells that `candidate_rows` cuts hold no particle within the radius, also
    /// for particles on the cells' edges and at the radius exactly (a lattice of the cell's
    /// side, queried from lattice points shifted by a quarter, a half and by 1e-12 cells),
    /// and the share cut over random queries is the geometric 68.5 % (1 - 0.315: the part
    /// of a cell within 2 cells of the far corner's near vertex) within 0.01, 2.7 standard
    /// errors of the 16,000 corners sampled (0.0037; the seed is fixed, and the code's share
    /// is 0.686): a gap formula that cuts too little or too much fails it.
    #[test]
    fn corner_cuts_drop_only_cells_out_of_reach() {
        let radius = 0.1;
        let cell = 0.5 * radius;
        let mut x = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                x.push(DVec2::new(i as f64 * cell, j as f64 * cell));
            }
        }
        let mut seed = 5u64;
        x.extend((0..3000).map(|_| DVec2::new(rng(&mut seed), rng(&mut seed)) * 39.0 * cell));
        let mut g = CellGrid::default();
        g.set_bounds(DVec2::ZERO, DVec2::splat(39.0 * cell), radius);
        g.build(&x);
        let r2 = radius * radius;
        let mut queries: Vec<DVec2> = Vec::new();
        for i in 4..36 {
            for j in 4..36 {
                for (a, b) in [(0.0, 0.0), (0.25, 0.5), (0.5, 0.5), (1e-12, -1e-12)] {
                    queries.push(DVec2::new(i as f64 + a, j as f64 + b) * cell);
                }
            }
        }
        let random = queries.len();
        queries.extend((0..4000).map(|_| {
            (DVec2::new(rng(&mut seed), rng(&mut seed)) * 30.0 + DVec2::splat(4.0)) * cell
        }));
        let (mut cut, mut corners) = (0, 0);
        for (q, &xq) in queries.iter().enumerate() {
            let rows = g.candidate_rows(xq, r2);
            let (ix, iy) = g.cell_coords(xq);
            for (row, jy) in [(0, iy - 2), (4, iy + 2)] {
                let full = g.five_cells(ix, jy);
                let left = g.cell_range(jy * g.nx + ix - 2);
                let right = g.cell_range(jy * g.nx + ix + 2);
                let kept = rows[row].clone();
                for (part, gone) in [
                    (&left, kept.start > full.start),
                    (&right, kept.end < full.end),
                ] {
                    if gone {
                        for &j in &g.order()[part.clone()] {
                            let d2 = (xq - x[j as usize]).length_squared();
                            assert!(d2 >= r2, "query {xq}: a cut cell holds a neighbour");
                        }
                    }
                    if q >= random {
                        corners += 1;
                        cut += usize::from(gone);
                    }
                }
                assert!(kept.start >= full.start && kept.end <= full.end);
            }
            for (row, jy) in rows[1..4].iter().zip(iy - 1..) {
                assert_eq!(*row, g.five_cells(ix, jy));
            }
        }
        let share = cut as f64 / corners as f64;
        assert!((share - 0.685).abs() < 0.01, "cut share {share}");
    }

    /// The half candidate sets visit every pair within the radius exactly once.
    #[test]
    fn later_candidates_visit_each_pair_once() {
        let mut seed = 11u64;
        let n = 2000;
        let x: Vec<DVec2> = (0..n)
            .map(|_| DVec2::new(rng(&mut seed) * 1.3, rng(&mut seed)))
            .collect();
        let radius = 0.07;
        let mut g = CellGrid::default();
        g.set_bounds(DVec2::ZERO, DVec2::new(1.3, 1.0), radius);
        g.build(&x);
        let mut found = Vec::new();
        for c in 0..g.n_cells() {
            for k in g.cell_range(c) {
                let a = g.order()[k] as usize;
                g.for_each_later_candidate(c, k, |b| {
                    if x[a].distance(x[b]) < radius {
                        found.push((a.min(b), a.max(b)));
                    }
                });
            }
        }
        let visits = found.len();
        found.sort();
        found.dedup();
        assert_eq!(found.len(), visits, "a pair was visited twice");
        let mut brute = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                if x[a].distance(x[b]) < radius {
                    brute.push((a, b));
                }
            }
        }
        assert_eq!(found, brute);
    }

    /// The chunked parallel count equals the sequential count over chunk boundaries.
    #[test]
    fn cell_order_breaks_equal_a_sequential_count() {
        let mut seed = 5u64;
        let x: Vec<DVec2> = (0..10_000)
            .map(|_| DVec2::new(rng(&mut seed), rng(&mut seed)))
            .collect();
        let mut g = CellGrid::default();
        g.set_bounds(DVec2::ZERO, DVec2::ONE, 0.1);
        let cells: Vec<usize> = x.iter().map(|&p| g.cell_index(p)).collect();
        let sequential = cells.windows(2).filter(|w| w[1] < w[0]).count();
        assert_eq!(g.cell_order_breaks(&x), sequential);
        assert_eq!(g.cell_order_breaks(&x[..1]), 0);
        assert_eq!(g.cell_order_breaks(&[]), 0);
    }

    #[test]
    fn sort_permutation_is_a_permutation_grouped_by_cell() {
        let mut seed = 3u64;
        let x: Vec<DVec2> = (0..1000)
            .map(|_| DVec2::new(rng(&mut seed), rng(&mut seed)))
            .collect();
        let mut g = CellGrid::default();
        g.set_bounds(DVec2::ZERO, DVec2::ONE, 0.2);
        let mut perm = Vec::new();
        g.sort_permutation(&x, &mut perm);
        let mut seen = perm.clone();
        seen.sort();
        assert!(seen.iter().enumerate().all(|(i, &p)| p as usize == i));
        let cells: Vec<usize> = perm.iter().map(|&p| g.cell_index(x[p as usize])).collect();
        assert!(cells.windows(2).all(|w| w[0] <= w[1]));
        // stable: a cell's particles in increasing index
        let mut stable = perm.windows(2).zip(cells.windows(2));
        assert!(stable.all(|(p, c)| c[0] < c[1] || p[0] < p[1]));
        // a build over as many other positions (the order's length kept) is a fresh
        // grid's build, cell ranges, order and padding alike
        let y: Vec<DVec2> = (0..1000)
            .map(|_| DVec2::new(rng(&mut seed), rng(&mut seed)))
            .collect();
        g.build(&y);
        let mut fresh = CellGrid::default();
        fresh.set_bounds(DVec2::ZERO, DVec2::ONE, 0.2);
        fresh.build(&y);
        assert_eq!((&g.start, &g.order), (&fresh.start, &fresh.order));
        assert!(g.order[1000..].iter().all(|&k| k == u32::MAX));
        assert_eq!(g.cell_range(g.n_cells() - 1).end, 1000);
        let sorted: Vec<DVec2> = perm.iter().map(|&p| x[p as usize]).collect();
        assert_eq!(g.cell_order_breaks(&sorted), 0);
        // random order: about half of the neighbours in memory are out of cell order
        let breaks = g.cell_order_breaks(&x);
        assert!(breaks > 400 && breaks < 600, "{breaks}");
    }
}
