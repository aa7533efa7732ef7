//! Atomic file writes: write a sibling temporary file, flush it to disk, then rename it over the
//! target and flush the folder, so a killed run leaves either the old file or the new one, never
//! half of one. A temporary left by a kill ends in [`TEMPORARY_SUFFIX`]; a resumed run removes it.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The ending of the temporary sibling a write goes to before it is renamed.
pub const TEMPORARY_SUFFIX: &str = ".tmp";

/// Temporary sibling of `path` used while writing it.
fn temporary(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(TEMPORARY_SUFFIX);
    path.with_file_name(name)
}

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_checked(path, bytes, false)
}

/// Write `bytes` to `path` atomically, and replace `path` only once the temporary file, flushed
/// to disk, reads back byte for byte equal to `bytes`: a failed or short write (a full disk)
/// leaves the old file as it was.
pub fn write_atomic_verified(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_checked(path, bytes, true)
}

fn write_checked(path: &Path, bytes: &[u8], verify: bool) -> std::io::Result<()> {
    let tmp = temporary(path);
    let result = (|| {
        let mut file = File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        if verify && std::fs::read(&tmp)? != bytes {
            return Err(std::io::Error::other("the file written does not read back as written"));
        }
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path)?;
    // The rename is durable once the folder is flushed; where folders cannot be opened (not
    // Unix) the rename stands without it.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
        && let Ok(dir) = File::open(dir)
    {
        dir.sync_all()?;
    }
    Ok(())
}

/// Remove the file at `path` if there is one.
pub fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        result => result,
    }
}

/// Remove the temporaries that killed writes left in `dir`: the files ending in
/// [`TEMPORARY_SUFFIX`] whose names `ours` accepts (a folder that does not exist has none).
pub fn remove_temporaries(dir: &Path, ours: impl Fn(&str) -> bool) -> std::io::Result<()> {
    let entries = match std::fs::read_dir(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        entries => entries?,
    };
    for entry in entries {
        let path = entry?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if path.is_file() && name.ends_with(TEMPORARY_SUFFIX) && ours(&name) {
            std::fs::remove_file(&path)?;
        }
    }
    Ok(())
}
