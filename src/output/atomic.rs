//! Crash-safe file writing: data goes to a temporary file in the destination directory,
//! is flushed and fsynced, and only then renamed onto the final name. A reader therefore
//! sees either the old file or the complete new one, never a half-written file.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Wrap an io error so its message names `path` (e.g. "/out/a.vtu: No space left on device").
pub fn with_path(err: io::Error, path: &Path) -> io::Error {
    io::Error::new(err.kind(), format!("{}: {err}", path.display()))
}

/// A fresh hidden temporary name next to `path`, ending in `suffix` (e.g. `".png"`).
pub fn temp_path_for(path: &Path, suffix: &str) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let tmp = format!(".{name}.{}.{n}.tmp{suffix}", std::process::id());
    path.with_file_name(tmp)
}

/// Fsync the already-written file `tmp`, rename it onto `path` and fsync the directory.
/// On failure the temporary file is removed and the error names `path`.
pub fn commit_temp(tmp: &Path, path: &Path) -> io::Result<()> {
    let res = File::open(tmp)
        .and_then(|f| f.sync_all())
        .and_then(|_| fs::rename(tmp, path));
    if let Err(e) = res {
        let _ = fs::remove_file(tmp);
        return Err(with_path(e, path));
    }
    sync_dir(path);
    Ok(())
}

/// Best-effort fsync of the directory holding `path`, so the rename itself is durable.
fn sync_dir(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Write `bytes` to `path` atomically (temporary file, flush, fsync, rename).
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// A buffered writer whose contents appear under the final name only on [`AtomicFile::commit`].
///
/// Dropping it without committing removes the temporary file, unless it was opened with
/// [`AtomicFile::create_partial`], which keeps the `<name>.partial` file as crash evidence.
/// All io errors name the final path.
#[derive(Debug)]
pub struct AtomicFile {
    inner: Option<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
    keep_on_drop: bool,
}

impl AtomicFile {
    /// Open a hidden, uniquely named temporary file next to `path`.
    pub fn create(path: impl AsRef<Path>) -> io::Result<Self> {
        let path = path.as_ref().to_path_buf();
        let tmp = temp_path_for(&path, "");
        Self::open(path, tmp, false)
    }

    /// Open `<path>.partial` (truncated) as the temporary file; it is kept if the writer is
    /// dropped without [`commit`](Self::commit), so a crashed run leaves its flushed data there.
    pub fn create_partial(path: impl AsRef<Path>) -> io::Result<Self> {
        let path = path.as_ref().to_path_buf();
        let mut tmp = path.clone().into_os_string();
        tmp.push(".partial");
        Self::open(path, tmp.into(), true)
    }

    fn open(path: PathBuf, tmp: PathBuf, keep_on_drop: bool) -> io::Result<Self> {
        let file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)
            .map_err(|e| with_path(e, &path))?;
        Ok(Self {
            inner: Some(BufWriter::new(file)),
            tmp,
            path,
            keep_on_drop,
        })
    }

    /// The final destination.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary file currently being written.
    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    fn writer(&mut self) -> io::Result<&mut BufWriter<File>> {
        self.inner
            .as_mut()
            .ok_or_else(|| io::Error::other("AtomicFile already closed"))
    }

    /// Flush, fsync and rename the temporary file onto the final name.
    pub fn commit(mut self) -> io::Result<()> {
        let res = (|| {
            let w = self
                .inner
                .take()
                .ok_or_else(|| io::Error::other("closed"))?;
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()?;
            drop(file);
            fs::rename(&self.tmp, &self.path)
        })();
        match res {
            Ok(()) => {
                sync_dir(&self.path);
                Ok(())
            }
            Err(e) => {
                let _ = fs::remove_file(&self.tmp);
                Err(with_path(e, &self.path))
            }
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let path = self.path.clone();
        self.writer()?.write(buf).map_err(|e| with_path(e, &path))
    }

    fn flush(&mut self) -> io::Result<()> {
        let path = self.path.clone();
        self.writer()?.flush().map_err(|e| with_path(e, &path))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(mut w) = self.inner.take() {
            let _ = w.flush();
            drop(w);
            if !self.keep_on_drop {
                let _ = fs::remove_file(&self.tmp);
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn tmpdir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cavisph-out-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn atomic_write_commit_and_drop() {
        let d = tmpdir("atomic");
        let p = d.join("a.txt");
        write_atomic(&p, b"hello").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"hello");
        write_atomic(&p, b"bye").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"bye");
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"uncommitted").unwrap();
            assert!(f.temp_path().exists());
        }
        assert_eq!(fs::read(&p).unwrap(), b"bye");
        let left: Vec<_> = fs::read_dir(&d).unwrap().collect();
        assert_eq!(left.len(), 1, "temp file must be removed on drop");
        let mut f = AtomicFile::create_partial(d.join("b.csv")).unwrap();
        f.write_all(b"x").unwrap();
        drop(f);
        assert_eq!(fs::read(d.join("b.csv.partial")).unwrap(), b"x");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn errors_name_the_path() {
        let p = Path::new("/nonexistent-dir-cavisph/x.vtu");
        let e = write_atomic(p, b"x").unwrap_err();
        assert!(
            e.to_string().contains("/nonexistent-dir-cavisph/x.vtu"),
            "{e}"
        );
        // /dev/full reports ENOSPC on write: check the error names the path.
        if let Ok(file) = OpenOptions::new().write(true).open("/dev/full") {
            let mut f = AtomicFile {
                inner: Some(BufWriter::new(file)),
                tmp: PathBuf::from("/nonexistent-tmp"),
                path: PathBuf::from("/out/full.vtu"),
                keep_on_drop: true,
            };
            let e = f
                .write_all(&[0u8; 1 << 16])
                .and_then(|_| f.flush())
                .unwrap_err();
            assert!(e.to_string().contains("/out/full.vtu"), "{e}");
        }
    }
}
