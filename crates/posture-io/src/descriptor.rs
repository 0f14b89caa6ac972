//! Output paths that name an open descriptor of the process (standard output, standard error,
//! `/proc/self/fd/N`), and FIFOs: how [`crate::atomic`] writes them.
//!
//! - **Standard output** is `-`, `/dev/stdout`, `/dev/fd/1`, `/proc/self/fd/1`, a symbolic
//!   link to one of them, or generally any path that is the file standard output is open on
//!   (the same device and inode: `--csv log.txt >> log.txt`). It is written through a
//!   duplicate of descriptor 1, so the bytes go where the shell sent them, at the descriptor's
//!   offset and in its mode: after the old content when the shell opened it with `>>`, into a
//!   pipe or a terminal as they are. It is never truncated, replaced or renamed onto. The same
//!   holds for standard error (`/dev/stderr`, descriptor 2).
//! - **Another descriptor** (`/dev/fd/N`, `/proc/self/fd/N` with `N` >= 3, `/proc/PID/fd/N` of
//!   this process) is opened for appending, never truncated.
//! - A file written with seeks (MCAP) cannot be any of these: it is refused, with a message
//!   that says to give a file name.
//! - A **FIFO** is opened without blocking: when it has no reader, the open is retried for at
//!   most [`FIFO_READER_WAIT`] (a reader started just before, `cat f &`, gets the time to
//!   open it), then refused with an I/O error that says the FIFO has no reader. The program
//!   therefore never blocks in the open of a FIFO, and reacts to Ctrl-C within that wait.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long the open of a FIFO waits for a reader before it fails: long enough for a reader
/// started just before the program (`cat f & posture-cli ... --csv f`) to open its end; short
/// enough that the program never looks hung and answers Ctrl-C and SIGTERM within 2 s (the
/// open is retried every [`FIFO_RETRY`], not blocked in the kernel).
pub const FIFO_READER_WAIT: Duration = Duration::from_secs(1);

/// The interval between the tries of a FIFO's open (see [`FIFO_READER_WAIT`]).
pub const FIFO_RETRY: Duration = Duration::from_millis(10);

/// Most symbolic links followed when looking for a descriptor path (the kernel's own limit).
const MAX_LINKS: usize = 40;

/// An output path that names an open descriptor of this process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Descriptor {
    /// Descriptor 1.
    Stdout,
    /// Descriptor 2.
    Stderr,
    /// Another descriptor, through this path (`/proc/self/fd/N`, ...).
    Other(PathBuf),
}

impl Descriptor {
    /// A name for messages and for comparing outputs ([`crate::file_identity`]).
    pub fn identity(&self) -> PathBuf {
        match self {
            Self::Stdout => PathBuf::from("/dev/stdout"),
            Self::Stderr => PathBuf::from("/dev/stderr"),
            Self::Other(p) => p.clone(),
        }
    }

    /// Open it for writing: a duplicate of descriptor 1 or 2 (its offset and append mode
    /// shared), or another descriptor's path opened for appending (never truncated).
    pub fn open(&self) -> std::io::Result<File> {
        match self {
            Self::Stdout => dup_stdio(1),
            Self::Stderr => dup_stdio(2),
            Self::Other(p) => OpenOptions::new().append(true).open(p),
        }
    }
}

#[cfg(unix)]
fn dup_stdio(fd: u8) -> std::io::Result<File> {
    use std::os::fd::AsFd;
    let owned = if fd == 1 {
        std::io::stdout().as_fd().try_clone_to_owned()?
    } else {
        std::io::stderr().as_fd().try_clone_to_owned()?
    };
    Ok(File::from(owned))
}

#[cfg(not(unix))]
fn dup_stdio(_fd: u8) -> std::io::Result<File> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "writing a file to standard output needs a Unix system",
    ))
}

/// `(device, inode)` of standard output (`fd` 1) or standard error (2), when open.
#[cfg(unix)]
fn stdio_id(fd: u8) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    let m = dup_stdio(fd).ok()?.metadata().ok()?;
    Some((m.dev(), m.ino()))
}

/// `p` spelled as a descriptor path: `Some(N)` for `/dev/stdout` (1), `/dev/stderr` (2),
/// `/dev/fd/N`, `/proc/self/fd/N`, `/proc/thread-self/fd/N`, `/proc/PID/fd/N` (this PID).
fn fd_number(p: &Path) -> Option<u32> {
    let s = p.to_str()?;
    match s {
        "/dev/stdout" => return Some(1),
        "/dev/stderr" => return Some(2),
        _ => {}
    }
    let own = format!("/proc/{}/fd/", std::process::id());
    [
        "/dev/fd/",
        "/proc/self/fd/",
        "/proc/thread-self/fd/",
        own.as_str(),
    ]
    .iter()
    .find_map(|prefix| s.strip_prefix(prefix))
    .and_then(|n| n.parse().ok())
}

/// The descriptor `path` names, if any (see the module docs): `-`; a descriptor path, or a
/// chain of symbolic links that reaches one; or a path to the file open on descriptor 1 or 2.
pub fn descriptor_of(path: &Path) -> Option<Descriptor> {
    if path.as_os_str() == "-" {
        return Some(Descriptor::Stdout);
    }
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fd_number(&p) {
            Some(1) => return Some(Descriptor::Stdout),
            Some(2) => return Some(Descriptor::Stderr),
            Some(_) => return Some(Descriptor::Other(path.to_path_buf())),
            None => {}
        }
        let is_link = std::fs::symlink_metadata(&p).is_ok_and(|m| m.file_type().is_symlink());
        if !is_link {
            break;
        }
        let Ok(next) = std::fs::read_link(&p) else {
            break;
        };
        p = match p.parent() {
            Some(dir) if next.is_relative() => dir.join(next),
            _ => next,
        };
    }
    same_file_as_stdio(path)
}

#[cfg(unix)]
fn same_file_as_stdio(path: &Path) -> Option<Descriptor> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    let id = Some((m.dev(), m.ino()));
    if id == stdio_id(1) {
        Some(Descriptor::Stdout)
    } else if id == stdio_id(2) {
        Some(Descriptor::Stderr)
    } else {
        None
    }
}

#[cfg(not(unix))]
fn same_file_as_stdio(_path: &Path) -> Option<Descriptor> {
    None
}

/// Open the FIFO `path` for writing without blocking in the kernel (see the module docs):
/// retried every [`FIFO_RETRY`] while it has no reader, for at most [`FIFO_READER_WAIT`].
#[cfg(unix)]
pub fn open_fifo(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    let deadline = Instant::now() + FIFO_READER_WAIT;
    loop {
        match OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path)
        {
            Ok(probe) => {
                // A reader is there, so a blocking open returns at once; it gives a
                // descriptor whose writes block (not fail) while the reader is slow.
                let file = OpenOptions::new().write(true).open(path);
                drop(probe);
                return file;
            }
            Err(e) if e.raw_os_error() == Some(libc::ENXIO) => {
                if Instant::now() >= deadline {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::NotConnected,
                        format!(
                            "a FIFO with no reader (waited {} s); start its reader first",
                            FIFO_READER_WAIT.as_secs_f64()
                        ),
                    ));
                }
                std::thread::sleep(FIFO_RETRY);
            }
            Err(e) => return Err(e),
        }
    }
}

#[cfg(not(unix))]
pub fn open_fifo(path: &Path) -> std::io::Result<File> {
    OpenOptions::new().write(true).open(path)
}
