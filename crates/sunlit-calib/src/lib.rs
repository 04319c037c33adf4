//! Calibrating ToF + RGB rigs from board images.
