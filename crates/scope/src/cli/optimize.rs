//! `scope optimize`: minimise a standard test function with one of the optimisers (the sanity
//! check users know from pycma and COCO), or fill the planar-arm repertoire with MAP-Elites (the
//! check pyribs's tutorials use), one JSON object out.

use scope_evo::{
    Algorithm, Emitter, Function, MapElites, MapElitesConfig, Optimizer, minimize, planar_arm_batch,
};

/// Arguments of `scope optimize`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// ssga, cmaes, sep-cmaes, snes, or map-elites (with --function arm).
    #[arg(long)]
    algorithm: String,
    /// sphere, ellipsoid, cigar, discus, rosenbrock or rastrigin (as pycma's cma.ff); arm (the
    /// planar-arm repertoire, for map-elites).
    #[arg(long)]
    function: String,
    /// Dimension n.
    #[arg(long, allow_negative_numbers = true)]
    dim: i64,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Start at x0 = (V, …, V).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    x0: f64,
    /// Initial step size σ0 (the GA: initial genes uniform with sd σ0 around x0, mutation σ0).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    sigma0: f64,
    /// Stop when an evaluation reaches f ≤ target.
    #[arg(long, default_value_t = 1e-8, allow_negative_numbers = true)]
    target: f64,
    /// At most this many evaluations (default 10⁴·dim).
    #[arg(long, allow_negative_numbers = true)]
    max_evals: Option<i64>,
    /// Samples per generation λ (default: the algorithm's own).
    #[arg(long, allow_negative_numbers = true)]
    popsize: Option<i64>,
    /// map-elites: the grid, bins per descriptor dimension, e.g. 100x100; or a CVT of K
    /// centroids, cvt:K (e.g. cvt:1000).
    #[arg(long, default_value = "100x100")]
    archive: String,
    /// map-elites with --archive cvt:K: the uniform samples its k-means clusters.
    #[arg(long, default_value_t = 20_000, allow_negative_numbers = true)]
    cvt_samples: i64,
    /// map-elites: iso-line or gaussian.
    #[arg(long, default_value = "iso-line")]
    emitter: String,
    /// map-elites: σ_iso of the iso+line emitter.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    iso_sigma: f64,
    /// map-elites: σ_line of the iso+line emitter.
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    line_sigma: f64,
    /// map-elites: σ of the Gaussian emitter.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    sigma: f64,
    /// map-elites: solutions per batch.
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    batch: i64,
    /// map-elites: evaluations (rounded up to whole batches).
    #[arg(long, default_value_t = 20_000, allow_negative_numbers = true)]
    evals: i64,
}

/// Runs `scope optimize`.
pub fn run(a: Args) -> anyhow::Result<()> {
    if a.algorithm == "map-elites" {
        return map_elites(a);
    }
    let algorithm = Algorithm::parse(&a.algorithm)
        .map_err(|e| anyhow::anyhow!("{e} (or map-elites, with --function arm)"))?;
    let function = Function::parse(&a.function)?;
    if a.dim < 1 {
        anyhow::bail!("--dim = {}: must be at least 1", a.dim);
    }
    let dim = a.dim as usize;
    let max_evals = match a.max_evals {
        Some(m) if m < 1 => anyhow::bail!("--max-evals = {m}: must be at least 1"),
        Some(m) => m as u64,
        None => 10_000 * dim as u64,
    };
    let popsize = match a.popsize {
        Some(p) if p < 2 => anyhow::bail!("--popsize = {p}: must be at least 2"),
        Some(p) => Some(p as usize),
        None => None,
    };
    if !(a.sigma0.is_finite() && a.sigma0 > 0.0) {
        anyhow::bail!("--sigma0 = {}: must be a finite number > 0", a.sigma0);
    }
    let r = minimize(
        algorithm, function, dim, a.seed, a.x0, a.sigma0, a.target, max_evals, popsize,
    )?;
    let out = serde_json::json!({
        "algorithm": algorithm.name(),
        "function": function.name(),
        "dim": dim,
        "seed": a.seed,
        "evaluations": r.evaluations,
        "evaluations_to_target": r.evaluations_to_target,
        "best_f": r.best_f,
        "reached": r.reached,
    });
    println!("{out}");
    Ok(())
}

/// MAP-Elites on the planar arm of `--dim` links: a grid over the end effector's [−1, 1]², joint
/// angles in [−π, π] (solutions clipped there), starting from x0 = 0 as pyribs's
/// `IsoLineEmitter` does; the QD score is counted from −π², the lowest fitness (−Var(θ) ≥ −π²
/// for angles in [−π, π]).
fn map_elites(a: Args) -> anyhow::Result<()> {
    use std::f64::consts::PI;
    if a.function != "arm" {
        anyhow::bail!(
            "--function = {}: map-elites runs the planar-arm repertoire, --function arm",
            a.function
        );
    }
    if !(1..=10_000).contains(&a.dim) {
        anyhow::bail!("--dim = {}: must be between 1 and 10000 links", a.dim);
    }
    if a.batch < 1 || a.evals < 1 {
        anyhow::bail!(
            "--batch = {}, --evals = {}: both must be at least 1",
            a.batch,
            a.evals
        );
    }
    let (bins, cvt) = match a.archive.strip_prefix("cvt:") {
        Some(k) => {
            let cells = k.trim().parse::<usize>().ok().filter(|&k| k >= 1).ok_or_else(|| {
                anyhow::anyhow!(
                    "--archive = {:?}: cvt:K needs a whole number of centroids K >= 1, e.g. cvt:1000",
                    a.archive
                )
            })?;
            let samples = usize::try_from(a.cvt_samples).map_err(|_| {
                anyhow::anyhow!(
                    "--cvt-samples = {}: must be >= --archive's K",
                    a.cvt_samples
                )
            })?;
            (vec![], Some(scope_evo::CvtConfig { cells, samples }))
        }
        None => {
            let bins = a
                .archive
                .split('x')
                .map(|b| b.trim().parse::<usize>())
                .collect::<Result<Vec<_>, _>>()
                .ok()
                .filter(|b| b.len() == 2)
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "--archive = {:?}: must be two bin counts AxB (the arm's descriptor is 2-D), e.g. 100x100, or cvt:K",
                        a.archive
                    )
                })?;
            (bins, None)
        }
    };
    let emitter = match a.emitter.as_str() {
        "iso-line" => Emitter::IsoLine {
            iso_sigma: a.iso_sigma,
            line_sigma: a.line_sigma,
        },
        "gaussian" => Emitter::Gaussian { sigma: a.sigma },
        e => anyhow::bail!("--emitter = {e:?}: must be iso-line or gaussian"),
    };
    let cfg = MapElitesConfig {
        bins,
        ranges: vec![[-1.0, 1.0]; 2],
        emitter,
        batch: a.batch as usize,
        initial: 0,
        x0: 0.0,
        bounds: Some([-PI, PI]),
        qd_offset: -PI * PI,
        cvt,
    };
    let mut me = MapElites::new(cfg, a.dim as usize, a.seed)?;
    while me.evaluations() < a.evals as u64 {
        let batch = me.ask()?;
        me.tell_evaluations(&planar_arm_batch(&batch.genomes))?;
    }
    let s = me.stats();
    let out = serde_json::json!({
        "algorithm": "map-elites",
        "function": "arm",
        "dim": a.dim,
        "seed": a.seed,
        "archive": a.archive,
        "emitter": a.emitter,
        "evaluations": me.evaluations(),
        "elites": s.elites,
        "coverage": s.coverage,
        "qd_score": s.qd_score,
        "qd_offset": s.qd_offset,
        "max_fitness": s.max_fitness,
        "mean_fitness": s.mean_fitness,
    });
    println!("{out}");
    Ok(())
}
