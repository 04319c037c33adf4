//! Reading input files within the [`Limits`]: regular files only, never more than `max_file_bytes`.
//!
//! Every file Sunlit reads into memory (images, calibrations, models, annotations, `frames.csv`) and every bag it
//! maps goes through [`open_regular`]: a FIFO, a socket, a device (`/dev/zero`) or a symlink to one is refused
//! before anything is read (opening a FIFO would block forever, a device reads without end). The file is opened
//! non-blocking and checked again on the open handle, so swapping the path between the check and the open does
//! not get past it.
//!
//! The limits are process-wide: the CLI sets them once from its flags ([`set_limits`]); everything in this crate
//! reads them through [`limits`], and hands them to the parsers of the algorithm crates.

use crate::{IoError, Result};
use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::sync::RwLock;
use sunlit_core::{Limit, Limits};

static LIMITS: RwLock<Limits> = RwLock::new(Limits::DEFAULT);

/// The limits in force for this process ([`Limits::DEFAULT`] unless [`set_limits`] changed them).
pub fn limits() -> Limits {
    *LIMITS.read().unwrap_or_else(|p| p.into_inner())
}

/// Sets the limits for this process (the CLI does this once, from its `--max-*` flags and `SUNLIT_MAX_*`).
pub fn set_limits(l: Limits) {
    *LIMITS.write().unwrap_or_else(|p| p.into_inner()) = l;
}

pub(crate) fn limit_err(path: &Path, e: sunlit_core::LimitExceeded) -> IoError {
    IoError::Limit {
        path: path.to_path_buf(),
        source: e,
    }
}

fn kind_of(ft: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if ft.is_char_device() || ft.is_block_device() {
            return "a device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// A file-system error (a folder is `IsADirectory`, so callers such as the Python binding can tell it apart from bad
/// content).
fn not_regular(path: &Path, ft: std::fs::FileType) -> IoError {
    let kind = if ft.is_dir() {
        std::io::ErrorKind::IsADirectory
    } else {
        std::io::ErrorKind::InvalidInput
    };
    IoError::fs(
        path,
        std::io::Error::new(
            kind,
            format!("is {}; only regular files are read", kind_of(ft)),
        ),
    )
}

/// Opens `path` for reading if it is (or links to) a regular file, of any size (bags, which are mapped);
/// returns the file and its length.
pub fn open_regular_any_size(path: &Path) -> Result<(File, u64)> {
    let meta = std::fs::metadata(path).map_err(|e| IoError::fs(path, e))?;
    if !meta.is_file() {
        return Err(not_regular(path, meta.file_type()));
    }
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // a FIFO swapped in after the check above must not block the open
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let file = opts.open(path).map_err(|e| IoError::fs(path, e))?;
    let meta = file.metadata().map_err(|e| IoError::fs(path, e))?;
    if !meta.is_file() {
        return Err(not_regular(path, meta.file_type()));
    }
    Ok((file, meta.len()))
}

/// Opens `path` for reading if it is (or links to) a regular file no larger than `limits.max_file_bytes`;
/// returns the file and its length.
pub fn open_regular_with(path: &Path, limits: &Limits) -> Result<(File, u64)> {
    let (file, len) = open_regular_any_size(path)?;
    limits
        .check(Limit::FileBytes, len)
        .map_err(|e| limit_err(path, e))?;
    Ok((file, len))
}

/// [`open_regular_with`] under the process's [`limits`].
pub fn open_regular(path: &Path) -> Result<(File, u64)> {
    open_regular_with(path, &limits())
}

/// The bytes of a regular file of at most `limits.max_file_bytes` (a file growing while it is read is cut
/// there and refused).
pub fn read_file_with(path: &Path, limits: &Limits) -> Result<Vec<u8>> {
    let (file, len) = open_regular_with(path, limits)?;
    let cap = limits.max_file_bytes;
    let mut out = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(cap.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| IoError::fs(path, e))?;
    limits
        .check(Limit::FileBytes, out.len() as u64)
        .map_err(|e| limit_err(path, e))?;
    Ok(out)
}

/// [`read_file_with`] under the process's [`limits`].
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    read_file_with(path, &limits())
}

/// A UTF-8 text file (see [`read_file`]); text that is not UTF-8 is an error naming the line.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_file(path)?;
    String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|b| **b == b'\n')
            .count();
        IoError::Invalid {
            path: path.to_path_buf(),
            reason: format!("line {line}: not UTF-8 text"),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_testdata::TempDir;

    #[test]
    fn regular_files_read_and_size_is_capped() {
        let dir = TempDir::new("files");
        let p = dir.path().join("a.txt");
        std::fs::write(&p, b"0123456789").unwrap();
        assert_eq!(read_file(&p).unwrap(), b"0123456789");
        let small = Limits {
            max_file_bytes: 9,
            ..Limits::DEFAULT
        };
        let e = read_file_with(&p, &small).unwrap_err().to_string();
        assert!(
            e.contains("a.txt")
                && e.contains("10 bytes in the file")
                && e.contains("--max-file-bytes"),
            "{e}"
        );
        let e = read_file(dir.path()).unwrap_err().to_string();
        assert!(e.contains("is a folder"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn fifo_device_and_links_to_them_are_refused_without_reading() {
        let dir = TempDir::new("files-special");
        let fifo = dir.path().join("pipe.png");
        let ok = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success();
        assert!(ok, "mkfifo");
        // would block forever if it were opened for reading
        let e = read_file(&fifo).unwrap_err().to_string();
        assert!(e.contains("pipe.png") && e.contains("FIFO"), "{e}");
        let e = read_file(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("a device"), "{e}");
        let link = dir.path().join("zero.yaml");
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        let e = read_text(&link).unwrap_err().to_string();
        assert!(e.contains("zero.yaml") && e.contains("a device"), "{e}");
        let link2 = dir.path().join("pipe-link.txt");
        std::os::unix::fs::symlink(&fifo, &link2).unwrap();
        assert!(read_file(&link2).unwrap_err().to_string().contains("FIFO"));
    }

    #[test]
    fn text_that_is_not_utf8_names_the_line() {
        let dir = TempDir::new("files-utf8");
        let p = dir.path().join("t.txt");
        std::fs::write(&p, b"a\nb\n\xff\n").unwrap();
        let e = read_text(&p).unwrap_err().to_string();
        assert!(e.contains("t.txt") && e.contains("line 3"), "{e}");
    }
}
