//! `shearcell`: run the paper's shear-cell scenarios and continuum fits.
fn main() {}
