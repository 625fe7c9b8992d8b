//! Replays the committed fuzz seeds and a seeded pseudo-random stream through the contact
//! invariant checks (to be written with the polyhedra).
