//! `scope evolve` under SIGINT, SIGTERM and SIGUSR1: it checkpoints, exits 75, and `--resume`
//! then writes exactly the files of an uninterrupted run.

use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CONFIG: &str = "\
[run]
seed = 3
generations = 1500
checkpoint_every = 500
[ga]
population = 8
tournament = 4
mutation_rate = 0.05
[sim]
mode = \"continuous\"
read_steps = 1
track_steps = 9
trial_steps = 10
";

fn evolve(cfg: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_scope"));
    c.args(["evolve", "--config"])
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdin(Stdio::null());
    c
}

fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn signals_checkpoint_exit_75_and_resume_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("c.toml");
    fs::write(&cfg, CONFIG).unwrap();
    let a = tmp.path().join("a");
    let out = evolve(&cfg, &a, &[]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    for sig in ["INT", "TERM", "USR1"] {
        let b = tmp.path().join(format!("b-{sig}"));
        let child = evolve(&cfg, &b, &[])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the run is under way (its CSV has rows), then signal it.
        let t0 = Instant::now();
        while fs::read_to_string(b.join("evaluations.csv"))
            .map(|s| s.lines().count() < 20)
            .unwrap_or(true)
        {
            assert!(t0.elapsed() < Duration::from_secs(60), "run did not start");
            std::thread::sleep(Duration::from_millis(5));
        }
        let status = Command::new("kill")
            .arg(format!("-{sig}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(status.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        if out.status.success() {
            // The run finished before the signal arrived: nothing to resume. Unlikely with
            // 1500 generations; the equality below still holds.
            eprintln!("SIG{sig}: run finished before the signal");
        } else {
            assert_eq!(out.status.code(), Some(75), "SIG{sig}: {err}");
            assert!(err.contains(&format!("SIG{sig}")), "{err}");
            assert!(err.contains("--resume"), "{err}");
            assert!(b.join("checkpoint.json").exists());
            let progress = fs::read_to_string(b.join("progress.json")).unwrap();
            assert!(progress.contains("interrupted"), "{progress}");
            // Without --resume the unfinished run is protected.
            let again = evolve(&cfg, &b, &[]).output().unwrap();
            assert_eq!(again.status.code(), Some(1));
            let out = evolve(&cfg, &b, &["--resume"]).output().unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        for f in ["evaluations.csv", "best.json", "config.toml"] {
            assert_eq!(
                fs::read(a.join(f)).unwrap(),
                fs::read(b.join(f)).unwrap(),
                "SIG{sig}: {f} differs"
            );
        }
        assert_eq!(summary_without_timing(&a), summary_without_timing(&b));
    }
}
