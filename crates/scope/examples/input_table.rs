//! The table of input kinds in docs/inputs.md: genome length, active genes, and the scale of
//! each kind's features (mean |c|) and the retained energy ρ on the pose histories of a gait.
//!
//!     cargo run --release -p scope --example input_table                       # the tripod
//!     cargo run --release -p scope --example input_table -- docs/results/default-physics/best-scope.json
//!
//! The gait runs 20 continuous-mode trials (100 control cycles); the features are computed on
//! the last 50 cycles' histories, when the 50-frame history holds no padding. PCA is fitted on
//! all 100 histories (a run fits it on its first batch's 500). ρ = ‖c‖² / ‖X‖² for the orthonormal kinds (DCT, Haar), where it is
//! the share of X's energy the features keep.

use scope::config::{Config, Layout, Method};
use scope::evolve::BestGenome;
use scope::inputs::{self, Dims};
use scope_sim::{Controller, PoseHistory, Simulator, tripod_gait};

/// Records every history the controller sees, then delegates.
struct Recorder<'a> {
    inner: &'a mut dyn Controller,
    seen: Vec<Vec<f64>>,
}

impl Controller for Recorder<'_> {
    fn gait_params(&mut self, h: &PoseHistory, out: &mut [f64]) {
        self.seen.push(h.as_slice().to_vec());
        self.inner.gait_params(h, out);
    }
}

fn arm(name: &str, base: &Config) -> anyhow::Result<Config> {
    let mut c = base.clone();
    let method = |m: &str| Method::parse(m);
    match name {
        "channel-major" => c.compression.layout = Layout::ChannelMajor,
        "energy-0.9" => {
            let (k2, _) = scope::setup::energy_k2(&c, 0.9)?;
            c.compression.k2 = k2;
        }
        "raw-mean" => {
            c.run.method = method("raw")?;
            c.policy.raw_reduction = scope::config::RawReduction::Mean;
        }
        "weight-dct" => {
            c.run.method = method("weight-dct")?;
            c.policy.raw_reduction = scope::config::RawReduction::Mean;
        }
        other => c.run.method = method(other)?,
    }
    Ok(c)
}

fn main() -> anyhow::Result<()> {
    let base = Config::default();
    let genome = std::env::args().nth(1);
    let mut sim = Simulator::new(&base.sim)?;
    let robot = sim.robot().clone();
    let mut tripod = tripod_gait();
    let mut policy;
    let inner: &mut dyn Controller = match &genome {
        Some(p) => {
            policy = BestGenome::read(std::path::Path::new(p))?.policy_for(&robot)?;
            &mut policy
        }
        None => &mut tripod,
    };
    let mut rec = Recorder {
        inner,
        seen: Vec::new(),
    };
    for _ in 0..20 {
        sim.run_trial(&mut rec);
    }
    let hist = &rec.seen[rec.seen.len() - 50..];
    let dims = Dims::of(&base, &robot);
    println!(
        "source: {}; {} histories of {} x {}",
        genome.as_deref().unwrap_or("tripod gait"),
        hist.len(),
        dims.rows,
        dims.cols()
    );
    println!("| kind | features | genes | active genes | mean abs c | rho |");
    println!("|---|---|---|---|---|---|");
    let kinds = [
        "scope",
        "raw",
        "raw-mean",
        "channel-major",
        "dct3",
        "open-loop",
        "noise-inputs",
        "random-projection",
        "pca",
        "haar",
        "weight-dct",
        "energy-0.9",
        "conv",
    ];
    for k in kinds {
        let cfg = arm(k, &base)?;
        let mut enc = inputs::build(&cfg, dims)?;
        let size = scope::RunSetup::resolve(&cfg)?.size;
        let mut x = vec![0.0; dims.len()];
        let mut out = vec![0.0; enc.len()];
        if cfg.run.method == Method::Pca {
            for h in &rec.seen {
                dims.permute(cfg.compression.layout, h, &mut x);
                enc.encode(&x, &mut out);
            }
            enc.end_batch()?;
        }
        let (mut sum_abs, mut n, mut e_c, mut e_x) = (0.0, 0usize, 0.0, 0.0);
        for h in hist {
            dims.permute(cfg.compression.layout, h, &mut x);
            enc.encode(&x, &mut out);
            sum_abs += out.iter().map(|v| v.abs()).sum::<f64>();
            n += out.len();
            e_c += out.iter().map(|v| v * v).sum::<f64>();
            e_x += x.iter().map(|v| v * v).sum::<f64>();
        }
        let orthonormal = matches!(
            cfg.run.method,
            Method::Scope | Method::Conv | Method::Dct3 | Method::Haar | Method::Raw
        ) && k != "weight-dct";
        let rho = if orthonormal && e_x > 0.0 {
            format!("{:.4}", e_c / e_x)
        } else {
            "–".into()
        };
        let mean = if n > 0 {
            format!("{:.3}", sum_abs / n as f64)
        } else {
            "–".into()
        };
        println!(
            "| {k} | {} | {} | {} | {mean} | {rho} |",
            enc.len(),
            size.genes,
            size.active_genes
        );
    }
    Ok(())
}
