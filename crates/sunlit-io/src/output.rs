//! Outputs as transactions: checked before the work starts, invisible until complete, and nothing deleted that
//! this process did not create.
//!
//! - [`OutputDir`]: a fresh output folder. Its target must not exist (or be an empty folder) and must not lie
//!   inside an input (or hold one); everything is written into a staging folder beside it (`.NAME.partial-PID`)
//!   that [`OutputDir::commit`] renames into place. Dropped without a commit (an error, Ctrl-C handled as a stop),
//!   the staging folder — created here, so ours to delete — is removed; an older folder at the target is never
//!   touched.
//! - [`OutputFiles`]: a set of single files (`sunlit register`'s images and cloud): every target is opened as a
//!   temporary file beside it when it is added — so a missing folder or a read-only one fails before any work —
//!   and all are renamed into place together by [`OutputFiles::commit`].
//! - [`LineWriter`]: JSON-lines / CSV output of whole lines only, flushed at each line's end, so a run stopped
//!   between frames leaves no half line.
//! - [`check_outside`]: an output path that is, or lies inside, an input (or holds one) is an error.

use crate::{IoError, Result};
use std::io::Write;
use std::path::{Component, Path, PathBuf};

fn invalid(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Invalid {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// `p` made absolute and free of `.`/`..` and symlinks as far as it exists (the rest is appended as written).
fn resolved(p: &Path) -> Result<PathBuf> {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()
            .map_err(|e| IoError::fs(p, e))?
            .join(p)
    };
    // the longest existing prefix, canonicalised; then the rest, with `..` applied
    let mut rest = Vec::new();
    let mut head = abs.as_path();
    loop {
        if let Ok(c) = head.canonicalize() {
            let mut out = c;
            for comp in rest.iter().rev() {
                match comp {
                    Component::ParentDir => {
                        out.pop();
                    }
                    Component::Normal(n) => out.push(n),
                    _ => {}
                }
            }
            return Ok(out);
        }
        match (head.parent(), head.components().next_back()) {
            (Some(parent), Some(last)) => {
                rest.push(last);
                head = parent;
            }
            _ => return Ok(abs),
        }
    }
}

/// Fails if `out` is, or lies inside, one of `inputs`, or holds one of them: writing there would mix outputs
/// into the input (or, replaced as a whole, delete it).
pub fn check_outside(out: &Path, inputs: &[&Path]) -> Result<()> {
    let o = resolved(out)?;
    for input in inputs {
        let i = resolved(input)?;
        if o.starts_with(&i) {
            return Err(invalid(
                out,
                format!(
                    "lies inside the input {}; choose an output elsewhere",
                    input.display()
                ),
            ));
        }
        if i.starts_with(&o) {
            return Err(invalid(
                out,
                format!(
                    "holds the input {}; choose an output elsewhere",
                    input.display()
                ),
            ));
        }
    }
    Ok(())
}

fn staging_name(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

/// What an output folder written by a command holds: its files, and its folders with the one extension their
/// files have. A folder at the target holding nothing else is an earlier output of the same command, which
/// [`OutputDir::create_replacing`] may replace; anything else there is the user's and is never deleted.
#[derive(Debug, Clone, Copy)]
pub struct OutputLayout<'a> {
    /// File names directly in the folder.
    pub files: &'a [&'a str],
    /// Sub-folders and the extension (without the dot) of every file in them.
    pub folders: &'a [(&'a str, &'a str)],
}

impl OutputLayout<'_> {
    /// The first entry of `dir` this layout does not hold (`None`: `dir` holds only what the layout names).
    fn foreign_entry(&self, dir: &Path) -> Result<Option<PathBuf>> {
        for e in std::fs::read_dir(dir).map_err(|e| IoError::fs(dir, e))? {
            let e = e.map_err(|e| IoError::fs(dir, e))?;
            let (name, path) = (e.file_name(), e.path());
            let kind = e.file_type().map_err(|e| IoError::fs(&path, e))?;
            let name = name.to_string_lossy();
            if kind.is_file() && self.files.contains(&name.as_ref()) {
                continue;
            }
            let Some((_, ext)) = self.folders.iter().find(|(f, _)| *f == name) else {
                return Ok(Some(path));
            };
            if !kind.is_dir() {
                return Ok(Some(path));
            }
            for f in std::fs::read_dir(&path).map_err(|e| IoError::fs(&path, e))? {
                let f = f.map_err(|e| IoError::fs(&path, e))?;
                let fp = f.path();
                let is_file = f.file_type().map_err(|e| IoError::fs(&fp, e))?.is_file();
                if !is_file || fp.extension().and_then(|x| x.to_str()) != Some(ext) {
                    return Ok(Some(fp));
                }
            }
        }
        Ok(None)
    }
}

/// A fresh output folder written as one transaction (see the module docs).
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    /// The target holds an earlier output of the same layout, replaced at the commit.
    replaces: bool,
    committed: bool,
}

impl OutputDir {
    /// Checks `target` (absent or an empty folder, not inside or holding any of `inputs`, its parent a folder)
    /// and creates the staging folder beside it.
    pub fn create(target: &Path, inputs: &[&Path]) -> Result<Self> {
        Self::open(target, inputs, None)
    }

    /// [`OutputDir::create`], except that a target holding only what `layout` names (an earlier run of the same
    /// command) is accepted and replaced as a whole at the commit. A target holding anything else is refused,
    /// naming the first such entry.
    pub fn create_replacing(
        target: &Path,
        inputs: &[&Path],
        layout: &OutputLayout<'_>,
    ) -> Result<Self> {
        Self::open(target, inputs, Some(layout))
    }

    fn open(target: &Path, inputs: &[&Path], layout: Option<&OutputLayout<'_>>) -> Result<Self> {
        check_outside(target, inputs)?;
        let mut replaces = false;
        match std::fs::symlink_metadata(target) {
            Ok(m) if m.is_dir() => {
                let mut entries = std::fs::read_dir(target).map_err(|e| IoError::fs(target, e))?;
                if entries.next().is_some() {
                    let Some(layout) = layout else {
                        return Err(invalid(
                            target,
                            "exists and is not empty (an older run?): choose a new output folder or remove it",
                        ));
                    };
                    if let Some(foreign) = layout.foreign_entry(target)? {
                        return Err(invalid(
                            target,
                            format!(
                                "exists and holds {}, which this command did not write: choose a new output folder",
                                foreign.display()
                            ),
                        ));
                    }
                    replaces = true;
                }
            }
            Ok(_) => return Err(invalid(target, "exists and is not a folder")),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(IoError::fs(target, e)),
        }
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !parent.is_dir() {
            return Err(invalid(
                target,
                format!("its folder {} does not exist", parent.display()),
            ));
        }
        let staging = staging_name(target, "partial");
        // a staging folder left by a process that died would hold this PID's name only by chance: ours now
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| IoError::fs(&staging, e))?;
        }
        std::fs::create_dir(&staging).map_err(|e| IoError::fs(&staging, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            replaces,
            committed: false,
        })
    }

    /// The folder to write into (the staging folder until [`OutputDir::commit`]).
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Creates the sub-folder `name` of the staging folder; returns its path.
    pub fn create_folder(&self, name: &str) -> Result<PathBuf> {
        let p = self.staging.join(name);
        std::fs::create_dir(&p).map_err(|e| IoError::fs(&p, e))?;
        Ok(p)
    }

    /// Where the folder will be once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the finished folder into place (an empty folder at the target is replaced; anything else there,
    /// appeared meanwhile, is an error and the staging folder is kept for the user).
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.replaces && self.target.is_dir() {
            // the earlier output moves aside first, so the target is never missing a whole output
            let old = staging_name(&self.target, "old");
            std::fs::rename(&self.target, &old).map_err(|e| IoError::fs(&self.target, e))?;
            std::fs::rename(&self.staging, &self.target)
                .map_err(|e| IoError::fs(&self.target, e))?;
            self.committed = true;
            std::fs::remove_dir_all(&old).map_err(|e| IoError::fs(&old, e))?;
            return Ok(self.target.clone());
        }
        if self.target.is_dir() {
            // only an empty folder: remove_dir refuses anything else
            std::fs::remove_dir(&self.target).map_err(|e| IoError::fs(&self.target, e))?;
        }
        std::fs::rename(&self.staging, &self.target).map_err(|e| IoError::fs(&self.target, e))?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Single output files written as one transaction (see the module docs).
#[derive(Debug, Default)]
pub struct OutputFiles {
    files: Vec<(PathBuf, PathBuf, Option<std::fs::File>)>,
    committed: bool,
}

/// One file of an [`OutputFiles`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputId(usize);

impl OutputFiles {
    /// A transaction with no files yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Claims `path`: checks it is not an input, not a folder, not claimed twice, and opens its temporary file
    /// beside it now, so a missing or read-only folder fails before any work.
    pub fn add(&mut self, path: &Path, inputs: &[&Path]) -> Result<OutputId> {
        check_outside(path, inputs)?;
        if path.is_dir() {
            return Err(invalid(path, "is a folder; an output file was expected"));
        }
        if self.files.iter().any(|(p, _, _)| p == path) {
            return Err(invalid(path, "named twice as an output"));
        }
        let tmp = staging_name(path, "tmp");
        let file = std::fs::File::create(&tmp).map_err(|e| IoError::fs(path, e))?;
        self.files.push((path.to_path_buf(), tmp, Some(file)));
        Ok(OutputId(self.files.len() - 1))
    }

    /// Writes the whole content of one claimed file (into its temporary file).
    pub fn write(&mut self, id: OutputId, bytes: &[u8]) -> Result<()> {
        let (path, _, file) = &mut self.files[id.0];
        let Some(mut f) = file.take() else {
            return Err(invalid(path, "written twice"));
        };
        f.write_all(bytes)
            .and_then(|_| f.sync_all())
            .map_err(|e| IoError::fs(path.as_path(), e))
    }

    /// The final path of a claimed file.
    pub fn path(&self, id: OutputId) -> &Path {
        &self.files[id.0].0
    }

    /// Renames every written file into place; a claimed file never written is an error (nothing is renamed).
    pub fn commit(mut self) -> Result<()> {
        if let Some((p, _, _)) = self.files.iter().find(|(_, _, f)| f.is_some()) {
            return Err(invalid(p, "claimed as an output but never written"));
        }
        for (path, tmp, _) in &self.files {
            std::fs::rename(tmp, path).map_err(|e| IoError::fs(path.as_path(), e))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for OutputFiles {
    fn drop(&mut self) {
        if !self.committed {
            for (_, tmp, _) in &self.files {
                let _ = std::fs::remove_file(tmp);
            }
        }
    }
}

/// A text file written line by line, each line whole: the line and its newline go out in one write and are
/// flushed, so a run stopped between lines (Ctrl-C handled as a stop) leaves only whole lines.
#[derive(Debug)]
pub struct LineWriter {
    path: PathBuf,
    file: std::fs::File,
    buf: Vec<u8>,
}

impl LineWriter {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let file = std::fs::File::create(path).map_err(|e| IoError::fs(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            buf: Vec::new(),
        })
    }

    /// Appends one line (`line` must not hold a newline).
    pub fn line(&mut self, line: &str) -> Result<()> {
        if line.contains('\n') {
            return Err(invalid(&self.path, "a line to write holds a newline"));
        }
        self.buf.clear();
        self.buf.extend_from_slice(line.as_bytes());
        self.buf.push(b'\n');
        self.file
            .write_all(&self.buf)
            .map_err(|e| IoError::fs(&self.path, e))
    }

    /// Makes the lines durable (call at the end of a run, interrupted or not).
    pub fn finish(self) -> Result<()> {
        self.file.sync_all().map_err(|e| IoError::fs(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_testdata::TempDir;

    #[test]
    fn an_earlier_output_is_replaced_and_a_foreign_file_is_never_deleted() {
        let dir = TempDir::new("out-replace");
        let target = dir.path().join("run");
        let layout = OutputLayout {
            files: &["a.txt"],
            folders: &[("frames", "png")],
        };
        std::fs::create_dir_all(target.join("frames")).unwrap();
        std::fs::write(target.join("a.txt"), "old").unwrap();
        std::fs::write(target.join("frames/000007.png"), "old").unwrap();
        let o = OutputDir::create_replacing(&target, &[], &layout).unwrap();
        std::fs::write(o.path().join("a.txt"), "new").unwrap();
        o.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(target.join("a.txt")).unwrap(),
            "new"
        );
        // the old run's frame is gone with it, not left beside the new ones
        assert!(!target.join("frames").exists());
        // a user file makes the folder someone else's
        std::fs::write(target.join("notes.md"), "mine").unwrap();
        let e = OutputDir::create_replacing(&target, &[], &layout)
            .unwrap_err()
            .to_string();
        assert!(e.contains("notes.md"), "{e}");
        std::fs::remove_file(target.join("notes.md")).unwrap();
        std::fs::create_dir_all(target.join("frames")).unwrap();
        std::fs::write(target.join("frames/keep.jpg"), "mine").unwrap();
        let e = OutputDir::create_replacing(&target, &[], &layout)
            .unwrap_err()
            .to_string();
        assert!(e.contains("keep.jpg"), "{e}");
        assert!(target.join("frames/keep.jpg").exists() && target.join("a.txt").exists());
        // without a layout, any non-empty folder is refused
        assert!(OutputDir::create(&target, &[]).is_err());
    }

    #[test]
    fn an_output_inside_an_input_or_holding_one_is_refused() {
        let dir = TempDir::new("out-inside");
        let rec = dir.path().join("rec");
        std::fs::create_dir_all(rec.join("depth")).unwrap();
        for out in [
            rec.join("out"),
            rec.join("depth/../x"),
            rec.clone(),
            dir.path().to_path_buf(),
        ] {
            assert!(check_outside(&out, &[&rec]).is_err(), "{}", out.display());
        }
        assert!(check_outside(&dir.path().join("out"), &[&rec]).is_ok());
        assert!(check_outside(&dir.path().join("rec2"), &[&rec]).is_ok());
        let e = OutputDir::create(&rec.join("run"), &[&rec])
            .unwrap_err()
            .to_string();
        assert!(e.contains("inside the input"), "{e}");
    }

    #[test]
    fn an_output_folder_appears_whole_or_not_at_all() {
        let dir = TempDir::new("out-dir");
        let t = dir.path().join("run");
        let o = OutputDir::create(&t, &[]).unwrap();
        std::fs::write(o.path().join("a.txt"), b"1").unwrap();
        assert!(!t.exists());
        drop(o);
        assert!(!t.exists());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "staging left behind"
        );
        let o = OutputDir::create(&t, &[]).unwrap();
        std::fs::write(o.path().join("a.txt"), b"1").unwrap();
        assert_eq!(o.commit().unwrap(), t);
        assert_eq!(std::fs::read(t.join("a.txt")).unwrap(), b"1");
        // an older, non-empty folder is refused and left as it was
        let e = OutputDir::create(&t, &[]).unwrap_err().to_string();
        assert!(e.contains("not empty"), "{e}");
        assert_eq!(std::fs::read(t.join("a.txt")).unwrap(), b"1");
        // an empty one is taken
        let e2 = dir.path().join("empty");
        std::fs::create_dir(&e2).unwrap();
        let o = OutputDir::create(&e2, &[]).unwrap();
        std::fs::write(o.path().join("b"), b"2").unwrap();
        o.commit().unwrap();
        assert!(e2.join("b").exists());
        assert!(OutputDir::create(&dir.path().join("no/such/run"), &[]).is_err());
    }

    #[test]
    fn output_files_fail_before_the_work_and_appear_together() {
        let dir = TempDir::new("out-files");
        let mut o = OutputFiles::new();
        let a = o.add(&dir.path().join("a.png"), &[]).unwrap();
        // a folder that does not exist fails when the file is claimed, before anything is computed
        let e = o
            .add(&dir.path().join("nonexistent/c.ply"), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.ply"), "{e}");
        let _b = o.add(&dir.path().join("b.png"), &[]).unwrap();
        assert!(o.add(&dir.path().join("b.png"), &[]).is_err());
        o.write(a, b"A").unwrap();
        assert!(!dir.path().join("a.png").exists());
        // b never written: nothing appears, temporaries are removed
        assert!(o.commit().is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let mut o = OutputFiles::new();
        let a = o.add(&dir.path().join("a.png"), &[]).unwrap();
        let b = o.add(&dir.path().join("b.png"), &[]).unwrap();
        o.write(a, b"A").unwrap();
        o.write(b, b"B").unwrap();
        o.commit().unwrap();
        assert_eq!(std::fs::read(dir.path().join("b.png")).unwrap(), b"B");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn lines_are_whole() {
        let dir = TempDir::new("out-lines");
        let p = dir.path().join("d.jsonl");
        let mut w = LineWriter::create(&p).unwrap();
        w.line("{\"frame\":1}").unwrap();
        assert!(w.line("a\nb").is_err());
        w.line("{\"frame\":2}").unwrap();
        // readable between lines, before finish: whole lines only
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "{\"frame\":1}\n{\"frame\":2}\n"
        );
        w.finish().unwrap();
    }
}
