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

use crate::bail;
use crate::error::{Result, ResultExt as _};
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
                let file = File::create(&temp).with_context(|| {
                    format!("cannot write {describe} (creating {})", temp.display())
                })?;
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
        if let (Some(temp), Some(target)) = (self.temp.take(), target)
            && let Err(e) = std::fs::rename(&temp, &target)
        {
            let _ = std::fs::remove_file(&temp);
            return Err(e).with_context(|| format!("cannot write {describe}"));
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
