use crate::error::invalid;
use crate::Result;

/// The calibration target. Sizes count inner corners (chessboard) or circles (grids); `spacing_m` is the square size
/// or the circle spacing, metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BoardSpec {
    /// The printed pattern.
    pub kind: BoardKind,
    /// Points per row (OpenCV's `patternSize.width`).
    pub cols: usize,
    /// Rows of points (OpenCV's `patternSize.height`).
    pub rows: usize,
    /// Square size (chessboard) or circle spacing (grids), metres.
    pub spacing_m: f64,
}

/// Which pattern is printed on the board.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum BoardKind {
    /// A chessboard; its inner corners are the points.
    Chessboard,
    /// Dark circles on a regular grid.
    SymmetricCircles,
    /// OpenCV's asymmetric grid: row `i` is shifted by half a period when `i` is odd.
    AsymmetricCircles,
}

impl BoardSpec {
    /// Validates sizes (at least 2x2 points; chessboards need cols != rows to fix the orientation) and spacing.
    ///
    /// ```
    /// use sunlit_calib::{BoardSpec, BoardKind};
    /// let b = BoardSpec::new(BoardKind::Chessboard, 9, 6, 0.025).unwrap();
    /// assert_eq!(b.object_points().len(), 54);
    /// assert!(BoardSpec::new(BoardKind::Chessboard, 9, 6, f64::NAN).is_err());
    /// ```
    pub fn new(kind: BoardKind, cols: usize, rows: usize, spacing_m: f64) -> Result<Self> {
        if cols < 2 || rows < 2 || cols > 200 || rows > 200 {
            return Err(invalid(
                "board size",
                format!("{cols}x{rows}: need 2..=200 points per side"),
            ));
        }
        if kind == BoardKind::Chessboard && cols == rows {
            return Err(invalid(
                "board size",
                format!("{cols}x{rows}: a square chessboard has no defined orientation; use one with cols != rows"),
            ));
        }
        if !spacing_m.is_finite() || spacing_m <= 0.0 {
            return Err(invalid(
                "square size",
                format!("must be finite and > 0 metres, got {spacing_m}"),
            ));
        }
        Ok(Self {
            kind,
            cols,
            rows,
            spacing_m,
        })
    }

    /// A chessboard of `cols x rows` inner corners.
    pub fn chessboard(cols: usize, rows: usize, square_m: f64) -> Result<Self> {
        Self::new(BoardKind::Chessboard, cols, rows, square_m)
    }

    /// Points on the board (`cols * rows`).
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }
    /// True when the board has no points (never, for a validated spec).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Board-frame points (z = 0) in detection order: row-major, `cols` per row (OpenCV's order).
    pub fn object_points(&self) -> Vec<[f64; 3]> {
        let s = self.spacing_m;
        let mut out = Vec::with_capacity(self.len());
        for r in 0..self.rows {
            for c in 0..self.cols {
                let x = match self.kind {
                    BoardKind::AsymmetricCircles => (2 * c + r % 2) as f64 * s,
                    _ => c as f64 * s,
                };
                out.push([x, r as f64 * s, 0.0]);
            }
        }
        out
    }
}
