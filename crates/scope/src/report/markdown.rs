//! `report.md`: the [`Report`] as markdown a researcher can paste into a paper.

use std::fmt::Write;

use super::{Comparison, MethodReport, PAPER, PairTest, REPLAY_FILE, Report};
use crate::stats::{Method, Summary};

/// Fitness in metres, two decimals (the paper's precision).
fn m(x: f64) -> String {
    format!("{x:.2}")
}

/// A p-value: four decimals, or two significant digits in scientific notation below 0.001.
pub fn fmt_p(p: f64) -> String {
    if p >= 0.001 {
        format!("{p:.4}")
    } else {
        format!("{p:.1e}")
    }
}

/// U is a whole or half number.
fn fmt_u(u: f64) -> String {
    if u.fract() == 0.0 {
        format!("{u:.0}")
    } else {
        format!("{u:.1}")
    }
}

/// Romano et al. (2006) magnitude of Cliff's delta.
fn cliff_magnitude(d: f64) -> &'static str {
    match d.abs() {
        x if x < 0.147 => "negligible",
        x if x < 0.33 => "small",
        x if x < 0.474 => "medium",
        _ => "large",
    }
}

fn list<T: ToString>(xs: &[T]) -> String {
    if xs.is_empty() {
        "–".into()
    } else {
        xs.iter().map(T::to_string).collect::<Vec<_>>().join(", ")
    }
}

fn summary_row(name: &str, s: Option<&Summary>) -> String {
    match s {
        None => format!("| {name} | 0 | – | – | – | – | – |\n"),
        Some(s) => format!(
            "| {name} | {} | {} | {} | {} | {} ({}–{}) | {} |\n",
            s.n,
            m(s.mean),
            s.sd.map(m).unwrap_or_else(|| "–".into()),
            m(s.median),
            m(s.iqr),
            m(s.q1),
            m(s.q3),
            s.ci95
                .map(|[lo, hi]| format!("[{}, {}]", m(lo), m(hi)))
                .unwrap_or_else(|| "–".into()),
        ),
    }
}

fn method_text(t: &PairTest) -> &'static str {
    match t.mann_whitney.method {
        Method::Exact => "exact",
        _ => "normal approx.",
    }
}

fn comparison_section(out: &mut String, c: &Comparison, opts_seed: u64) {
    let (a, b) = (&c.a, &c.b);
    let _ = writeln!(out, "### {a} vs {b}\n");
    let _ = writeln!(out, "| | final generation | best so far |");
    let _ = writeln!(out, "|---|---|---|");
    let (f, s) = (&c.final_generation, &c.best_so_far);
    let row = |label: &str, g: &dyn Fn(&PairTest) -> String| {
        format!("| {label} | {} | {} |\n", g(f), g(s))
    };
    out.push_str(&row(
        &format!("Mann–Whitney U ({a} > {b}, one-sided)"),
        &|t| {
            format!(
                "U = {}, p = {} ({})",
                fmt_u(t.mann_whitney.u),
                fmt_p(t.mann_whitney.p),
                method_text(t)
            )
        },
    ));
    out.push_str(&row("Cliff's delta", &|t| {
        format!(
            "{:.3} ({})",
            t.cliffs_delta,
            cliff_magnitude(t.cliffs_delta)
        )
    }));
    out.push_str(&row("Vargha–Delaney A12", &|t| format!("{:.3}", t.a12)));
    out.push_str(&row("difference in means (m)", &|t| m(t.mean_diff)));
    out.push_str(&row("difference in medians, 95% bootstrap CI (m)", &|t| {
        format!(
            "{} [{}, {}]",
            m(t.median_diff.estimate),
            m(t.median_diff.lo),
            m(t.median_diff.hi)
        )
    }));
    out.push('\n');
    let mw = &f.mann_whitney;
    let how = |t: &PairTest| match t.mann_whitney.method {
        Method::Exact => "the exact null distribution of U",
        _ => "the normal approximation with tie correction and continuity correction",
    };
    let ties = |t: &PairTest| {
        if t.mann_whitney.ties {
            ", with ties"
        } else {
            ", no ties"
        }
    };
    let pvals = if f.mann_whitney.method == s.mann_whitney.method {
        format!(
            "p-values from {} (final generation{}; best so far{})",
            how(f),
            ties(f),
            ties(s)
        )
    } else {
        format!(
            "p-values from {} for the final generation{} and from {} for the best so far{}",
            how(f),
            ties(f),
            how(s),
            ties(s)
        )
    };
    let _ = writeln!(
        out,
        "One-sided Mann–Whitney U test, H₁: {a} is stochastically greater than {b} \
         (n₁ = {}, n₂ = {}; U is {a}'s statistic, U = n₁n₂ would mean every {a} run beats \
         every {b} run); {pvals}. Median-difference CIs: percentile bootstrap, {} resamples, \
         seed {opts_seed}.\n",
        mw.n1, mw.n2, f.median_diff.resamples,
    );
    if let Some(cc) = &c.curves {
        let _ = writeln!(
            out,
            "Sample efficiency over generations 0–{}: area under the mean curve {a} {:.1} vs \
             {b} {:.1} m·generations (ratio {:.3}; mean height {} vs {} m).",
            cc.generations,
            cc.auc_a,
            cc.auc_b,
            cc.auc_ratio,
            m(cc.auc_a / cc.generations.max(1) as f64),
            m(cc.auc_b / cc.generations.max(1) as f64),
        );
        out.push('\n');
        let over = |first: Option<usize>, good: Option<usize>| match (first, good) {
            (_, Some(0)) => format!("{a}'s mean curve is above {b}'s at every generation"),
            (Some(first), Some(g)) if first == g => format!(
                "{a}'s mean curve overtakes {b}'s at generation {g} and stays above to the end"
            ),
            (Some(first), Some(g)) => format!(
                "{a}'s mean curve is first above {b}'s at generation {first} and stays above \
                 from generation {g} to the end"
            ),
            (Some(first), None) => format!(
                "{a}'s mean curve is above {b}'s at times (first at generation {first}) but not \
                 at the last generation: it has not overtaken for good"
            ),
            (None, _) => format!("{a}'s mean curve never rises above {b}'s"),
        };
        let over = format!(
            "Overtaking (\"for good\" = above at every generation from then to generation {}): \
             on the mean curves smoothed with a centred {}-generation moving average, {}; on \
             the unsmoothed mean curves, {}.",
            cc.generations,
            cc.smoothing_window,
            over(cc.first_above_smoothed, cc.overtakes_at_smoothed),
            over(cc.first_above, cc.overtakes_at),
        );
        let _ = writeln!(out, "{over}\n");
    }
}

fn paper_section(out: &mut String, report: &Report) {
    let find = |n: &str| {
        report
            .methods
            .iter()
            .find(|m| m.name == n && m.curve.is_some())
    };
    let (ours_scope, ours_raw) = (find("scope"), find("raw"));
    let _ = writeln!(out, "## The paper's numbers beside ours\n");
    let _ = writeln!(
        out,
        "Paper: O'Connor et al. 2025, mean over {} runs × {} generations per method, recomputed \
         from the authors' raw logs (SCOPE-reference.md §6). Ours: the runs above. Mean of the \
         per-generation average fitness (m per 15 s trial):\n",
        PAPER.runs, PAPER.generations
    );
    let gens = PAPER.curve_generations;
    let _ = writeln!(
        out,
        "| generation | {} |",
        gens.map(|g| g.to_string()).join(" | ")
    );
    let _ = writeln!(out, "|---|{}", "---|".repeat(gens.len()));
    let ours = |mr: Option<&MethodReport>| -> String {
        gens.iter()
            .map(|&g| {
                mr.and_then(|r| r.curve.as_ref())
                    .and_then(|c| c.mean.get(g as usize))
                    .map(|&v| m(v))
                    .unwrap_or_else(|| "–".into())
            })
            .collect::<Vec<_>>()
            .join(" | ")
    };
    let paper = |ys: [f64; 8]| ys.map(m).join(" | ");
    let _ = writeln!(out, "| SCOPE (paper) | {} |", paper(PAPER.scope_curve));
    if ours_scope.is_some() {
        let _ = writeln!(out, "| scope (ours) | {} |", ours(ours_scope));
    }
    let _ = writeln!(
        out,
        "| baseline (paper) | {} |",
        paper(PAPER.baseline_curve)
    );
    if ours_raw.is_some() {
        let _ = writeln!(out, "| raw (ours) | {} |", ours(ours_raw));
    }
    out.push('\n');
    let _ = writeln!(
        out,
        "| final | SCOPE (paper) | scope (ours) | baseline (paper) | raw (ours) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    let fin = |n: &str, best: bool| -> String {
        report
            .methods
            .iter()
            .find(|x| x.name == n)
            .and_then(|x| {
                if best {
                    x.best_so_far.as_ref()
                } else {
                    x.final_generation.as_ref()
                }
            })
            .map(|s| match (best, s.sd) {
                (false, Some(sd)) => format!("{} (sd {}, n = {})", m(s.mean), m(sd), s.n),
                _ => format!("{} (n = {})", m(s.mean), s.n),
            })
            .unwrap_or_else(|| "–".into())
    };
    let _ = writeln!(
        out,
        "| final-generation mean | {} (sd {:.1}) | {} | {} (sd {:.1}) | {} |",
        m(PAPER.scope_final[0]),
        PAPER.scope_final[1],
        fin("scope", false),
        m(PAPER.baseline_final[0]),
        PAPER.baseline_final[1],
        fin("raw", false)
    );
    let _ = writeln!(
        out,
        "| mean best so far | {} | {} | {} | {} |",
        m(PAPER.scope_best),
        fin("scope", true),
        m(PAPER.baseline_best),
        fin("raw", true)
    );
    let _ = writeln!(
        out,
        "\nThe paper's final row is at generation {}; ours is at each run's last generation \
         ({}). Compare curves at equal generations, not final rows, when the run lengths \
         differ. The paper reports a one-sided Mann–Whitney U on the final best with p far \
         below 0.001.\n",
        PAPER.generations,
        list(
            &report
                .methods
                .iter()
                .flat_map(|x| x.generations.iter().copied())
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect::<Vec<_>>()
        )
    );
}

/// Renders `report.md`. `image`: the curve plot to embed (`curves.png`, or `curves.svg` if the
/// PNG could not be drawn), `None` if there is no curve.
pub fn render_markdown(report: &Report, image: Option<&str>) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# SCOPE experiment report\n");
    let _ = writeln!(
        out,
        "Run tree `{}`, written by scope {}. Fitness = ground-plane distance covered in one \
         trial (m; the runs' `sim.trial_steps`, 15 s in the paper's protocol). Final-generation \
         fitness of a run = mean of its last generation's evaluations (the SSGA's two children, \
         an ES's λ samples, a map's last batch); best so far = its best evaluation.\n",
        report.dir, report.version
    );

    let _ = writeln!(out, "## Runs\n");
    let _ = writeln!(
        out,
        "| method | runs used | runs skipped | parameters per chromosome | generations | mean wall time per run (s) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for x in &report.methods {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} |",
            x.name,
            x.runs,
            x.skipped,
            list(&x.genome_len),
            list(&x.generations),
            x.wall_s_mean
                .map(|w| format!("{w:.0}"))
                .unwrap_or_else(|| "–".into())
        );
    }
    out.push('\n');
    if !report.skipped.is_empty() {
        let _ = writeln!(out, "Skipped runs ({}):\n", report.skipped.len());
        for s in &report.skipped {
            let _ = writeln!(out, "- `{}`: {}", s.path, s.reason);
        }
        out.push('\n');
    }
    if !report.warnings.is_empty() {
        let _ = writeln!(out, "Warnings:\n");
        for w in &report.warnings {
            let _ = writeln!(out, "- {w}");
        }
        out.push('\n');
    }

    let header = "| method | n | mean | sd | median | IQR (q1–q3) | 95% CI of the mean |\n|---|---|---|---|---|---|---|\n";
    let _ = writeln!(out, "## Final-generation fitness (m)\n");
    out.push_str(header);
    for x in &report.methods {
        out.push_str(&summary_row(&x.name, x.final_generation.as_ref()));
    }
    let _ = writeln!(out, "\n## Best-so-far fitness (m)\n");
    out.push_str(header);
    for x in &report.methods {
        out.push_str(&summary_row(&x.name, x.best_so_far.as_ref()));
    }
    let _ = writeln!(
        out,
        "\nsd with n − 1; quartiles by linear interpolation (numpy's default); CI of the mean \
         from Student's t with n − 1 degrees of freedom.\n"
    );

    if !report.comparisons.is_empty() {
        let _ = writeln!(out, "## Comparisons\n");
        for c in &report.comparisons {
            comparison_section(&mut out, c, report.options.seed);
        }
    }

    let _ = writeln!(out, "## Fitness curves\n");
    if let Some(image) = image {
        let _ = writeln!(out, "![Fitness curves]({image})\n");
        let _ = writeln!(
            out,
            "Mean over runs of the per-generation average fitness (generation 0: the initial \
             population; generation g ≥ 1: its evaluations, the SSGA's two children); shaded: 95% \
             CI of that mean across runs{}. Vector version: [curves.svg](curves.svg).\n",
            if report.options.paper_overlay {
                "; dashed: the paper's mean curves over 500 runs (SCOPE-reference.md §6)"
            } else {
                ""
            }
        );
    } else {
        let _ = writeln!(out, "No plot (see the warnings above).\n");
    }
    let _ = writeln!(
        out,
        "| method | generations | area under the mean curve (m·generations) | mean height (m) |"
    );
    let _ = writeln!(out, "|---|---|---|---|");
    for x in &report.methods {
        if let Some(c) = &x.curve {
            let _ = writeln!(
                out,
                "| {} | 0–{} | {:.1} | {} |",
                x.name,
                c.generations,
                c.auc,
                m(c.auc / c.generations.max(1) as f64)
            );
        }
    }
    out.push('\n');

    // The paper's table compares its two arms; beside arms of another study (another robot,
    // another ground) it would invite a comparison that does not exist.
    if report
        .methods
        .iter()
        .any(|x| x.name == "scope" || x.name == "raw")
    {
        paper_section(&mut out, report);
    }

    let _ = writeln!(out, "## Best genomes\n");
    let _ = writeln!(
        out,
        "| method | best run | best fitness (m) | genome | replay |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for x in &report.methods {
        if let Some(b) = &x.best_run {
            let replay = match &b.replay {
                Some(link) => format!("[{REPLAY_FILE}]({link})"),
                None => format!("not rendered: `{}`", b.replay_command),
            };
            let _ = writeln!(
                out,
                "| {} | run-{} | {} | [{}]({}) | {} |",
                x.name,
                b.index,
                m(b.best_so_far),
                b.genome,
                b.genome,
                replay
            );
        }
    }
    let _ = writeln!(
        out,
        "\nAll numbers are also in [stats.json](stats.json), with the per-run values.\n"
    );
    out
}
