//! One layer of a `grid_map_msgs/GridMap` in grid_map's storage order, decoded into a
//! height grid the crop sampler reads, and encoded back (the simulator's map publisher).
//!
//! grid_map's conventions (grid_map_core, `GridMapRosConverter`): the map is a matrix of
//! `rows = length_x / resolution` by `cols = length_y / resolution` cells centred on
//! `info.pose.position`, axis-aligned with the header's frame. Index `(0, 0)` is the cell
//! at the largest x and y; the row index grows towards -x, the column index towards -y, so
//! the centre of cell `(i, j)` is `centre + (length / 2 - (index + 0.5) * resolution)`.
//! The matrix is stored as a circular buffer: the cell with index `(i, j)` is at buffer
//! position `((i + outer_start_index) mod rows, (j + inner_start_index) mod cols)`, and
//! each layer's `Float32MultiArray` holds the buffer column-major (Eigen's default):
//! `layout.dim[0]` is `column_index` (size `cols`), `layout.dim[1]` is `row_index` (size
//! `rows`), and buffer cell `(r, c)` is `data[data_offset + c * rows + r]`.

use crate::error::{Result, RosError};

/// The fields of a GridMap message that one layer needs, free of any ROS library type.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMapLayer {
    /// Cell size (m).
    pub resolution: f64,
    /// Map size along the frame's x (m).
    pub length_x: f64,
    /// Map size along the frame's y (m).
    pub length_y: f64,
    /// Map centre in the header's frame `[x, y]` (m).
    pub centre: [f64; 2],
    /// Orientation of the map pose `[x, y, z, w]` (grid_map maps are axis-aligned: the
    /// identity is the only one accepted).
    pub orientation: [f64; 4],
    /// `(label, size, stride)` of each `layout.dim`.
    pub dims: Vec<(String, u32, u32)>,
    /// `layout.data_offset`.
    pub data_offset: u32,
    /// The layer's values.
    pub data: Vec<f32>,
    /// Buffer row of the cell with index row 0.
    pub outer_start_index: u16,
    /// Buffer column of the cell with index column 0.
    pub inner_start_index: u16,
}

/// A decoded layer: cells in index order with their world positions, NaN kept.
#[derive(Debug, Clone, PartialEq)]
pub struct GridCells {
    /// Cells along x (grid_map's rows).
    pub rows: usize,
    /// Cells along y (grid_map's columns).
    pub cols: usize,
    /// Cell size (m).
    pub resolution: f32,
    /// Map centre `[x, y]` (m).
    pub centre: [f64; 2],
    /// Values by grid_map index, `values[i * cols + j]` for row `i`, column `j`.
    pub values: Vec<f32>,
}

fn bad(reason: impl Into<String>) -> RosError {
    RosError::BadGridMap(reason.into())
}

/// `rows, cols` of a map of `length` metres at `resolution`, as grid_map rounds them.
pub fn cells_of(length: f64, resolution: f64) -> Result<usize> {
    if !(resolution.is_finite() && resolution > 0.0 && length.is_finite() && length > 0.0) {
        return Err(bad(format!(
            "resolution {resolution} m and length {length} m must be finite and > 0"
        )));
    }
    let n = (length / resolution).round();
    if !(2.0..=65_535.0).contains(&n) {
        return Err(bad(format!("{n} cells along a side (2 to 65535 accepted)")));
    }
    Ok(n as usize)
}

impl GridMapLayer {
    /// Checks the layout and unwraps the circular buffer into index order.
    pub fn decode(&self) -> Result<GridCells> {
        let rows = cells_of(self.length_x, self.resolution)?;
        let cols = cells_of(self.length_y, self.resolution)?;
        let [x, y, z, w] = self.orientation;
        if (x.abs() + y.abs() + z.abs()) > 1e-6 || (w.abs() - 1.0).abs() > 1e-6 {
            return Err(bad(format!(
                "map pose orientation {:?}: grid_map maps are axis-aligned (identity)",
                self.orientation
            )));
        }
        self.check_layout(rows, cols)?;
        let (r0, c0) = (
            usize::from(self.outer_start_index),
            usize::from(self.inner_start_index),
        );
        if r0 >= rows || c0 >= cols {
            return Err(bad(format!(
                "start index ({r0}, {c0}) outside the {rows} x {cols} buffer"
            )));
        }
        let off = self.data_offset as usize;
        let mut values = vec![f32::NAN; rows * cols];
        for i in 0..rows {
            let r = (i + r0) % rows;
            for j in 0..cols {
                let c = (j + c0) % cols;
                values[i * cols + j] = self.data[off + c * rows + r];
            }
        }
        if !self.centre.iter().all(|v| v.is_finite()) {
            return Err(bad(format!("map centre {:?} is not finite", self.centre)));
        }
        Ok(GridCells {
            rows,
            cols,
            resolution: self.resolution as f32,
            centre: self.centre,
            values,
        })
    }

    fn check_layout(&self, rows: usize, cols: usize) -> Result<()> {
        let [(l0, s0, _), (l1, s1, _)] = self.dims.as_slice() else {
            return Err(bad(format!(
                "{} layout dimensions, grid_map writes 2 (column_index, row_index)",
                self.dims.len()
            )));
        };
        if l0 != "column_index" || l1 != "row_index" {
            return Err(bad(format!(
                "layout labels `{l0}`, `{l1}`: grid_map's column-major storage is \
                 `column_index`, `row_index`"
            )));
        }
        if (*s0 as usize, *s1 as usize) != (cols, rows) {
            return Err(bad(format!(
                "layout {s0} columns x {s1} rows, the lengths and resolution give {cols} x {rows}"
            )));
        }
        let need = self.data_offset as usize + rows * cols;
        if self.data.len() != need {
            return Err(bad(format!(
                "{} values in the layer, the layout needs {need}",
                self.data.len()
            )));
        }
        Ok(())
    }

    /// The message layer of `cells` with the buffer started at `(start_row, start_col)`:
    /// the inverse of [`decode`](Self::decode).
    pub fn encode(cells: &GridCells, start: [u16; 2]) -> Result<Self> {
        let (rows, cols) = (cells.rows, cells.cols);
        let (r0, c0) = (usize::from(start[0]), usize::from(start[1]));
        if r0 >= rows || c0 >= cols || cells.values.len() != rows * cols {
            return Err(bad(format!(
                "start ({r0}, {c0}) or {} values do not fit {rows} x {cols}",
                cells.values.len()
            )));
        }
        let mut data = vec![f32::NAN; rows * cols];
        for i in 0..rows {
            for j in 0..cols {
                let (r, c) = ((i + r0) % rows, (j + c0) % cols);
                data[c * rows + r] = cells.values[i * cols + j];
            }
        }
        let res = f64::from(cells.resolution);
        Ok(Self {
            resolution: res,
            length_x: rows as f64 * res,
            length_y: cols as f64 * res,
            centre: cells.centre,
            orientation: [0.0, 0.0, 0.0, 1.0],
            dims: vec![
                ("column_index".into(), cols as u32, (rows * cols) as u32),
                ("row_index".into(), rows as u32, rows as u32),
            ],
            data_offset: 0,
            data,
            outer_start_index: start[0],
            inner_start_index: start[1],
        })
    }
}

impl GridCells {
    /// World position `[x, y]` of the centre of cell (row `i`, column `j`).
    pub fn position(&self, i: usize, j: usize) -> [f64; 2] {
        let res = f64::from(self.resolution);
        [
            self.centre[0] + 0.5 * self.rows as f64 * res - (i as f64 + 0.5) * res,
            self.centre[1] + 0.5 * self.cols as f64 * res - (j as f64 + 0.5) * res,
        ]
    }
}
