//! Pinhole + Brown-Conrady camera models, rigid transforms and calibration file formats (parsing only, no IO).
