//! The columns of `series.csv`: one row per output interval.
