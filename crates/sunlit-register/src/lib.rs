//! Depth-to-colour registration, upsampling, denoising and point clouds.
