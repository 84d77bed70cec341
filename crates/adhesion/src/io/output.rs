//! Where results go: a file written atomically, or standard output.
//!
//! A file is written to a temporary sibling (`.<name>.tmp-<pid>`) and renamed over the
//! target only when everything was written and flushed, so an interrupted or failed run
//! never leaves a half-written file that looks whole, and an earlier file of that name
//! stays intact. Writing to a closed pipe on standard output ends quietly.
//!
//! A target that exists and is not a regular file (a device such as `/dev/null` or
//! `/dev/full`, a named pipe) is written directly: renaming over it would replace the
//! device node. A symbolic link is followed, so the file it points to is replaced. Every
//! write error (disk full, permission, a closed pipe) names the destination.
//!
//! A process that is killed by a signal runs no destructors, so every temporary file that
//! is open is also listed in a process-wide registry: a binary's signal handler calls
//! [`remove_temporary_files`] before it exits (`adhesion-cli` does, on SIGINT and
//! SIGTERM). The library installs no handler itself. The registry's lock is held across a
//! commit's rename, so an interrupt either finds the temporary file (and removes it: the
//! earlier file stays) or finds it already renamed (the new file is complete).

use crate::bail;
use crate::error::{Result, ResultExt as _};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The temporary files of the [`Output`]s that are open (not committed, not dropped).
static LIVE_TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The registry, also after a thread panicked while holding it (a list of paths cannot be
/// left inconsistent by a panic between two statements).
fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE_TEMPORARIES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn unregister(registry: &mut Vec<PathBuf>, temp: &Path) {
    if let Some(i) = registry.iter().position(|p| p == temp) {
        registry.swap_remove(i);
    }
}

/// Removes the temporary file of every [`Output`] still open, for a signal handler that is
/// about to end the process (destructors do not run then). Returns how many were removed.
/// The registry stays locked until the process exits, so no output commits afterwards:
/// call it only right before exiting.
pub fn remove_temporary_files() -> usize {
    let registry = live();
    let mut removed = 0;
    for p in registry.iter() {
        if std::fs::remove_file(p).is_ok() {
            removed += 1;
        }
    }
    // Keep the lock: a commit racing with the exit must not rename a file whose temporary
    // has just been removed, nor create a new one.
    std::mem::forget(registry);
    removed
}

/// An output destination: `-` for standard output, anything else is a file path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    /// Standard output.
    Stdout,
    /// A file, written atomically.
    File(PathBuf),
}

impl OutputTarget {
    /// Parses a command-line value.
    pub fn parse(s: &str) -> Self {
        if s == "-" {
            Self::Stdout
        } else {
            Self::File(PathBuf::from(s))
        }
    }
}

/// An open output. Call [`Output::commit`] when done; dropping it without committing
/// removes the temporary file and leaves any earlier file untouched.
pub struct Output {
    inner: Option<BufWriter<Box<dyn Write + Send>>>,
    /// The temporary file, synced before the rename.
    file: Option<File>,
    temp: Option<PathBuf>,
    target: Option<PathBuf>,
    /// The destination for messages.
    describe: String,
}

impl Output {
    /// Opens the destination.
    pub fn open(target: &OutputTarget) -> Result<Self> {
        match target {
            OutputTarget::Stdout => Ok(Self {
                inner: Some(BufWriter::new(Box::new(io::stdout()))),
                file: None,
                temp: None,
                target: None,
                describe: "standard output".to_string(),
            }),
            OutputTarget::File(path) => {
                let describe = path.display().to_string();
                // A device or a pipe: written in place (nothing to make atomic).
                if let Ok(meta) = std::fs::metadata(path)
                    && !meta.is_file()
                {
                    if meta.is_dir() {
                        bail!("cannot write {describe}: it is a folder");
                    }
                    let f = std::fs::OpenOptions::new()
                        .write(true)
                        .open(path)
                        .with_context(|| format!("cannot write {describe}"))?;
                    return Ok(Self {
                        inner: Some(BufWriter::new(Box::new(f))),
                        file: None,
                        temp: None,
                        target: None,
                        describe,
                    });
                }
                // Follow a symbolic link to the file it names.
                let path = match std::fs::symlink_metadata(path) {
                    Ok(m) if m.file_type().is_symlink() => {
                        std::fs::canonicalize(path).unwrap_or_else(|_| path.clone())
                    }
                    _ => path.clone(),
                };
                let temp = temp_path(&path);
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
                    && !dir.is_dir()
                {
                    bail!(
                        "cannot write {describe}: folder {} does not exist",
                        dir.display()
                    );
                }
                let file = {
                    // Registered while the file is created, so that no interrupt falls
                    // between the two.
                    let mut registry = live();
                    let file = File::create(&temp).with_context(|| {
                        format!("cannot write {describe} (creating {})", temp.display())
                    })?;
                    registry.push(temp.clone());
                    file
                };
                let sync = file.try_clone().ok();
                Ok(Self {
                    inner: Some(BufWriter::new(Box::new(file))),
                    file: sync,
                    temp: Some(temp),
                    target: Some(path),
                    describe,
                })
            }
        }
    }

    /// Flushes, syncs and moves the file into place.
    pub fn commit(mut self) -> Result<()> {
        let target = self.target.clone();
        let mut w = self.inner.take().context("output already committed")?;
        let describe = self.describe.clone();
        match w.flush() {
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe && self.temp.is_none() => {
                return Ok(());
            }
            r => r.with_context(|| format!("cannot write {describe}"))?,
        }
        drop(w);
        if let Some(f) = self.file.take() {
            f.sync_all()
                .with_context(|| format!("cannot write {describe} (sync)"))?;
        }
        if let (Some(temp), Some(target)) = (self.temp.take(), target) {
            let mut registry = live();
            let renamed = std::fs::rename(&temp, &target);
            if renamed.is_err() {
                let _ = std::fs::remove_file(&temp);
            }
            unregister(&mut registry, &temp);
            drop(registry);
            renamed.with_context(|| format!("cannot write {describe}"))?;
        }
        Ok(())
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.inner.as_mut() {
            Some(w) => w.write(buf).map_err(|e| self.name_error(e)),
            None => Err(io::Error::other("output already committed")),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self.inner.as_mut() {
            Some(w) => w.flush().map_err(|e| self.name_error(e)),
            None => Ok(()),
        }
    }
}

impl Output {
    /// The same error kind (a broken pipe stays recognisable) with the destination named.
    fn name_error(&self, e: io::Error) -> io::Error {
        io::Error::new(e.kind(), format!("cannot write {}: {e}", self.describe))
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        self.inner.take();
        if let Some(temp) = self.temp.take() {
            let mut registry = live();
            let _ = std::fs::remove_file(&temp);
            unregister(&mut registry, &temp);
        }
    }
}

/// A table written by `simulate`, `estimate` or `classify`: the CSV text those commands
/// produce goes to an [`Output`] as it is, or — when the target is a file whose name ends
/// in `.parquet` (any case) — through a [`super::ParquetSink`] that writes it as Parquet
/// (same columns, same units). Standard output is always CSV. Both are atomic: the
/// Parquet footer is written by [`TableOutput::commit`], before the rename, so a file of
/// the target's name is always whole.
pub struct TableOutput {
    inner: TableInner,
}

enum TableInner {
    Csv(Output),
    #[cfg(feature = "parquet")]
    Parquet(Box<super::ParquetSink<Output>>),
}

impl TableOutput {
    /// Opens the destination; the format follows the file name.
    ///
    /// # Errors
    /// As [`Output::open`]; a `.parquet` target in a build without the `parquet` feature.
    pub fn open(target: &OutputTarget) -> Result<Self> {
        if let OutputTarget::File(path) = target
            && super::is_parquet_path(&path.to_string_lossy())
        {
            #[cfg(feature = "parquet")]
            {
                let out = Output::open(target)?;
                let sink = super::ParquetSink::new(out, path.display().to_string());
                return Ok(Self {
                    inner: TableInner::Parquet(Box::new(sink)),
                });
            }
            #[cfg(not(feature = "parquet"))]
            return Err(super::no_parquet(&path.display().to_string()));
        }
        Ok(Self {
            inner: TableInner::Csv(Output::open(target)?),
        })
    }

    /// True when the table is written as Parquet.
    pub fn is_parquet(&self) -> bool {
        match self.inner {
            TableInner::Csv(_) => false,
            #[cfg(feature = "parquet")]
            TableInner::Parquet(_) => true,
        }
    }

    /// Finishes the file (the Parquet footer) and moves it into place.
    ///
    /// # Errors
    /// A write error naming the destination; for Parquet, text that is not a table.
    pub fn commit(self) -> Result<()> {
        match self.inner {
            TableInner::Csv(o) => o.commit(),
            #[cfg(feature = "parquet")]
            TableInner::Parquet(sink) => sink.finish()?.commit(),
        }
    }
}

impl Write for TableOutput {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.inner {
            TableInner::Csv(o) => o.write(buf),
            #[cfg(feature = "parquet")]
            TableInner::Parquet(s) => s.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match &mut self.inner {
            TableInner::Csv(o) => o.write_all(buf),
            #[cfg(feature = "parquet")]
            TableInner::Parquet(s) => s.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match &mut self.inner {
            TableInner::Csv(o) => o.flush(),
            #[cfg(feature = "parquet")]
            TableInner::Parquet(s) => s.flush(),
        }
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn listed(p: &Path) -> bool {
        live().iter().any(|q| q == p)
    }

    /// An open output's temporary file is in the registry (for the signal handler) until it
    /// is committed or dropped. Other tests of this binary open outputs concurrently, so
    /// only this test's own paths are looked at.
    #[test]
    fn open_outputs_are_registered_until_committed_or_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        let b = dir.path().join("b.csv");
        let mut out_a = Output::open(&OutputTarget::File(a.clone())).unwrap();
        let out_b = Output::open(&OutputTarget::File(b.clone())).unwrap();
        let (ta, tb) = (temp_path(&a), temp_path(&b));
        assert!(listed(&ta) && listed(&tb));
        writeln!(out_a, "x").unwrap();
        out_a.commit().unwrap();
        assert!(!listed(&ta) && listed(&tb));
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "x\n");
        drop(out_b);
        assert!(!listed(&tb) && !tb.exists() && !b.exists());
    }
}
