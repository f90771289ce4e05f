//! The `grid` signal: a field J measured on a regular grid and interpolated between the nodes
//! (docs/model.md §2.3, (2.8)).
//!
//! # The grid
//!
//! Node (i, k), i < nx columns along x1 and k < ny rows along x2, sits at
//! `origin + (i dx, k dy)` and holds the value G[k, i]; the values are stored row-major, row k
//! being the x2 index. Between the nodes G is interpolated by cubic convolution (Keys 1981,
//! a = -1/2, i.e. Catmull-Rom) on the 4x4 neighbourhood of the cell, the values one node beyond
//! the border being extended by Keys's own boundary rule f[-1] = 3 f[0] - 3 f[1] + f[2] (and its
//! mirror at the far side). The interpolant passes through every node, reproduces quadratic
//! data exactly (Keys's kernel is third-order) and has a continuous gradient everywhere inside
//! the grid's rectangle, the border cells included. On each cell the interpolant is a bicubic
//! polynomial in the cell's fractions, computed once from the cell's neighbourhood ([`Patch`]),
//! which a run keeps while it stays in the cell.
//!
//! Outside the rectangle the signal is `J(x) = G(p) + |x - p|^2`, p being x clamped onto the
//! rectangle: continuous across the border and rising away from it, so a vehicle that leaves the
//! measured area is pulled back towards it. The penalty is in the signal's units per squared
//! length unit.
//!
//! # Files ([`Grid::read`], chosen by the extension)
//!
//! * `.csv`: plain numbers separated by commas (spaces around them allowed), one grid row per
//!   line. The FIRST row read is the row at x2 = origin[1] (the lowest x2): row k of the file is
//!   x2 = origin[1] + k dy, and column i is x1 = origin[0] + i dx. Lines starting with `#` and
//!   empty lines are ignored; every row must have the same number of columns.
//! * `.npy`: a 2-D array of float64 (float32 is accepted and converted), C or Fortran order, of
//!   shape (ny, nx), entry [k, i] having the same meaning as above.
//!
//! A grid has at least 4 rows and 4 columns and at most [`Grid::MAX_NODES`] nodes, all finite;
//! a file larger than [`MAX_FILE_BYTES`] is refused before it is read.

use crate::geometry::Vec2;
use hybrid_core::param::ParamError;
use std::path::Path;
use std::sync::Arc;

/// The largest grid file [`Grid::read`] reads, in bytes (checked before reading it).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// The fewest rows and columns a grid has (cubic convolution's 4x4 neighbourhood).
pub const MIN_SIDE: usize = 4;

/// A field sampled on a regular grid: node (i, k) at origin + (i dx, k dy), i < nx columns along
/// x1, k < ny rows along x2 (docs/model.md §2.3, (2.8)).
#[derive(Clone, PartialEq)]
pub struct Grid {
    origin: Vec2,
    spacing: Vec2,
    nx: usize,
    ny: usize,
    /// Row-major, row k = x2 index.
    values: Arc<[f64]>,
    /// (1/dx, 1/dy), for the evaluation.
    inverse: Vec2,
    /// The upper-right corner origin + ((nx - 1) dx, (ny - 1) dy).
    upper: Vec2,
    /// (n - 1, n - 2) along x1 and x2: the last node and the last cell.
    last: [(f64, i32); 2],
    min: f64,
    max: f64,
}

impl std::fmt::Debug for Grid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Grid")
            .field("origin", &[self.origin.x, self.origin.y])
            .field("spacing", &[self.spacing.x, self.spacing.y])
            .field("nx", &self.nx)
            .field("ny", &self.ny)
            .field("min", &self.min)
            .field("max", &self.max)
            .finish_non_exhaustive()
    }
}

impl Grid {
    /// The most nodes a grid has.
    pub const MAX_NODES: usize = 1 << 20;

    /// The grid with `nx` columns and `ny` rows of `values` (row-major, row k = x2 index) from
    /// `origin` with `spacing` (docs/model.md §2.3, (2.8)). Errors name the key at fault:
    /// `origin` (not finite), `spacing` (not finite and > 0, or a grid whose extent or inverse
    /// spacing is not finite) or `values` (fewer than 4 rows or columns, more than
    /// [`Grid::MAX_NODES`] nodes, a length other than nx ny, a value that is not finite).
    pub fn new(
        origin: Vec2,
        spacing: Vec2,
        nx: usize,
        ny: usize,
        values: Vec<f64>,
    ) -> Result<Self, ParamError> {
        check_geometry(origin, spacing, nx, ny)?;
        check_values(nx, ny, &values)?;
        let (min, max) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        Ok(Self {
            origin,
            spacing,
            nx,
            ny,
            values: values.into(),
            inverse: Vec2::new(1.0 / spacing.x, 1.0 / spacing.y),
            upper: upper_corner(origin, spacing, nx, ny),
            last: [nx, ny].map(|n| ((n - 1) as f64, n as i32 - 2)),
            min,
            max,
        })
    }

    /// Reads a grid file, `.csv` or `.npy` by its extension (module documentation): returns
    /// (nx, ny, row-major values). The values are finite, nx and ny at least 4 and nx ny at most
    /// [`Grid::MAX_NODES`].
    pub fn read(path: &Path) -> Result<(usize, usize, Vec<f64>), GridFileError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("csv") => parse_csv(&read_bounded(path)?),
            Some("npy") => parse_npy(&read_bounded(path)?),
            _ => Err(GridFileError::Format {
                path: path.display().to_string(),
            }),
        }
    }

    /// The text of a CSV grid file (the module documentation's layout), as [`Grid::read`]
    /// reads it: (nx, ny, row-major values).
    pub fn parse_csv(data: &[u8]) -> Result<(usize, usize, Vec<f64>), GridFileError> {
        parse_csv(data)
    }

    /// The signal at `x`: the bicubic interpolant inside the grid's rectangle, `G(p) + |x - p|^2`
    /// outside it, p being x clamped onto the rectangle (docs/model.md §2.3, (2.8)).
    #[inline]
    pub fn value(&self, x: &Vec2) -> f64 {
        self.evaluate(x, |cx, cy, t, s| self.bicubic(cx, cy).value(t, s))
    }

    /// [`Grid::value`], with the interpolant's polynomial on x's cell taken from `patch` where
    /// it holds that cell's, and kept there otherwise: the same number, at a fraction of the
    /// cost while a run stays in the cells it was last in. A patch serves one grid: new, or last
    /// used with this one.
    #[inline(always)]
    pub fn value_in(&self, x: &Vec2, patch: &mut Patch) -> f64 {
        self.evaluate(x, |cx, cy, t, s| {
            let key = cy * self.nx + cx;
            patch.on(cx, cy, key, || self.bicubic(cx, cy)).value(t, s)
        })
    }

    /// J at `x` with the interpolant on cell (cx, cy) at its fractions (t, s) by
    /// `g(cx, cy, t, s)`.
    #[inline(always)]
    fn evaluate(&self, x: &Vec2, g: impl FnOnce(usize, usize, f64, f64) -> f64) -> f64 {
        let (cx, tx) = cell(x.x, self.origin.x, self.inverse.x, self.last[0]);
        let (cy, ty) = cell(x.y, self.origin.y, self.inverse.y, self.last[1]);
        let g = g(cx, cy, tx, ty);
        let ex = x.x - clamp(x.x, self.origin.x, self.upper.x);
        let ey = x.y - clamp(x.y, self.origin.y, self.upper.y);
        g + ex * ex + ey * ey
    }

    /// The interpolant on cell (cx, cy) as a polynomial in the cell's fractions (t, s):
    /// G = sum a[i][j] t^i s^j, a = Wx^T F Wy, F the 4 x 4 neighbourhood and Wx, Wy the
    /// kernel's weights as cubics ([`weights`]).
    #[inline(never)]
    fn bicubic(&self, cx: usize, cy: usize) -> Bicubic {
        let (bx, wx) = weights(cx, self.nx);
        let (by, wy) = weights(cy, self.ny);
        // r[l][i]: row l of the neighbourhood, as a cubic in t.
        let mut r = [[0.0; 4]; 4];
        for (l, r) in r.iter_mut().enumerate() {
            let f = &self.values[(by + l) * self.nx + bx..][..4];
            for (i, r) in r.iter_mut().enumerate() {
                *r = (f[0] * wx[0][i] + f[1] * wx[1][i]) + (f[2] * wx[2][i] + f[3] * wx[3][i]);
            }
        }
        let mut a = [[0.0; 4]; 4];
        for (i, a) in a.iter_mut().enumerate() {
            for (j, a) in a.iter_mut().enumerate() {
                *a = (wy[0][j] * r[0][i] + wy[1][j] * r[1][i])
                    + (wy[2][j] * r[2][i] + wy[3][j] * r[3][i]);
            }
        }
        Bicubic {
            cell: cy * self.nx + cx,
            a,
        }
    }

    /// The position of node (0, 0).
    pub fn origin(&self) -> Vec2 {
        self.origin
    }

    /// The spacing (dx, dy) of the nodes.
    pub fn spacing(&self) -> Vec2 {
        self.spacing
    }

    /// The number of columns, along x1.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// The number of rows, along x2.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// The node values, row-major, row k = x2 index.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The smallest node value.
    pub fn min(&self) -> f64 {
        self.min
    }

    /// The largest node value.
    pub fn max(&self) -> f64 {
        self.max
    }

    /// The grid's rectangle: its lower-left and upper-right corners.
    pub fn extent(&self) -> (Vec2, Vec2) {
        (self.origin, self.upper)
    }
}

fn upper_corner(origin: Vec2, spacing: Vec2, nx: usize, ny: usize) -> Vec2 {
    let span = Vec2::new((nx - 1) as f64 * spacing.x, (ny - 1) as f64 * spacing.y);
    origin + span
}

/// `origin` and `spacing` of [`Grid::new`], for `nx` x `ny` nodes (at least 4 each).
fn check_geometry(origin: Vec2, spacing: Vec2, nx: usize, ny: usize) -> Result<(), ParamError> {
    if !(origin.x.is_finite() && origin.y.is_finite()) {
        let reason = format!("must be finite (got [{}, {}])", origin.x, origin.y);
        return Err(ParamError::new("origin", reason));
    }
    let positive = |d: f64| d.is_finite() && d > 0.0 && (1.0 / d).is_finite();
    if !(positive(spacing.x) && positive(spacing.y)) {
        let reason = format!(
            "must be two finite numbers > 0 (got [{}, {}])",
            spacing.x, spacing.y
        );
        return Err(ParamError::new("spacing", reason));
    }
    if nx >= MIN_SIDE && ny >= MIN_SIDE {
        let upper = upper_corner(origin, spacing, nx, ny);
        if !(upper.x.is_finite() && upper.y.is_finite()) {
            let reason = "puts the grid's far corner beyond the finite numbers".to_string();
            return Err(ParamError::new("spacing", reason));
        }
    }
    Ok(())
}

/// `values` of [`Grid::new`] for `nx` x `ny` nodes.
fn check_values(nx: usize, ny: usize, values: &[f64]) -> Result<(), ParamError> {
    let fail = |reason: String| Err(ParamError::new("values", reason));
    if nx < MIN_SIDE || ny < MIN_SIDE {
        return fail(format!(
            "must have at least {MIN_SIDE} rows and {MIN_SIDE} columns (got {ny} x {nx})"
        ));
    }
    match nx.checked_mul(ny) {
        Some(n) if n <= Grid::MAX_NODES => {
            if values.len() != n {
                return fail(format!(
                    "must have nx ny = {n} entries (got {})",
                    values.len()
                ));
            }
        }
        _ => {
            return fail(format!(
                "must have at most {} nodes (got {ny} x {nx})",
                Grid::MAX_NODES
            ))
        }
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(j) => fail(format!(
            "must be finite (got {} at row {}, column {})",
            values[j],
            j / nx,
            j % nx
        )),
        None => Ok(()),
    }
}

/// The cell along one axis that holds coordinate `x`, and x's fraction t in [0, 1] of it: the
/// nearest border point's outside the grid. `last` is (n - 1, n - 2) for n nodes on the axis.
#[inline(always)]
fn cell(x: f64, lower: f64, inverse: f64, last: (f64, i32)) -> (usize, f64) {
    let u = clamp((x - lower) * inverse, 0.0, last.0);
    // u >= 0 (or NaN, which casts to 0), so the cast is the floor; n <= MAX_NODES fits an i32,
    // whose conversions are single instructions.
    let cell = (u as i32).min(last.1);
    (cell as usize, u - cell as f64)
}

/// x clamped onto [lo, hi] (lo <= hi), NaN onto lo: two comparisons that compile to a maximum
/// and a minimum, where `f64::clamp` also checks its bounds.
#[inline(always)]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x > lo { x } else { lo };
    if x < hi {
        x
    } else {
        hi
    }
}

/// The first of the 4 nodes along one axis that weigh in on `cell`, and their weights as cubics
/// in the cell's fraction t (w[k][i]: node k's, of t^i): Keys's cubic convolution kernel
/// (a = -1/2), with the border's extrapolated node folded into the 4 real ones.
fn weights(cell: usize, n: usize) -> (usize, [[f64; 4]; 4]) {
    // The interior's: w_-1 = (-t^3 + 2t^2 - t)/2, w_0 = (3t^3 - 5t^2 + 2)/2,
    // w_1 = (-3t^3 + 4t^2 + t)/2, w_2 = (t^3 - t^2)/2.
    if cell == 0 {
        // f[-1] = 3 f[0] - 3 f[1] + f[2].
        let w = [
            [1.0, -1.5, 0.5, 0.0],
            [0.0, 2.0, -1.0, 0.0],
            [0.0, -0.5, 0.5, 0.0],
            [0.0; 4],
        ];
        (0, w)
    } else if cell == n - 2 {
        // f[n] = 3 f[n-1] - 3 f[n-2] + f[n-3].
        let w = [
            [0.0; 4],
            [0.0, -0.5, 0.5, 0.0],
            [1.0, 0.0, -1.0, 0.0],
            [0.0, 0.5, 0.5, 0.0],
        ];
        (n - 4, w)
    } else {
        let w = [
            [0.0, -0.5, 1.0, -0.5],
            [1.0, 0.0, -2.5, 1.5],
            [0.0, 0.5, 2.0, -1.5],
            [0.0, 0.0, -0.5, 0.5],
        ];
        (cell - 1, w)
    }
}

/// The interpolant of a grid on the cells it was last evaluated in, each as a polynomial in
/// the cell's fractions ([`Grid::value_in`]): one entry for each parity of (cx, cy), so that
/// the four cells round a node, between which a vehicle's dither carries it back and forth,
/// are kept together, and a lookup is one comparison.
#[derive(Debug, Clone)]
pub struct Patch {
    cells: [Bicubic; 4],
}

impl Default for Patch {
    fn default() -> Self {
        Self::new()
    }
}

impl Patch {
    /// No cell's.
    pub const fn new() -> Self {
        Self {
            cells: [Bicubic::NONE; 4],
        }
    }

    /// The polynomial on cell (cx, cy), whose key is `key`: kept, or made by `make`.
    #[inline(always)]
    fn on(&mut self, cx: usize, cy: usize, key: usize, make: impl FnOnce() -> Bicubic) -> &Bicubic {
        let entry = &mut self.cells[(cx & 1) | (cy & 1) << 1];
        if entry.cell != key {
            *entry = make();
        }
        entry
    }
}

/// The interpolant on one cell, as a polynomial in the cell's fractions, or on none.
#[derive(Debug, Clone)]
struct Bicubic {
    /// The cell cy nx + cx; usize::MAX for none.
    cell: usize,
    /// G = sum a[i][j] t^i s^j.
    a: [[f64; 4]; 4],
}

impl Bicubic {
    const NONE: Bicubic = Bicubic {
        cell: usize::MAX,
        a: [[0.0; 4]; 4],
    };

    /// G at the fractions (t, s), in Estrin's scheme in t and then in s: (a0 + a1 t) +
    /// t^2 (a2 + a3 t), four dependent operations where Horner's rule takes six.
    #[inline(always)]
    fn value(&self, t: f64, s: f64) -> f64 {
        let a = &self.a;
        let (t2, s2) = (t * t, s * s);
        let row = |j: usize| (a[0][j] + a[1][j] * t) + t2 * (a[2][j] + a[3][j] * t);
        (row(0) + row(1) * s) + s2 * (row(2) + row(3) * s)
    }
}

/// A grid file that cannot be used ([`Grid::read`]). Lines and columns count from 1, array
/// indices from 0.
#[derive(Debug, thiserror::Error)]
pub enum GridFileError {
    /// The file is missing or unreadable.
    #[error("cannot read grid file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The extension is neither `.csv` nor `.npy`.
    #[error("grid file {path} must end in .csv or .npy")]
    Format {
        /// The file.
        path: String,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("grid file {path} has {bytes} bytes, more than the {limit} a grid file may have")]
    FileTooLarge {
        /// The file.
        path: String,
        /// Its size.
        bytes: u64,
        /// [`MAX_FILE_BYTES`].
        limit: u64,
    },
    /// More than [`Grid::MAX_NODES`] nodes.
    #[error("grid has more than {limit} nodes ({rows} rows x {columns} columns or more)")]
    TooManyNodes {
        /// The rows found (so far, for a CSV file).
        rows: usize,
        /// The columns.
        columns: usize,
        /// [`Grid::MAX_NODES`].
        limit: usize,
    },
    /// Fewer than 4 rows or columns.
    #[error("grid has {rows} rows x {columns} columns; it needs at least 4 of each")]
    TooSmall {
        /// The rows.
        rows: usize,
        /// The columns.
        columns: usize,
    },
    /// The CSV file is not UTF-8 text.
    #[error("line {line}: not UTF-8 text (a grid file is plain numbers separated by commas)")]
    NotText {
        /// The first line that is not.
        line: usize,
    },
    /// A CSV row with another number of columns than the first row.
    #[error("line {line}: {found} columns, but the first row has {expected}")]
    Ragged {
        /// The line.
        line: usize,
        /// The first row's column count.
        expected: usize,
        /// This line's.
        found: usize,
    },
    /// A CSV cell that is not a number.
    #[error("line {line}, column {column}: `{text}` is not a number")]
    NotANumber {
        /// The line.
        line: usize,
        /// The column.
        column: usize,
        /// The cell, trimmed.
        text: String,
    },
    /// A CSV cell that is NaN or infinite.
    #[error("line {line}, column {column}: {value} is not a finite number")]
    NonFiniteCell {
        /// The line.
        line: usize,
        /// The column.
        column: usize,
        /// The value read.
        value: f64,
    },
    /// An .npy entry that is NaN or infinite.
    #[error("entry [{row}, {column}] is {value}, not a finite number")]
    NonFiniteEntry {
        /// Its row k (x2 index).
        row: usize,
        /// Its column i (x1 index).
        column: usize,
        /// The value read.
        value: f64,
    },
    /// An .npy array that is not 2-D.
    #[error("the .npy array has shape {shape:?}; a grid is a 2-D array of shape (ny, nx)")]
    NpyShape {
        /// Its shape.
        shape: Vec<usize>,
    },
    /// An .npy array of another type than float64 or float32.
    #[error("the .npy array's dtype is {descriptor}; a grid is float64 or float32")]
    NpyDtype {
        /// The array's type descriptor.
        descriptor: String,
    },
    /// An .npy file that cannot be parsed.
    #[error("not a valid .npy file: {reason}")]
    Npy {
        /// The reader's message.
        reason: String,
    },
}

/// The bytes of `path`, if it has at most [`MAX_FILE_BYTES`] (checked before reading).
fn read_bounded(path: &Path) -> Result<Vec<u8>, GridFileError> {
    use std::io::Read;
    let io = |source| GridFileError::Io {
        path: path.display().to_string(),
        source,
    };
    let too_large = |bytes| GridFileError::FileTooLarge {
        path: path.display().to_string(),
        bytes,
        limit: MAX_FILE_BYTES,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let bytes = file.metadata().map_err(io)?.len();
    if bytes > MAX_FILE_BYTES {
        return Err(too_large(bytes));
    }
    let mut data = Vec::with_capacity(bytes as usize);
    // The file may grow between the check and the read: read one byte more than allowed at most.
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut data)
        .map_err(io)?;
    if data.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(data.len() as u64));
    }
    Ok(data)
}

/// The grid of a CSV file's bytes (module documentation).
fn parse_csv(data: &[u8]) -> Result<(usize, usize, Vec<f64>), GridFileError> {
    let text = std::str::from_utf8(data).map_err(|e| GridFileError::NotText {
        line: 1 + data[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count(),
    })?;
    let mut values = Vec::new();
    let (mut rows, mut columns) = (0, 0);
    for (j, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let found = parse_row(line, j + 1, &mut values)?;
        if rows == 0 {
            columns = found;
        } else if found != columns {
            let (expected, line) = (columns, j + 1);
            return Err(GridFileError::Ragged {
                line,
                expected,
                found,
            });
        }
        rows += 1;
        if values.len() > Grid::MAX_NODES {
            let limit = Grid::MAX_NODES;
            return Err(GridFileError::TooManyNodes {
                rows,
                columns,
                limit,
            });
        }
    }
    if rows < MIN_SIDE || columns < MIN_SIDE {
        return Err(GridFileError::TooSmall { rows, columns });
    }
    Ok((columns, rows, values))
}

/// Appends the numbers of one CSV line (number `line`) to `values`; returns how many.
fn parse_row(text: &str, line: usize, values: &mut Vec<f64>) -> Result<usize, GridFileError> {
    let mut count = 0;
    for (c, cell) in text.split(',').enumerate() {
        let (cell, column) = (cell.trim(), c + 1);
        let value: f64 = cell.parse().map_err(|_| GridFileError::NotANumber {
            line,
            column,
            text: cell.chars().take(40).collect(),
        })?;
        if !value.is_finite() {
            return Err(GridFileError::NonFiniteCell {
                line,
                column,
                value,
            });
        }
        values.push(value);
        count += 1;
        // A line longer than a grid may be: stop before storing it all.
        if count > Grid::MAX_NODES {
            let limit = Grid::MAX_NODES;
            return Err(GridFileError::TooManyNodes {
                rows: 1,
                columns: count,
                limit,
            });
        }
    }
    Ok(count)
}

/// The grid of an .npy file's bytes (module documentation). The header is checked first, so
/// that no shape it claims is allocated before it is known to be a grid's.
fn parse_npy(data: &[u8]) -> Result<(usize, usize, Vec<f64>), GridFileError> {
    use ndarray::Array2;
    use ndarray_npy::{npy::header::Header, ReadNpyError, ReadNpyExt};
    let npy = |e: &dyn std::fmt::Display| GridFileError::Npy {
        reason: e.to_string(),
    };
    let header = Header::from_reader(&mut &data[..]).map_err(|e| npy(&e))?;
    let &[ny, nx] = header.shape.as_slice() else {
        return Err(GridFileError::NpyShape {
            shape: header.shape,
        });
    };
    if nx.checked_mul(ny).is_none_or(|n| n > Grid::MAX_NODES) {
        let (rows, columns, limit) = (ny, nx, Grid::MAX_NODES);
        return Err(GridFileError::TooManyNodes {
            rows,
            columns,
            limit,
        });
    }
    if nx < MIN_SIDE || ny < MIN_SIDE {
        return Err(GridFileError::TooSmall {
            rows: ny,
            columns: nx,
        });
    }
    let wrong_dtype = |e: ReadNpyError| match e {
        ReadNpyError::WrongDescriptor(d) => GridFileError::NpyDtype {
            descriptor: d.to_string(),
        },
        e => npy(&e),
    };
    let array = match Array2::<f64>::read_npy(data) {
        Ok(a) => a,
        Err(ReadNpyError::WrongDescriptor(_)) => Array2::<f32>::read_npy(data)
            .map_err(wrong_dtype)?
            .mapv(f64::from),
        Err(e) => return Err(npy(&e)),
    };
    // Logical (row-major) order whatever the file's memory order.
    let values: Vec<f64> = array.iter().copied().collect();
    if let Some(j) = values.iter().position(|v| !v.is_finite()) {
        let (row, column, value) = (j / nx, j % nx, values[j]);
        return Err(GridFileError::NonFiniteEntry { row, column, value });
    }
    Ok((nx, ny, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of `f` at the nodes.
    fn sampled(origin: Vec2, spacing: Vec2, nx: usize, ny: usize, f: impl Fn(Vec2) -> f64) -> Grid {
        let mut values = Vec::with_capacity(nx * ny);
        for k in 0..ny {
            for i in 0..nx {
                values.push(f(
                    origin + Vec2::new(i as f64 * spacing.x, k as f64 * spacing.y)
                ));
            }
        }
        Grid::new(origin, spacing, nx, ny, values).unwrap()
    }

    /// Values with no pattern (a hash of the index), in [-1, 1).
    fn scrambled(j: usize) -> f64 {
        let h = (j as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
        h as f64 / (1u64 << 52) as f64 - 1.0
    }

    #[test]
    fn nodes_are_reproduced() {
        let (nx, ny) = (6, 5);
        let values: Vec<f64> = (0..nx * ny).map(scrambled).collect();
        // Dyadic spacing: the nodes' coordinates are exact, and so are the values.
        let grid = Grid::new(
            Vec2::new(-1.0, 2.0),
            Vec2::new(0.5, 0.25),
            nx,
            ny,
            values.clone(),
        );
        let grid = grid.unwrap();
        for k in 0..ny {
            for i in 0..nx {
                let x = Vec2::new(-1.0 + 0.5 * i as f64, 2.0 + 0.25 * k as f64);
                let (g, v) = (grid.value(&x), values[k * nx + i]);
                // A node starts its cell (t = s = 0) but on the far borders, where it ends one.
                match i + 1 < nx && k + 1 < ny {
                    true => assert_eq!(g, v, "node ({i}, {k})"),
                    false => assert!((g - v).abs() < 1e-15, "node ({i}, {k}): {g} vs {v}"),
                }
            }
        }
        // Any spacing: to rounding.
        let grid = Grid::new(
            Vec2::new(0.3, -0.7),
            Vec2::new(0.1, 0.37),
            nx,
            ny,
            values.clone(),
        );
        let grid = grid.unwrap();
        for k in 0..ny {
            for i in 0..nx {
                let x = Vec2::new(0.3 + 0.1 * i as f64, -0.7 + 0.37 * k as f64);
                let err = (grid.value(&x) - values[k * nx + i]).abs();
                assert!(err < 1e-13, "node ({i}, {k}): error {err}");
            }
        }
    }

    #[test]
    fn quadratics_are_reproduced_in_every_cell() {
        let f = |p: Vec2| {
            let (x, y) = (p.x, p.y);
            1.5 * x * x - 0.8 * x * y + 0.6 * y * y + 0.3 * x - 1.1 * y + 0.25
        };
        let (origin, spacing) = (Vec2::new(-1.3, 0.7), Vec2::new(0.25, 0.4));
        let grid = sampled(origin, spacing, 7, 5, f);
        let (lo, hi) = grid.extent();
        let n = 61;
        let mut worst: f64 = 0.0;
        for a in 0..=n {
            for b in 0..=n {
                let s = Vec2::new(a as f64 / n as f64, b as f64 / n as f64);
                let x = lo + (hi - lo).component_mul(&s);
                worst = worst.max((grid.value(&x) - f(x)).abs());
            }
        }
        assert!(worst < 1e-12, "largest error {worst}");
    }

    /// One-sided differences of `g` either side of `x` along `e`.
    fn slopes(grid: &Grid, x: Vec2, e: Vec2) -> (f64, f64) {
        let h = 1e-7;
        let left = (grid.value(&x) - grid.value(&(x - h * e))) / h;
        let right = (grid.value(&(x + h * e)) - grid.value(&x)) / h;
        (left, right)
    }

    #[test]
    fn gradient_is_continuous_across_node_lines() {
        let f = |p: Vec2| (1.3 * p.x).sin() * (0.9 * p.y).cos() + 0.2 * p.x * p.x * p.y;
        let grid = sampled(Vec2::new(0.0, 0.0), Vec2::new(0.3, 0.2), 8, 9, f);
        for i in 1..7 {
            for y in [0.05, 0.31, 1.1, 1.57] {
                let x = Vec2::new(0.3 * i as f64, y);
                let (l, r) = slopes(&grid, x, Vec2::x());
                assert!((l - r).abs() < 1e-6, "d/dx1 at {x:?}: {l} vs {r}");
            }
        }
        for k in 1..8 {
            for x1 in [0.05, 0.44, 1.2, 2.07] {
                let x = Vec2::new(x1, 0.2 * k as f64);
                let (l, r) = slopes(&grid, x, Vec2::y());
                assert!((l - r).abs() < 1e-6, "d/dx2 at {x:?}: {l} vs {r}");
            }
        }
    }

    #[test]
    fn outside_the_rectangle_the_signal_rises() {
        let grid = sampled(Vec2::new(1.0, -1.0), Vec2::new(0.5, 0.5), 5, 6, |p| {
            p.x + 2.0 * p.y
        });
        let (lo, hi) = grid.extent();
        assert_eq!((lo, hi), (Vec2::new(1.0, -1.0), Vec2::new(3.0, 1.5)));
        for (x, p) in [
            (Vec2::new(5.0, 0.0), Vec2::new(3.0, 0.0)),
            (Vec2::new(-2.0, 4.0), Vec2::new(1.0, 1.5)),
            (Vec2::new(2.0, -3.5), Vec2::new(2.0, -1.0)),
        ] {
            let expected = grid.value(&p) + (x - p).norm_squared();
            assert!((grid.value(&x) - expected).abs() < 1e-12, "{x:?}");
        }
        // Continuous at the border, and pulled back from it.
        let edge = Vec2::new(3.0, 0.3);
        let just_out = edge + Vec2::new(1e-9, 0.0);
        assert!((grid.value(&just_out) - grid.value(&edge)).abs() < 1e-8);
        let far = grid.value(&Vec2::new(13.0, 0.3));
        assert!((far - (grid.value(&edge) + 100.0)).abs() < 1e-9, "{far}");
        assert!(grid.value(&Vec2::new(f64::NAN, 0.0)).is_nan());
    }

    #[test]
    fn new_names_the_key_at_fault() {
        let o = Vec2::zeros();
        let d = Vec2::new(1.0, 1.0);
        let key = |r: Result<Grid, ParamError>| r.unwrap_err().field;
        assert_eq!(
            key(Grid::new(Vec2::new(f64::NAN, 0.0), d, 4, 4, vec![0.0; 16])),
            "origin"
        );
        assert_eq!(
            key(Grid::new(o, Vec2::new(0.0, 1.0), 4, 4, vec![0.0; 16])),
            "spacing"
        );
        assert_eq!(
            key(Grid::new(
                o,
                Vec2::new(1.0, f64::INFINITY),
                4,
                4,
                vec![0.0; 16]
            )),
            "spacing"
        );
        assert_eq!(
            key(Grid::new(o, Vec2::new(1e-320, 1.0), 4, 4, vec![0.0; 16])),
            "spacing"
        );
        assert_eq!(
            key(Grid::new(o, Vec2::new(1e308, 1.0), 4, 4, vec![0.0; 16])),
            "spacing"
        );
        assert_eq!(key(Grid::new(o, d, 4, 4, vec![0.0; 15])), "values");
        assert_eq!(key(Grid::new(o, d, 3, 5, vec![0.0; 15])), "values");
        let mut nan = vec![0.0; 16];
        nan[6] = f64::NAN;
        let err = Grid::new(o, d, 4, 4, nan).unwrap_err();
        assert_eq!(err.field, "values");
        assert!(err.reason.contains("row 1, column 2"), "{err}");
        let err = Grid::new(o, d, 1 << 11, 1 << 10, vec![]).unwrap_err();
        assert!(
            err.field == "values" && err.reason.contains("at most"),
            "{err}"
        );
        assert!(Grid::new(o, d, usize::MAX, 4, vec![]).is_err());
        let g = Grid::new(o, d, 4, 4, (0..16).map(|j| j as f64 - 3.0).collect()).unwrap();
        assert_eq!((g.min(), g.max(), g.nx(), g.ny()), (-3.0, 12.0, 4, 4));
        assert_eq!((g.origin(), g.spacing(), g.values()[5]), (o, d, 2.0));
    }

    /// A path of the test's own under the temporary directory.
    fn temp_path(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("hsim-grid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// [`Grid::read`] of a file holding `contents`, removed afterwards.
    fn read(name: &str, contents: &[u8]) -> Result<(usize, usize, Vec<f64>), GridFileError> {
        let path = temp_path(name);
        std::fs::write(&path, contents).unwrap();
        let read = Grid::read(&path);
        std::fs::remove_file(&path).unwrap();
        read
    }

    fn csv(name: &str, text: &str) -> Result<(usize, usize, Vec<f64>), GridFileError> {
        read(name, text.as_bytes())
    }

    /// The bytes of `a` in an .npy file.
    fn npy<A: ndarray_npy::WritableElement>(a: &ndarray::ArrayD<A>) -> Vec<u8> {
        let mut bytes = Vec::new();
        ndarray_npy::WriteNpyExt::write_npy(a, &mut bytes).unwrap();
        bytes
    }

    #[test]
    fn csv_rows_start_at_the_lowest_x2() {
        let text = "# measured field\n\n 1, 2 ,3,4\n5,6,7,8.5\r\n  # a comment\n\
                    9,10,11,12\n1e1,-2,+3,0.25\n\n";
        let (nx, ny, values) = csv("ok.csv", text).unwrap();
        assert_eq!((nx, ny), (4, 4));
        assert_eq!(values[..8], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.5]);
        assert_eq!(values[12..], [10.0, -2.0, 3.0, 0.25]);
        let grid = Grid::new(Vec2::zeros(), Vec2::new(1.0, 1.0), nx, ny, values).unwrap();
        assert_eq!(grid.value(&Vec2::new(3.0, 1.0)), 8.5); // column 3 of the second row
    }

    #[test]
    fn csv_errors_say_where() {
        let rows = "1,2,3,4\n5,6,7,8\n9,10,11,12\n";
        match csv("ragged.csv", &format!("# c\n{rows}1,2,3\n")) {
            Err(GridFileError::Ragged {
                line: 5,
                expected: 4,
                found: 3,
            }) => {}
            other => panic!("{other:?}"),
        }
        match csv("word.csv", "1,2,3,4\n5,six,7,8\n") {
            Err(
                e @ GridFileError::NotANumber {
                    line: 2, column: 2, ..
                },
            ) => {
                assert!(e.to_string().contains("`six`"), "{e}");
            }
            other => panic!("{other:?}"),
        }
        match csv("empty-cell.csv", "1,2,3,4,\n") {
            Err(GridFileError::NotANumber {
                line: 1, column: 5, ..
            }) => {}
            other => panic!("{other:?}"),
        }
        for (name, bad) in [
            ("nan.csv", "NaN"),
            ("inf.csv", "-inf"),
            ("big.csv", "1e400"),
        ] {
            match csv(name, &format!("{rows}1,2,{bad},4\n")) {
                Err(GridFileError::NonFiniteCell {
                    line: 4, column: 3, ..
                }) => {}
                other => panic!("{bad}: {other:?}"),
            }
        }
        match csv("small.csv", rows) {
            Err(GridFileError::TooSmall {
                rows: 3,
                columns: 4,
            }) => {}
            other => panic!("{other:?}"),
        }
        match csv("thin.csv", "1,2,3\n1,2,3\n1,2,3\n1,2,3\n1,2,3\n") {
            Err(GridFileError::TooSmall {
                rows: 5,
                columns: 3,
            }) => {}
            other => panic!("{other:?}"),
        }
        match read("latin1.csv", b"1,2\n3,\xe9\n") {
            Err(GridFileError::NotText { line: 2 }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn csv_with_too_many_nodes_is_refused() {
        let row = vec!["0"; 1 << 11].join(",") + "\n";
        let text = row.repeat((1 << 9) + 1);
        match csv("many.csv", &text) {
            Err(GridFileError::TooManyNodes {
                rows: 513,
                columns: 2048,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn files_that_cannot_be_read() {
        let missing = std::env::temp_dir().join("hsim-grid-no-such-dir/field.csv");
        match Grid::read(&missing) {
            Err(e @ GridFileError::Io { .. }) => {
                assert!(e.to_string().contains("field.csv"), "{e}");
            }
            other => panic!("{other:?}"),
        }
        match read("field.txt", b"1,2,3,4\n") {
            Err(GridFileError::Format { .. }) => {}
            other => panic!("{other:?}"),
        }
        // Refused by its size alone (a sparse file: nothing is written or read).
        let path = temp_path("huge.csv");
        let file = std::fs::File::create(&path).unwrap();
        file.set_len(MAX_FILE_BYTES + 1).unwrap();
        match Grid::read(&path) {
            Err(GridFileError::FileTooLarge { bytes, .. }) => assert_eq!(bytes, MAX_FILE_BYTES + 1),
            other => panic!("{other:?}"),
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn npy_round_trips_in_either_order_and_precision() {
        use ndarray::{Array2, ShapeBuilder};
        let (nx, ny) = (5, 4);
        let values: Vec<f64> = (0..nx * ny).map(scrambled).collect();
        let c = Array2::from_shape_vec((ny, nx), values.clone()).unwrap();
        // Fortran order: the same logical array, stored column by column.
        let mut f = Array2::zeros((ny, nx).f());
        f.assign(&c);
        assert!(!f.is_standard_layout());
        for (name, array) in [("c.npy", &c), ("f.npy", &f)] {
            let path = temp_path(name);
            ndarray_npy::write_npy(&path, array).unwrap();
            assert_eq!(
                Grid::read(&path).unwrap(),
                (nx, ny, values.clone()),
                "{name}"
            );
            std::fs::remove_file(&path).unwrap();
        }
        let path = temp_path("f32.npy");
        ndarray_npy::write_npy(&path, &c.mapv(|v| v as f32)).unwrap();
        let expected: Vec<f64> = values.iter().map(|&v| v as f32 as f64).collect();
        assert_eq!(Grid::read(&path).unwrap(), (nx, ny, expected));
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn npy_errors_say_what_is_wrong() {
        use ndarray::{ArrayD, IxDyn};
        let zeros = |shape: &[usize]| ArrayD::<f64>::zeros(IxDyn(shape));
        match read("flat.npy", &npy(&zeros(&[16]))) {
            Err(GridFileError::NpyShape { shape }) => assert_eq!(shape, [16]),
            other => panic!("{other:?}"),
        }
        match read("ints.npy", &npy(&ArrayD::<i32>::zeros(IxDyn(&[4, 4])))) {
            Err(e @ GridFileError::NpyDtype { .. }) => assert!(e.to_string().contains("i4"), "{e}"),
            other => panic!("{other:?}"),
        }
        match read("small.npy", &npy(&zeros(&[4, 3]))) {
            Err(GridFileError::TooSmall {
                rows: 4,
                columns: 3,
            }) => {}
            other => panic!("{other:?}"),
        }
        let mut inf = zeros(&[4, 5]);
        inf[[2, 3]] = f64::INFINITY;
        match read("inf.npy", &npy(&inf)) {
            Err(GridFileError::NonFiniteEntry {
                row: 2, column: 3, ..
            }) => {}
            other => panic!("{other:?}"),
        }
        match read("junk.npy", b"not an npy file at all") {
            Err(GridFileError::Npy { .. }) => {}
            other => panic!("{other:?}"),
        }
        // Data shorter than the header says.
        let full = npy(&zeros(&[4, 4]));
        match read("short.npy", &full[..full.len() - 8]) {
            Err(e @ GridFileError::Npy { .. }) => assert!(e.to_string().contains("EOF"), "{e}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn npy_header_claiming_a_huge_array_is_refused_before_allocating() {
        // The header is padded with spaces: the longer shape takes some of them.
        let full = npy(&ndarray::ArrayD::<f64>::zeros(vec![4, 4]));
        let forge = |shape: &[u8; 13]| {
            let old = b"(4, 4)}      ";
            let at = full.windows(old.len()).position(|w| w == old).unwrap();
            let mut forged = full.clone();
            forged[at..at + old.len()].copy_from_slice(shape);
            forged
        };
        match read("huge.npy", &forge(b"(9999999, 9)}")) {
            Err(GridFileError::TooManyNodes {
                rows: 9999999,
                columns: 9,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        match read("missing.npy", &forge(b"(1024, 1024)}")) {
            Err(GridFileError::Npy { .. }) => {}
            other => panic!("{other:?}"),
        }
    }
}
