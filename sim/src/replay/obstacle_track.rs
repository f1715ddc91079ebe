//! Where the replay draws each obstacle: a dynamic one at its logged pose (the `obs_<name>_*`
//! columns of [`crate::log::obstacle_columns`]), everything else at its start pose. A log
//! without those columns (older runs, or a fixed obstacle) keeps the start pose.

use crate::log::obstacle_columns::{dynamic_obstacle_names, pose_columns};
use crate::log::{Recording, base_name};
use crate::world::Obstacle;

/// Column indices of each obstacle's logged pose (x, y, z, qw, qx, qy, qz), if it has one.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleTrack {
    columns: Vec<Option<[usize; 7]>>,
}

impl ObstacleTrack {
    /// Finds the pose columns of `obstacles` (the scene's, in its order) in `log`.
    pub fn new(obstacles: &[Obstacle], log: &Recording) -> Self {
        Self::of_columns(obstacles, log.columns())
    }

    /// Finds the pose columns of `obstacles` (the scene's, in its order) among `columns` (a
    /// log's column names, e.g. as a [`crate::runner::RowSink`] receives them).
    pub fn of_columns(obstacles: &[Obstacle], columns: &[String]) -> Self {
        let index = |name: &str| columns.iter().position(|c| c == name || base_name(c) == name);
        let mut names = dynamic_obstacle_names(obstacles).into_iter();
        let columns = obstacles
            .iter()
            .map(|o| {
                if !o.dynamic {
                    return None;
                }
                let cols = pose_columns(&names.next()?);
                let mut idx = [0; 7];
                for (i, c) in idx.iter_mut().zip(&cols) {
                    *i = index(c)?;
                }
                Some(idx)
            })
            .collect();
        Self { columns }
    }

    /// Whether obstacle `i` moves with the log.
    pub fn is_logged(&self, i: usize) -> bool {
        self.columns.get(i).is_some_and(Option::is_some)
    }

    /// Position (m) and attitude quaternion (w, x, y, z) of obstacle `i` in the log row `row`:
    /// the logged pose, or `start` when it has none (or the row holds NaN there).
    pub fn pose(&self, i: usize, row: &[f64], start: ([f64; 3], [f64; 4])) -> ([f64; 3], [f64; 4]) {
        let Some(Some(c)) = self.columns.get(i) else {
            return start;
        };
        let p = [row[c[0]], row[c[1]], row[c[2]]];
        let q = [row[c[3]], row[c[4]], row[c[5]], row[c[6]]];
        if p.iter().chain(&q).all(|v| v.is_finite()) {
            (p, q)
        } else {
            start
        }
    }
}
