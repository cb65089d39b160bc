//! Every command that writes to stdout ends quietly when its reader has gone (`scope … | head`),
//! as Unix tools do: killed by SIGPIPE at the write, with nothing on stderr — no "failed
//! printing to stdout: Broken pipe" panic, no backtrace, no error line.
//!
//! The pipe's read end is closed before the command starts, so its first write to stdout always
//! meets a closed pipe (a reader that closes later would race the command's write into the
//! pipe's buffer).

#![cfg(unix)]

use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};

/// Runs `scope args…` with stdout a pipe nobody reads; returns its exit status and stderr.
fn with_closed_stdout(args: &[&str], dir: &std::path::Path) -> (std::process::ExitStatus, String) {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    (
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn commands_end_quietly_on_a_closed_pipe() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("x.csv"), "1,2,3\n4,5,6\n").unwrap();
    std::fs::write(tmp.path().join("a.csv"), "1.0\n2.0\n3.0\n4.0\n5.0\n").unwrap();
    std::fs::write(tmp.path().join("b.csv"), "6.0\n7.0\n8.0\n9.0\n10.0\n").unwrap();
    let cases: &[&[&str]] = &[
        // The case: a trial's JSON summary.
        &["simulate", "--preset", "paper", "--gait", "tripod"],
        &["config", "show", "--preset", "paper"],
        &["dct", "--input", "x.csv", "--keep", "2x2"],
        &[
            "optimize",
            "--algorithm",
            "ssga",
            "--function",
            "sphere",
            "--dim",
            "2",
            "--max-evals",
            "50",
        ],
        &[
            "stats",
            "mann-whitney",
            "a.csv",
            "b.csv",
            "--bootstrap",
            "0",
        ],
        &["--help"],
    ];
    for args in cases {
        let (status, stderr) = with_closed_stdout(args, tmp.path());
        assert!(
            stderr.is_empty(),
            "scope {}: stderr on a closed pipe: {stderr}",
            args.join(" ")
        );
        assert_eq!(
            status.signal(),
            Some(libc::SIGPIPE),
            "scope {}: {status:?} on a closed pipe (a panic exits 101, an error 1); stderr: {stderr}",
            args.join(" ")
        );
    }
}
