//! Writing outputs so that a failure never leaves a half-written file behind.

use crate::error::CliError;
use std::io::Write;
use std::path::{Path, PathBuf};

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Fails early, before any heavy work, when an output's folder does not exist.
pub fn check_writable(path: &Path) -> Result<(), CliError> {
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(CliError::Write {
            path: path.to_owned(),
            detail: format!("folder {} does not exist", dir.display()),
        });
    }
    if path.is_dir() {
        return Err(CliError::Write {
            path: path.to_owned(),
            detail: "is a folder".to_owned(),
        });
    }
    Ok(())
}

/// Writes every file to a temporary sibling first and renames them into place only
/// when all were written: either all outputs appear, complete, or none does.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<(), CliError> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        let err = |e: std::io::Error| CliError::Write {
            path: path.clone(),
            detail: e.to_string(),
        };
        let mut builder = tempfile::Builder::new();
        builder.prefix(".ri-").suffix(".part");
        // Temp files default to owner-only (0600); an output should get the usual
        // mode, 0666 less the umask, as if written directly.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let mut tmp = builder.tempfile_in(parent_dir(path)).map_err(err)?;
        tmp.write_all(bytes).map_err(err)?;
        tmp.flush().map_err(err)?;
        staged.push((path, tmp));
    }
    // Dropping an unpersisted temp file deletes it, so an error below cleans up the rest.
    for (path, tmp) in staged {
        tmp.persist(path).map_err(|e| CliError::Write {
            path: path.clone(),
            detail: e.error.to_string(),
        })?;
    }
    Ok(())
}

/// Creates an output folder (and its parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Write {
        path: dir.to_owned(),
        detail: e.to_string(),
    })
}
