//! Identification of the rig's open values from the data the thesis prints, kept apart from
//! the results those values are then used to predict (`docs/lab-rig.md`, "Calibrate on,
//! predict the rest").

mod speed_table;

pub use speed_table::{fit_speed_table, SpeedPoint, SpeedTableFit, TABLE_4_4};
