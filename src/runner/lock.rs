//! One run per folder: an advisory lock (`flock`) on a file in the run folder, naming the process that holds it.
//!
//! A run with an output folder takes the lock before it writes anything there and holds it to
//! its end; a second run or resume into the folder fails at once with an error that names the
//! holder (its pid and host). The kernel releases the lock when the holding process ends, however
//! it ends, so a lock left by a killed run never blocks. The lock is advisory: it binds
//! granular-edmd processes, not other programs. On network file systems it is only as good
//! as the file system's `flock`: NFS clients pass it to the server (NFSv4, or v3 with its lock
//! daemon), but a share mounted with `nolock` or `local_lock=flock` locks per host only, and
//! Lustre needs the `flock` mount option. Where the file system refuses `flock` altogether,
//! the run goes on unprotected and its summary warns of it.

use crate::error::{Error, Result};
use std::cell::RefCell;
use std::fs::File;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file in a run folder. It stays when the run ends, empty.
pub const LOCK_FILE: &str = ".lock";

thread_local! {
    /// Folders whose lock this thread holds, with how many [`FolderLock`]s share it: a run
    /// started in a folder its caller locked (a sweep task) takes the lock again.
    static HELD: RefCell<Vec<(PathBuf, usize)>> = const { RefCell::new(Vec::new()) };
}

/// The lock on a run folder, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    /// The folder, canonical.
    dir: PathBuf,
    /// The open lock file (`None`: the file system cannot lock).
    file: Option<File>,
    /// Why the folder is not protected, when its file system refused the lock.
    warning: Option<String>,
}

impl FolderLock {
    /// Creates `dir` if need be and locks it for this run; an error naming the holder if
    /// another run holds it. In a thread that holds the folder's lock already, shares it.
    pub fn take(dir: &Path) -> Result<FolderLock> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let canonical = dir.canonicalize().map_err(|e| Error::io(dir, e))?;
        let shared = HELD.with_borrow_mut(|held| {
            held.iter_mut()
                .find(|(d, _)| *d == canonical)
                .map(|(_, n)| *n += 1)
                .is_some()
        });
        if shared {
            return Ok(FolderLock {
                dir: canonical,
                file: None,
                warning: None,
            });
        }
        let path = dir.join(LOCK_FILE);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        let warning = match file.try_lock() {
            Ok(()) => {
                let holder = format!("pid {} on host {}", std::process::id(), host());
                file.set_len(0)
                    .and_then(|()| file.write_all(holder.as_bytes()))
                    .and_then(|()| file.flush())
                    .map_err(|e| Error::io(&path, e))?;
                None
            }
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file
                    .rewind()
                    .and_then(|()| file.read_to_string(&mut holder));
                return Err(Error::Locked {
                    dir: dir.to_path_buf(),
                    holder: if holder.trim().is_empty() {
                        "a process that has not yet written its name".into()
                    } else {
                        holder.trim().to_string()
                    },
                });
            }
            Err(std::fs::TryLockError::Error(e)) => Some(format!(
                "the run folder could not be locked ({e}): nothing keeps a second run out of it"
            )),
        };
        HELD.with_borrow_mut(|held| held.push((canonical.clone(), 1)));
        Ok(FolderLock {
            dir: canonical,
            file: warning.is_none().then_some(file),
            warning,
        })
    }

    /// Why the folder is not protected (its file system refused `flock`), for the summary.
    pub fn warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let last = HELD.with_borrow_mut(|held| {
            let Some(k) = held.iter().position(|(d, _)| *d == self.dir) else {
                return false;
            };
            held[k].1 -= 1;
            let last = held[k].1 == 0;
            if last {
                held.swap_remove(k);
            }
            last
        });
        if last && let Some(f) = &self.file {
            // The holder's name goes with the lock; closing the file releases the lock.
            let _ = f.set_len(0);
        }
    }
}

/// This machine's name, as the lock file records it.
fn host() -> String {
    gethostname::gethostname().to_string_lossy().into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_locked_folder_refuses_other_takers_and_names_the_holder() {
        let dir = std::env::temp_dir().join(format!("gedmd-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = FolderLock::take(&dir).unwrap();
        assert!(first.warning().is_none());
        // The same thread shares its lock (a sweep task's run).
        let again = FolderLock::take(&dir).unwrap();
        drop(again);
        // Another thread is refused, with the holder named.
        let d = dir.clone();
        let e = std::thread::spawn(move || FolderLock::take(&d).map(|_| ()))
            .join()
            .unwrap()
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        drop(first);
        // Released: the file stays, empty, and another thread may take the folder.
        let d = dir.clone();
        std::thread::spawn(move || FolderLock::take(&d).map(|_| ()))
            .join()
            .unwrap()
            .unwrap();
        assert_eq!(std::fs::read(dir.join(LOCK_FILE)).unwrap(), b"");
        std::fs::remove_dir_all(&dir).ok();
    }
}
