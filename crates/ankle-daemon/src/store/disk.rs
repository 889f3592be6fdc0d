//! Free space of the data directory: a run is refused before it starts,
//! and a running run is failed ("disk full"), when the file system holding
//! `--data-dir` has less than `--min-free-mb` available. Everything written
//! until then stays on disk and in the records.

use std::path::{Path, PathBuf};

/// The data directory is (nearly) full.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("disk full: {available_mb} MB free under the data directory, runs need {min_free_mb} MB")]
pub struct DiskFull {
    /// Megabytes available (to unprivileged writers).
    pub available_mb: u64,
    /// The threshold, megabytes.
    pub min_free_mb: u64,
}

/// Checks the free space of the data directory.
#[derive(Debug, Clone)]
pub struct DiskGuard {
    dir: PathBuf,
    min_free_mb: u64,
}

impl DiskGuard {
    /// A guard of `dir` requiring `min_free_mb` megabytes free.
    pub fn new(dir: &Path, min_free_mb: u64) -> Self {
        Self {
            dir: dir.to_owned(),
            min_free_mb,
        }
    }

    /// Megabytes available under the directory (`None` when it cannot be
    /// measured, e.g. it vanished: then nothing is refused on its account).
    pub fn available_mb(&self) -> Option<u64> {
        let st = nix::sys::statvfs::statvfs(&self.dir).ok()?;
        // The field types differ between platforms (u32 / u64).
        #[allow(clippy::useless_conversion)]
        let bytes = u64::from(st.blocks_available()).saturating_mul(u64::from(st.fragment_size()));
        Some(bytes / (1024 * 1024))
    }

    /// `Ok` when a run may start or go on.
    pub fn check(&self) -> Result<(), DiskFull> {
        match self.available_mb() {
            Some(available_mb) if available_mb < self.min_free_mb => Err(DiskFull {
                available_mb,
                min_free_mb: self.min_free_mb,
            }),
            _ => Ok(()),
        }
    }

    /// The check before a run is accepted.
    pub fn check_before_run(&self) -> Result<(), DiskFull> {
        self.check()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_decides() {
        let dir = tempfile::tempdir().expect("temp dir");
        let free = DiskGuard::new(dir.path(), 0);
        assert!(free.available_mb().is_some());
        assert_eq!(free.check(), Ok(()));
        let full = DiskGuard::new(dir.path(), u64::MAX);
        assert!(matches!(full.check(), Err(DiskFull { .. })));
    }
}
