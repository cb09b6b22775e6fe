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

/// Checks a command's outputs before any work: each folder exists, no two outputs
/// name the same file, and none is the input (which would be destroyed).
pub fn check_outputs(outputs: &[&PathBuf], input: &Path) -> Result<(), CliError> {
    let input_id = file_identity(input);
    let mut seen: Vec<(PathBuf, Option<(u64, u64)>)> = Vec::new();
    for p in outputs {
        check_writable(p)?;
        let id = file_identity(p);
        if id.is_some() && id == input_id {
            return Err(CliError::Write {
                path: (*p).clone(),
                detail: format!("is the input file {}", input.display()),
            });
        }
        let canon = canonical_target(p);
        if let Some((other, _)) = seen
            .iter()
            .find(|(c, other_id)| *c == canon || (id.is_some() && *other_id == id))
        {
            return Err(CliError::Write {
                path: (*p).clone(),
                detail: format!("is named by two outputs ({})", other.display()),
            });
        }
        seen.push((canon, id));
    }
    Ok(())
}

/// (device, inode) of an existing file, so that two spellings of one file compare equal.
fn file_identity(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        std::fs::canonicalize(path).ok().map(|_| (0, 0))
    }
}

/// The absolute path an output will have (its folder canonicalised; the file may not
/// exist yet).
fn canonical_target(path: &Path) -> PathBuf {
    let dir =
        std::fs::canonicalize(parent_dir(path)).unwrap_or_else(|_| parent_dir(path).to_owned());
    match path.file_name() {
        Some(name) => dir.join(name),
        None => dir,
    }
}

/// Writes every file to a temporary sibling first and moves them into place only when
/// all were written. Should a move fail part-way, the outputs already moved are
/// rolled back (earlier files of the same names restored), so either every output
/// appears, complete, or the folder is as it was.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<(), CliError> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        let err = |e: std::io::Error| CliError::Write {
            path: path.clone(),
            detail: e.to_string(),
        };
        let mut tmp = temp_builder().tempfile_in(parent_dir(path)).map_err(err)?;
        tmp.write_all(bytes).map_err(err)?;
        tmp.flush().map_err(err)?;
        staged.push((path, tmp));
    }
    // Dropping an unpersisted temp file deletes it, so an error below cleans up the rest.
    let mut done: Vec<(&PathBuf, Option<tempfile::TempPath>)> = Vec::new();
    for (path, tmp) in staged {
        // Move an existing file aside first, so that a rollback can put it back.
        let backup = match path.exists() {
            false => None,
            true => match backup_of(path) {
                Ok(b) => Some(b),
                Err(e) => {
                    rollback(done);
                    return Err(e);
                }
            },
        };
        if let Err(e) = tmp.persist(path) {
            if let Some(b) = backup {
                let _ = std::fs::rename(&b, path);
                let _ = b.keep();
            }
            rollback(done);
            return Err(CliError::Write {
                path: path.clone(),
                detail: e.error.to_string(),
            });
        }
        done.push((path, backup));
    }
    // All in place: the backups (temp paths) delete themselves when dropped.
    Ok(())
}

fn temp_builder() -> tempfile::Builder<'static, 'static> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(".ri-").suffix(".part");
    // Temp files default to owner-only (0600); an output should get the usual
    // mode, 0666 less the umask, as if written directly.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder
}

/// Renames an existing output to a temporary name beside it (deleted on drop).
fn backup_of(path: &Path) -> Result<tempfile::TempPath, CliError> {
    let err = |e: std::io::Error| CliError::Write {
        path: path.to_owned(),
        detail: e.to_string(),
    };
    let placeholder = temp_builder().tempfile_in(parent_dir(path)).map_err(err)?;
    let backup = placeholder.into_temp_path();
    std::fs::rename(path, &backup).map_err(err)?;
    Ok(backup)
}

/// Undoes moved outputs: the new file goes, the earlier one (if any) comes back.
fn rollback(done: Vec<(&PathBuf, Option<tempfile::TempPath>)>) {
    for (path, backup) in done.into_iter().rev() {
        let _ = std::fs::remove_file(path);
        if let Some(b) = backup {
            if std::fs::rename(&b, path).is_ok() {
                let _ = b.keep();
            }
        }
    }
}

/// The process's peak resident set size (`VmHWM` in `/proc/self/status`), on Linux.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Creates an output folder (and its parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Write {
        path: dir.to_owned(),
        detail: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failed_second_output_leaves_the_folder_as_it_was() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("old.csv");
        std::fs::write(&old, b"previous map").unwrap();
        let fresh = dir.path().join("new.png");
        // A non-empty folder where the last output should go: the rename must fail.
        let blocked = dir.path().join("map.json");
        std::fs::create_dir(&blocked).unwrap();
        std::fs::write(blocked.join("keep"), b"x").unwrap();
        let before = names(dir.path());
        let files = vec![
            (old.clone(), b"new map".to_vec()),
            (fresh.clone(), b"png".to_vec()),
            (blocked.clone(), b"{}".to_vec()),
        ];
        assert!(write_all_atomic(&files).is_err());
        assert_eq!(std::fs::read(&old).unwrap(), b"previous map");
        assert!(!fresh.exists());
        assert_eq!(
            names(dir.path()),
            before,
            "temp files or outputs left behind"
        );
    }

    #[test]
    fn all_outputs_appear_and_replace_earlier_ones() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        std::fs::write(&a, b"old").unwrap();
        let b = dir.path().join("b.json");
        write_all_atomic(&[(a.clone(), b"A".to_vec()), (b.clone(), b"B".to_vec())]).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"A");
        assert_eq!(std::fs::read(&b).unwrap(), b"B");
        assert_eq!(names(dir.path()), ["a.csv", "b.json"]);
    }
}
