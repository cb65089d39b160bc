//! `scope slurm`: the task → run mapping, the seeds (against `scope compare`'s), the `#SBATCH`
//! flags, the files written, and the batch script itself run by bash with stand-ins for
//! `scope evolve` and `scontrol` (the signal → checkpoint → requeue path).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use scope::compare::CompareSpec;
use scope::config::{Config, Method};
use scope::slurm::{ArrayJob, SlurmArm, SlurmError, TimeLimit};

fn arms(config: &Config, methods: &[Method]) -> Vec<SlurmArm> {
    methods
        .iter()
        .map(|&m| {
            let mut c = config.clone();
            c.run.method = m;
            SlurmArm {
                name: m.name().into(),
                config: c,
                method_arg: true,
            }
        })
        .collect()
}

fn job(out: &Path, runs: usize, seed_base: u64) -> ArrayJob {
    let mut config = Config::preset("quick").unwrap();
    config.run.seed = seed_base;
    ArrayJob {
        arms: arms(&config, &[Method::Scope, Method::Raw]),
        runs,
        seed_base,
        out_dir: out.to_path_buf(),
        scope_bin: PathBuf::from("/opt/scope/bin/scope"),
        partition: Some("long".into()),
        time_limit: TimeLimit::parse("12:00:00").unwrap(),
        cpus_per_task: 2,
        max_running: Some(7),
        signal_secs: 240,
        job_name: "scope-paper".into(),
        max_array_size: 1001,
    }
}

/// `#SBATCH --key=value` lines as a map (`--requeue` → "").
fn directives(script: &str) -> BTreeMap<String, String> {
    script
        .lines()
        .filter_map(|l| l.strip_prefix("#SBATCH "))
        .map(|d| match d.split_once('=') {
            Some((k, v)) => (k.to_string(), v.to_string()),
            None => (d.to_string(), String::new()),
        })
        .collect()
}

#[test]
fn task_ids_map_to_method_major_runs_with_compare_seeds_and_folders() {
    let out = Path::new("/scratch/exp");
    let j = job(out, 3, 100);
    assert_eq!(j.task_count(), 6);
    let got: Vec<(&str, usize, u64)> = j
        .tasks()
        .iter()
        .map(|t| {
            (
                if t.arm == "scope" { "scope" } else { "raw" },
                t.index,
                t.seed,
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![
            ("scope", 0, 100),
            ("scope", 1, 101),
            ("scope", 2, 102),
            ("raw", 0, 100),
            ("raw", 1, 101),
            ("raw", 2, 102),
        ]
    );
    assert_eq!(j.task(6), None);
    assert_eq!(j.task(3).unwrap().dir, out.join("raw").join("run-0"));

    // The same runs, seeds and folders as `scope compare` with the same spec (its order differs:
    // it interleaves methods; the set must be equal).
    let spec: CompareSpec = j.compare_spec().unwrap();
    let from_compare: BTreeSet<(String, usize, u64, PathBuf)> = spec
        .run_ids(out)
        .into_iter()
        .map(|r| (r.arm_name.clone(), r.index, r.seed, r.dir))
        .collect();
    let from_slurm: BTreeSet<(String, usize, u64, PathBuf)> = j
        .tasks()
        .into_iter()
        .map(|t| (t.arm.clone(), t.index, t.seed, t.dir))
        .collect();
    assert_eq!(from_slurm, from_compare);
    // And the config each task runs equals compare's config of that run.
    for r in spec.run_ids(out) {
        let c = spec.run_config(&r);
        assert_eq!(
            (c.run.method.name(), c.run.seed),
            (r.arm_name.as_str(), r.seed)
        );
    }
}

#[test]
fn sbatch_has_the_array_time_signal_and_requeue_flags() {
    let j = job(Path::new("/scratch/exp"), 500, 1);
    let s = j.sbatch_script(0);
    assert!(s.starts_with("#!/bin/bash\n"));
    let d = directives(&s);
    assert_eq!(d["--array"], "0-999%7");
    assert_eq!(d["--time"], "12:00:00");
    assert_eq!(d["--cpus-per-task"], "2");
    assert_eq!(d["--partition"], "long");
    assert_eq!(d["--job-name"], "scope-paper");
    assert_eq!(d["--signal"], "B:USR1@240");
    assert_eq!(d["--requeue"], "");
    assert_eq!(d["--open-mode"], "append");
    assert_eq!(d["--output"], "/scratch/exp/logs/slurm-%A_%a.out");
    // sbatch stops reading directives at the first command: all of them come before it.
    let first_cmd = s
        .lines()
        .position(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap();
    let last_directive = s
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("#SBATCH"))
        .map(|(i, _)| i)
        .last()
        .unwrap();
    assert!(last_directive < first_cmd);
    // 500 seeds, 1..=500, written out.
    let seeds = s.lines().find(|l| l.starts_with("SEEDS=(")).unwrap();
    let seeds: Vec<u64> = seeds
        .trim_start_matches("SEEDS=(")
        .trim_end_matches(')')
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(seeds, (1..=500).collect::<Vec<u64>>());

    let mut j2 = job(Path::new("/x"), 1, 1);
    j2.max_running = None;
    j2.partition = None;
    let d2 = directives(&j2.sbatch_script(0));
    assert_eq!(d2["--array"], "0-1");
    assert!(!d2.contains_key("--partition"));
}

#[test]
fn seeds_near_u64_max_wrap_like_compare() {
    let j = job(Path::new("/x"), 3, u64::MAX - 1);
    let seeds: Vec<u64> = j.tasks().iter().take(3).map(|t| t.seed).collect();
    assert_eq!(seeds, vec![u64::MAX - 1, u64::MAX, 0]);
    assert!(
        j.sbatch_script(0)
            .contains(&format!("SEEDS=({} {} 0)", u64::MAX - 1, u64::MAX))
    );
}

#[test]
fn invalid_options_are_one_line_errors_naming_the_option() {
    let base = || job(Path::new("/scratch/exp"), 2, 1);
    type Change = Box<dyn Fn(&mut ArrayJob)>;
    let cases: Vec<(&str, Change)> = vec![
        ("--runs", Box::new(|j| j.runs = 0)),
        ("--methods", Box::new(|j| j.arms.clear())),
        (
            "--methods",
            Box::new(|j| {
                let c = j.arms[1].config.clone();
                j.arms = arms(&c, &[Method::Raw, Method::Raw])
            }),
        ),
        ("--cpus-per-task", Box::new(|j| j.cpus_per_task = 0)),
        ("--max-running", Box::new(|j| j.max_running = Some(0))),
        ("--signal-secs", Box::new(|j| j.signal_secs = 0)),
        ("--signal-secs", Box::new(|j| j.signal_secs = 12 * 3600)),
        ("--signal-secs", Box::new(|j| j.signal_secs = 70_000)),
        (
            "--partition",
            Box::new(|j| j.partition = Some("a b".into())),
        ),
        (
            "--partition",
            Box::new(|j| j.partition = Some("a\n#SBATCH --x".into())),
        ),
        ("--job-name", Box::new(|j| j.job_name = String::new())),
        (
            "--out",
            Box::new(|j| j.out_dir = PathBuf::from("relative/dir")),
        ),
        (
            "--out",
            Box::new(|j| j.out_dir = PathBuf::from("/with space")),
        ),
        ("--out", Box::new(|j| j.out_dir = PathBuf::from("/pct%A"))),
        (
            "--scope-bin",
            Box::new(|j| j.scope_bin = PathBuf::from("scope")),
        ),
    ];
    assert!(base().validate().is_ok());
    for (field, change) in cases {
        let mut j = base();
        change(&mut j);
        let e = j.validate().expect_err(field);
        assert!(matches!(e, SlurmError::Invalid { .. }));
        let msg = e.to_string();
        assert!(msg.starts_with(&format!("{field} = ")), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }
}

#[test]
fn write_leaves_a_self_contained_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("exp");
    let j = job(&out, 2, 5);
    let w = j.write(false).unwrap();
    assert_eq!(w.sbatch, vec![out.join("scope.sbatch")]);
    assert!(out.join("logs").is_dir());
    assert_eq!(
        fs::read_to_string(&w.sbatch[0]).unwrap(),
        j.sbatch_script(0)
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(&w.sbatch[0]).unwrap().permissions().mode();
        assert_eq!(mode & 0o111, 0o111, "script not executable: {mode:o}");
    }
    // The config the tasks read is the resolved config, exactly (round trip).
    let base = j.compare_spec().unwrap().config;
    let back = Config::from_file(w.config.as_ref().unwrap()).unwrap();
    assert_eq!(back, base);
    assert_eq!(back.hash(), base.hash());
    // compare.toml is the spec `scope compare` would write.
    let spec: CompareSpec =
        toml::from_str(&fs::read_to_string(w.spec.as_ref().unwrap()).unwrap()).unwrap();
    assert_eq!(spec, j.compare_spec().unwrap());
    // Rewriting replaces the files and leaves no temporary behind.
    j.write(false).unwrap();
    let names: BTreeSet<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let want: BTreeSet<String> = ["compare.toml", "config.toml", "logs", "scope.sbatch"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(names, want);

    // Another experiment in the same folder is refused, in one line, unless forced.
    let other = job(&out, 2, 6);
    let e = other.write(false).unwrap_err().to_string();
    assert!(e.contains("seed base 5, not 6") && !e.contains('\n'), "{e}");
    let more = job(&out, 3, 5);
    assert!(
        more.write(false)
            .unwrap_err()
            .to_string()
            .contains("2 runs per method, not 3")
    );
    let mut longer = j.clone();
    for a in &mut longer.arms {
        a.config.run.generations += 1;
    }
    assert!(
        longer
            .write(false)
            .unwrap_err()
            .to_string()
            .contains("config sha256:")
    );
    assert_eq!(
        fs::read_to_string(&w.sbatch[0]).unwrap(),
        j.sbatch_script(0)
    );
    other.write(true).unwrap();
    assert_eq!(
        fs::read_to_string(&w.sbatch[0]).unwrap(),
        other.sbatch_script(0)
    );
}

// ---- the batch script, run by bash ---------------------------------------------------------

/// A stand-in `scope` that records its arguments and then behaves as `mode` says:
/// `exit:N` exits N at once; `sleep` writes `started` and waits for SIGUSR1/SIGTERM, on which
/// it "checkpoints" (writes `checkpointed`) and exits 75, like `scope evolve`.
fn fake_bin(dir: &Path, mode: &str) -> PathBuf {
    let p = dir.join("fake-scope");
    let body = format!(
        r#"#!/bin/bash
echo "$@" >> "{log}"
mode='{mode}'
case "$mode" in
  exit:*) exit "${{mode#exit:}}" ;;
  sleep)
    trap 'echo ckpt > "{dir}/checkpointed"; exit 75' USR1 TERM
    echo started > "{dir}/started"
    for _ in $(seq 1 300); do sleep 0.1; done
    exit 9 ;;
esac
"#,
        log = dir.join("calls.log").display(),
        dir = dir.display(),
    );
    fs::write(&p, body).unwrap();
    make_exec(&p);
    p
}

fn make_exec(p: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        fs::set_permissions(p, fs::Permissions::from_mode(0o755)).unwrap();
    }
}

/// A `bin/` with a stand-in `scontrol` that records its arguments.
fn fake_path(dir: &Path) -> String {
    let bin = dir.join("bin");
    fs::create_dir_all(&bin).unwrap();
    let sc = bin.join("scontrol");
    fs::write(
        &sc,
        format!(
            "#!/bin/bash\necho \"$@\" >> \"{}\"\n",
            dir.join("scontrol.log").display()
        ),
    )
    .unwrap();
    make_exec(&sc);
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

fn script_command(dir: &Path, j: &ArrayJob, task: usize) -> Command {
    let script = dir.join("exp").join("scope.sbatch");
    let mut c = Command::new("bash");
    c.arg(&script)
        .env("PATH", fake_path(dir))
        .env("SLURM_ARRAY_TASK_ID", task.to_string())
        .env("SLURM_ARRAY_JOB_ID", "77")
        .env("SLURM_JOB_ID", (1000 + task).to_string())
        .env("SLURM_CPUS_PER_TASK", j.cpus_per_task.to_string())
        .env_remove("SLURM_RESTART_COUNT")
        .stdin(Stdio::null());
    c
}

fn setup(mode: &str, runs: usize, seed_base: u64) -> (tempfile::TempDir, ArrayJob) {
    let tmp = tempfile::tempdir().unwrap();
    let mut j = job(&tmp.path().join("exp"), runs, seed_base);
    j.scope_bin = fake_bin(tmp.path(), mode);
    j.write(false).unwrap();
    (tmp, j)
}

fn read(p: &Path) -> String {
    fs::read_to_string(p).unwrap_or_default()
}

#[test]
fn each_task_runs_evolve_on_its_own_run_with_its_seed_and_resume() {
    let (tmp, j) = setup("exit:0", 3, 40);
    for t in 0..j.task_count() {
        let st = script_command(tmp.path(), &j, t).status().unwrap();
        assert!(st.success(), "task {t}: {st}");
    }
    let calls = read(&tmp.path().join("calls.log"));
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls.len(), 6);
    let config = j.out_dir.join("config.toml");
    for (t, call) in calls.iter().enumerate() {
        let task = j.task(t).unwrap();
        let want = format!(
            "evolve --config {} --method {} --seed {} --out {} --resume",
            config.display(),
            task.arm,
            task.seed,
            task.dir.display()
        );
        assert_eq!(*call, want, "task {t}");
        assert!(task.dir.is_dir());
    }
    // Each run's log says which attempt it was; nothing was requeued.
    let log = read(&j.out_dir.join("logs").join("raw-run-2.log"));
    assert!(
        log.contains("start task=5 arm=raw run=2 seed=42 job=77_5 job_id=1005 restart_count=0"),
        "{log}"
    );
    assert!(log.contains("finished"), "{log}");
    assert_eq!(read(&tmp.path().join("scontrol.log")), "");
    // A task id past the end is refused.
    let out = script_command(tmp.path(), &j, 6).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn more_tasks_than_one_array_holds_are_split_and_every_run_is_run_once() {
    // 2 arms x 7 runs = 14 tasks on a cluster whose MaxArraySize is 6: arrays of at most 5
    // tasks (indices 0..=4), so three scripts with OFFSET 0, 5, 10; every array index of every
    // script, run by bash, runs exactly one (arm, run) and all 14 are covered.
    let tmp = tempfile::tempdir().unwrap();
    let mut j = job(&tmp.path().join("exp"), 7, 20);
    j.max_array_size = 6;
    j.scope_bin = fake_bin(tmp.path(), "exit:0");
    assert_eq!(j.task_count(), 14);
    assert_eq!(j.arrays(), 3);
    j.write(false).unwrap();
    let mut seen = Vec::new();
    for k in 0..3 {
        let script = j.out_dir.join(format!("scope-{k}.sbatch"));
        let text = read(&script);
        let d = directives(&text);
        let n = if k < 2 { 5 } else { 4 };
        assert_eq!(d["--array"], format!("0-{}%7", n - 1), "array {k}");
        assert!(text.contains(&format!("OFFSET={}", 5 * k)), "array {k}");
        for index in 0..n {
            let before = read(&tmp.path().join("calls.log")).lines().count();
            let st = Command::new("bash")
                .arg(&script)
                .env("PATH", fake_path(tmp.path()))
                .env("SLURM_ARRAY_TASK_ID", index.to_string())
                .env("SLURM_ARRAY_JOB_ID", format!("9{k}"))
                .env("SLURM_JOB_ID", "1")
                .env_remove("SLURM_RESTART_COUNT")
                .stdin(Stdio::null())
                .status()
                .unwrap();
            assert!(st.success(), "array {k} index {index}: {st}");
            let calls = read(&tmp.path().join("calls.log"));
            let last = calls.lines().nth(before).unwrap().to_string();
            let t = j.task(5 * k + index).unwrap();
            assert!(
                last.contains(&format!(
                    "--method {} --seed {} --out {}",
                    t.arm,
                    t.seed,
                    t.dir.display()
                )),
                "array {k} index {index}: {last}"
            );
            seen.push((t.arm.clone(), t.index));
        }
        // An index past this array's end is refused, not run.
        let out = Command::new("bash")
            .arg(&script)
            .env("PATH", fake_path(tmp.path()))
            .env("SLURM_ARRAY_TASK_ID", n.to_string())
            .env("SLURM_ARRAY_JOB_ID", "99")
            .env("SLURM_JOB_ID", "1")
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert_ne!(out.status.code(), Some(0), "array {k} index {n}");
    }
    let unique: BTreeSet<_> = seen.iter().cloned().collect();
    assert_eq!((seen.len(), unique.len()), (14, 14));
}

#[test]
fn a_failed_run_fails_the_task_with_its_exit_code_and_is_not_requeued() {
    let (tmp, j) = setup("exit:3", 1, 1);
    let st = script_command(tmp.path(), &j, 1).status().unwrap();
    assert_eq!(st.code(), Some(3));
    assert_eq!(read(&tmp.path().join("scontrol.log")), "");
    assert!(read(&j.out_dir.join("logs").join("raw-run-0.log")).contains("failed (exit 3)"));
}

/// Starts task `t` with the sleeping stand-in, waits until it runs, sends `sig` to the batch
/// shell only (as `--signal=B:` does), and returns the shell's exit code.
fn signal_task(tmp: &Path, j: &ArrayJob, t: usize, sig: &str) -> Option<i32> {
    let mut child = script_command(tmp, j, t).spawn().unwrap();
    let started = tmp.join("started");
    let t0 = Instant::now();
    while !started.exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "stand-in never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let st = Command::new("kill")
        .args([format!("-{sig}"), child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    child.wait().unwrap().code()
}

#[test]
fn the_time_limit_warning_is_forwarded_checkpointed_and_requeued() {
    let (tmp, j) = setup("sleep", 2, 1);
    let code = signal_task(tmp.path(), &j, 3, "USR1");
    assert_eq!(code, Some(0));
    assert!(
        tmp.path().join("checkpointed").exists(),
        "USR1 not forwarded to the run"
    );
    assert_eq!(read(&tmp.path().join("scontrol.log")), "requeue 77_3\n");
    let log = read(&j.out_dir.join("logs").join("raw-run-1.log"));
    assert!(
        log.contains("checkpointed (exit 75) on the time-limit warning; requeueing 77_3"),
        "{log}"
    );
}

#[test]
fn scancel_checkpoints_but_does_not_requeue() {
    let (tmp, j) = setup("sleep", 2, 1);
    let code = signal_task(tmp.path(), &j, 0, "TERM");
    assert_eq!(code, Some(75));
    assert!(
        tmp.path().join("checkpointed").exists(),
        "TERM not forwarded to the run"
    );
    assert_eq!(read(&tmp.path().join("scontrol.log")), "");
}

// ---- the command line ------------------------------------------------------------------------

fn scope() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scope"))
}

#[test]
fn cli_writes_the_script_and_prints_how_to_submit() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("exp");
    let o = scope()
        .args([
            "slurm",
            "--preset",
            "quick",
            "--runs",
            "3",
            "--seed-base",
            "9",
        ])
        .args([
            "--generations",
            "7",
            "--time",
            "2:00:00",
            "--max-running",
            "4",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        stdout.trim(),
        format!("sbatch {}", out.join("scope.sbatch").display())
    );
    let d = directives(&read(&out.join("scope.sbatch")));
    assert_eq!(d["--array"], "0-5%4");
    assert_eq!(d["--time"], "02:00:00");
    let cfg = Config::from_file(&out.join("config.toml")).unwrap();
    assert_eq!((cfg.run.generations, cfg.run.seed), (7, 9));
    let script = read(&out.join("scope.sbatch"));
    assert!(script.contains(&format!("SCOPE_BIN='{}'", env!("CARGO_BIN_EXE_scope"))));
    assert!(script.contains("SEEDS=(9 10 11)"));
}

#[test]
fn cli_submits_with_sbatch_and_prints_the_job_id() {
    let tmp = tempfile::tempdir().unwrap();
    let sb = tmp.path().join("fake-sbatch");
    fs::write(
        &sb,
        format!(
            "#!/bin/bash\necho \"$@\" > \"{}\"\necho '4242;cluster'\n",
            tmp.path().join("sbatch.args").display()
        ),
    )
    .unwrap();
    make_exec(&sb);
    let out = tmp.path().join("exp");
    let o = scope()
        .args([
            "slurm", "--preset", "quick", "--runs", "1", "--submit", "--sbatch",
        ])
        .arg(&sb)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "4242");
    assert_eq!(
        read(&tmp.path().join("sbatch.args")).trim(),
        format!("--parsable {}", out.join("scope.sbatch").display())
    );
}

#[test]
fn cli_bad_input_is_one_line_and_non_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("exp");
    for (args, needle) in [
        (vec!["--runs", "0"], "--runs = 0"),
        (vec!["--runs", "2", "--time", "90"], "--time = 90"),
        (vec!["--runs", "2", "--methods", "scope,dct"], "dct"),
        (vec!["--runs", "2", "--preset", "nope"], "nope"),
        (
            vec!["--runs", "2", "--time", "00:05:00", "--signal-secs", "300"],
            "--signal-secs = 300",
        ),
    ] {
        let o = scope()
            .arg("slurm")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!out.join("scope.sbatch").exists());
}

#[test]
fn cli_experiment_slurm_runs_each_arm_with_its_own_resolved_config() {
    // `scope experiment slurm`: one task per (arm, run); each task runs `scope evolve` on its
    // arm's resolved config (DIR/<arm>/arm.toml, the arm's overlay on the base) with its seed.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("exp.toml");
    fs::write(
        &file,
        "[experiment]\npreset = \"quick\"\nruns = 2\nseed_base = 30\ngenerations = 5\ncontrol = \"scope\"\n\
         [[arm]]\nname = \"scope\"\n\
         [[arm]]\nname = \"block-3x9\"\nconfig = { compression = { k1 = 3 } }\n",
    )
    .unwrap();
    let out = tmp.path().join("cluster");
    let bin = fake_bin(tmp.path(), "exit:0");
    let o = scope()
        .args(["experiment", "slurm"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--scope-bin")
        .arg(&bin)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let script = out.join("scope.sbatch");
    assert_eq!(directives(&read(&script))["--array"], "0-3");
    let arm_cfg = Config::from_file(&out.join("block-3x9").join("arm.toml")).unwrap();
    assert_eq!((arm_cfg.compression.k1, arm_cfg.run.generations), (3, 5));
    let base_cfg = Config::from_file(&out.join("scope").join("arm.toml")).unwrap();
    assert_eq!(base_cfg.compression.k1, 6);
    for t in 0..4 {
        let st = Command::new("bash")
            .arg(&script)
            .env("PATH", fake_path(tmp.path()))
            .env("SLURM_ARRAY_TASK_ID", t.to_string())
            .env("SLURM_ARRAY_JOB_ID", "5")
            .env("SLURM_JOB_ID", "1")
            .env_remove("SLURM_RESTART_COUNT")
            .stdin(Stdio::null())
            .status()
            .unwrap();
        assert!(st.success(), "task {t}: {st}");
    }
    let calls = read(&tmp.path().join("calls.log"));
    let calls: Vec<&str> = calls.lines().collect();
    let abs = std::path::absolute(&out).unwrap();
    let want = |arm: &str, i: usize| {
        format!(
            "evolve --config {} --seed {} --out {} --resume",
            abs.join(arm).join("arm.toml").display(),
            30 + i,
            abs.join(arm).join(format!("run-{i}")).display()
        )
    };
    assert_eq!(
        calls,
        vec![
            want("scope", 0),
            want("scope", 1),
            want("block-3x9", 0),
            want("block-3x9", 1)
        ]
    );
}
