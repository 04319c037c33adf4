//! Depth filter, 3D people, colour+IR fusion, tracking and the follow target.
