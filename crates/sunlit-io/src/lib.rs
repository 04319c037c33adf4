//! Files, image codecs, recordings and devices for Sunlit: the only crate that touches the file system.
