//! Atomic file writes: a file is written to `<name>.partial` and renamed over its target,
//! a folder is built in `<name>.partial` and swapped in, so an interrupted write never
//! leaves a user's file half written (the old one stays until the new one is complete).

use std::path::{Path, PathBuf};

/// A file or folder that could not be read or written, with the path and the reason.
#[derive(Debug, thiserror::Error)]
#[error("cannot {action} {}: {source}", path.display())]
pub struct FileError {
    /// What was being done ("write", "read", "create", "move aside", ...).
    pub action: &'static str,
    /// The file or folder.
    pub path: PathBuf,
    /// The operating system's reason.
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    /// Wraps an I/O error with what was being done and where.
    pub fn new(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Self {
            action,
            path: path.to_path_buf(),
            source,
        }
    }
}

/// `path` with `.suffix` appended to its whole file name (`a/b.csv` → `a/b.csv.partial`).
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_owned();
    name.push(format!(".{suffix}"));
    path.with_file_name(name)
}

/// Writes `bytes` to `path` atomically (temporary file, then rename). The parent folder
/// must exist.
pub fn write_atomically(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), FileError> {
    use std::io::Write;
    write_atomically_with(path, |file| file.write_all(bytes.as_ref()))
}

/// Writes `path` atomically through a writer (for encoders that stream, such as PNG).
pub fn write_atomically_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), FileError> {
    use std::io::Write;
    let tmp = sibling(path, "partial");
    let result = std::fs::File::create(&tmp).and_then(|file| {
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        std::fs::rename(&tmp, path)
    });
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FileError::new("write", path, e)
    })
}

/// Builds a folder by writing into `<dir>.partial` and renaming it over `dir` (the old one
/// is moved aside to `<dir>.old` first and removed after). `E` is the caller's error type.
pub fn write_dir_atomically<E: From<FileError>>(
    dir: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let partial = sibling(dir, "partial");
    let old = sibling(dir, "old");
    let _ = std::fs::remove_dir_all(&partial);
    std::fs::create_dir_all(&partial).map_err(|e| FileError::new("create", &partial, e))?;
    write(&partial)?;
    let _ = std::fs::remove_dir_all(&old);
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(|e| FileError::new("move aside", dir, e))?;
    }
    std::fs::rename(&partial, dir).map_err(|e| FileError::new("move into place", dir, e))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// `dir` itself, or the copy moved aside by an interrupted [`write_dir_atomically`].
pub fn existing_or_old(dir: &Path) -> PathBuf {
    let old = sibling(dir, "old");
    if !dir.exists() && old.exists() {
        old
    } else {
        dir.to_path_buf()
    }
}

/// Creates a folder and its parents.
pub fn create_dir(dir: &Path) -> Result<(), FileError> {
    std::fs::create_dir_all(dir).map_err(|e| FileError::new("create", dir, e))
}

/// Reads a text file.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    std::fs::read_to_string(path).map_err(|e| FileError::new("read", path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_partial() {
        let dir = std::env::temp_dir().join(format!("endonav-fs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.txt");
        write_atomically(&path, "old").unwrap();
        let err = write_atomically_with(&path, |_| Err(std::io::Error::other("disk full")));
        assert!(err.unwrap_err().to_string().contains("disk full"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert!(!dir.join("a.txt.partial").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
