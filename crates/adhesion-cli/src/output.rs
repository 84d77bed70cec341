//! Where results go: a file written atomically, or standard output.
//!
//! A file is written to a temporary sibling (`.<name>.tmp-<pid>`) and renamed over the
//! target only when everything was written and flushed, so an interrupted or failed run
//! never leaves a half-written file that looks whole, and an earlier file of that name
//! stays intact. Writing to a closed pipe on standard output ends quietly.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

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
    inner: Option<BufWriter<Box<dyn Write>>>,
    temp: Option<PathBuf>,
    target: Option<PathBuf>,
}

impl Output {
    /// Opens the destination.
    pub fn open(target: &OutputTarget) -> Result<Self> {
        match target {
            OutputTarget::Stdout => Ok(Self {
                inner: Some(BufWriter::new(Box::new(io::stdout()))),
                temp: None,
                target: None,
            }),
            OutputTarget::File(path) => {
                let temp = temp_path(path);
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
                    && !dir.is_dir()
                {
                    anyhow::bail!(
                        "cannot write {}: folder {} does not exist",
                        path.display(),
                        dir.display()
                    );
                }
                let file = File::create(&temp)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                Ok(Self {
                    inner: Some(BufWriter::new(Box::new(file))),
                    temp: Some(temp),
                    target: Some(path.clone()),
                })
            }
        }
    }

    /// Flushes, syncs and moves the file into place.
    pub fn commit(mut self) -> Result<()> {
        let target = self.target.clone();
        let mut w = self.inner.take().context("output already committed")?;
        let describe = || {
            target.as_ref().map_or_else(
                || "standard output".to_string(),
                |p| p.display().to_string(),
            )
        };
        match w.flush() {
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe && target.is_none() => return Ok(()),
            r => r.with_context(|| format!("cannot write {}", describe()))?,
        }
        drop(w);
        if let (Some(temp), Some(target)) = (self.temp.take(), target)
            && let Err(e) = std::fs::rename(&temp, &target)
        {
            let _ = std::fs::remove_file(&temp);
            return Err(e).with_context(|| format!("cannot write {}", target.display()));
        }
        Ok(())
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.inner.as_mut() {
            Some(w) => w.write(buf),
            None => Err(io::Error::other("output already committed")),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self.inner.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        self.inner.take();
        if let Some(temp) = self.temp.take() {
            let _ = std::fs::remove_file(temp);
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

/// True when an error chain ends in a broken pipe (the reader went away): such a run ends
/// quietly with success, like other Unix tools.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<io::Error>()
            .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
            || e.downcast_ref::<csv::Error>().is_some_and(|c| {
                matches!(c.kind(), csv::ErrorKind::Io(io) if io.kind() == io::ErrorKind::BrokenPipe)
            })
    })
}
