//! The simplified 2D Eulerian continuum model of the paper's Section 3 (to be implemented).
