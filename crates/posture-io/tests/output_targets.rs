//! Issue 32, classes 1 (FIFO), 2 and 6: what `posture_io` makes of an output path that is
//! standard output, another descriptor, a FIFO without reader, or an MCAP name of another
//! format. The same rules serve the CLI and Python (their own tests run them end to end).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use posture_io::descriptor::{descriptor_of, Descriptor, FIFO_READER_WAIT};
use posture_io::{check_mcap_output, check_output_file, file_identity, AtomicFile, IoError};

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("posture-io-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_spelling_of_standard_output_is_the_descriptor() {
    for p in ["-", "/dev/stdout", "/proc/self/fd/1", "/dev/fd/1"] {
        assert_eq!(descriptor_of(Path::new(p)), Some(Descriptor::Stdout), "{p}");
        assert_eq!(file_identity(Path::new(p)), Path::new("/dev/stdout"), "{p}");
        check_output_file("--csv", Path::new(p)).unwrap();
    }
    assert_eq!(
        descriptor_of(Path::new("/dev/stderr")),
        Some(Descriptor::Stderr)
    );
    let own = format!("/proc/{}/fd/1", std::process::id());
    assert_eq!(descriptor_of(Path::new(&own)), Some(Descriptor::Stdout));
    // A user's symbolic link to /dev/stdout, and another descriptor.
    let d = tmpdir("descriptors");
    let link = d.join("out.csv");
    std::os::unix::fs::symlink("/dev/stdout", &link).unwrap();
    assert_eq!(descriptor_of(&link), Some(Descriptor::Stdout));
    assert!(matches!(
        descriptor_of(Path::new("/dev/fd/7")),
        Some(Descriptor::Other(_))
    ));
    // An ordinary file is none of these.
    let file = d.join("plain.csv");
    std::fs::write(&file, "x").unwrap();
    assert_eq!(descriptor_of(&file), None);
    assert_eq!(descriptor_of(&d.join("new.csv")), None);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn standard_output_is_written_through_never_renamed_onto() {
    let f = AtomicFile::create(Path::new("/dev/stdout")).unwrap();
    assert!(f.temporary_path().is_none(), "no temporary file");
    drop(f);
    for p in ["-", "/dev/stdout"] {
        let e = AtomicFile::create_seekable(Path::new(p)).err().unwrap();
        assert!(
            e.is_bad_input() && e.to_string().contains("file name"),
            "{e}"
        );
        let e = check_mcap_output("--out", Path::new(p)).unwrap_err();
        assert!(e.to_string().contains("--out"), "{e}");
    }
}

#[test]
fn mcap_names_of_another_format_are_refused() {
    let d = tmpdir("mcap-names");
    for name in ["x.csv", "run.json", "a.svg"] {
        let e = check_mcap_output("path", &d.join(name)).unwrap_err();
        assert!(matches!(e, IoError::InvalidOutput { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("path") && msg.contains(name) && msg.contains(".mcap"),
            "{msg}"
        );
    }
    for name in ["run.mcap", "RUN.MCAP", "run"] {
        check_mcap_output("path", &d.join(name)).unwrap();
    }
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "nothing written");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_fifo_without_reader_is_an_error_after_the_wait_not_a_hang() {
    let d = tmpdir("fifo");
    let fifo = d.join("f.csv");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let t0 = Instant::now();
    let e = AtomicFile::create(&fifo).err().unwrap();
    let took = t0.elapsed();
    assert!(e.to_string().contains("no reader"), "{e}");
    assert!(took >= FIFO_READER_WAIT && took < FIFO_READER_WAIT + Duration::from_millis(900));
    // With a reader, the bytes arrive.
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let mut f = AtomicFile::create(&fifo).unwrap();
    std::io::Write::write_all(&mut f, b"a,b\n").unwrap();
    f.commit().unwrap();
    assert_eq!(reader.join().unwrap(), "a,b\n");
    let _ = std::fs::remove_dir_all(&d);
}
