//! `siana evaluate`: an analysis JSON against a reference.

use std::io::Write;

use siana_cli::reference::{load_reference, reference_format};
use siana_lab::eval::{
    bland_altman_svg, evaluate, render_text, AnalysisJson, EvalError, EvaluationSettings,
};

use super::write_file;
use crate::cli::{EvaluateArgs, ReferenceFormatArg};
use crate::error::UsageError;

fn usage(e: EvalError) -> UsageError {
    UsageError(e.to_string())
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let analysis = AnalysisJson::from_path(&args.analysis).map_err(usage)?;
    let format = reference_format(&args.reference, args.reference_format)?;
    if args.left_reference.is_some() && format != ReferenceFormatArg::Gaitmap {
        return Err(UsageError(
            "--left-reference is the other foot's gaitmap reference; it applies to --reference-format gaitmap only".into(),
        )
        .into());
    }
    let reference = load_reference(&args.reference, format, args.left_reference.as_deref())?;
    let settings = EvaluationSettings {
        event_tolerance_s: args.tolerance_s,
        ..EvaluationSettings::default()
    };
    let evaluation = evaluate(&analysis, &reference, &settings).map_err(usage)?;
    if let Some(p) = &args.json {
        let mut bytes = serde_json::to_vec_pretty(&evaluation)?;
        bytes.push(b'\n');
        write_file(p, &bytes)?;
    }
    if let Some(dir) = &args.plots {
        let z = settings.loa_multiplier;
        let events = evaluation.events.iter().filter_map(|e| {
            bland_altman_svg(&e.paired_values(), z, e.event.symbol(), "s")
                .map(|svg| (e.event.key(), svg))
        });
        let metrics = evaluation.strides.metrics.iter().filter_map(|m| {
            bland_altman_svg(&m.pairs, z, m.metric.key(), &m.unit).map(|svg| (m.metric.key(), svg))
        });
        let plots: Vec<(&str, String)> = events.chain(metrics).collect();
        std::fs::create_dir_all(dir).map_err(|e| {
            UsageError(format!(
                "{}: cannot create the plot directory: {e}",
                dir.display()
            ))
        })?;
        for (key, svg) in &plots {
            write_file(&dir.join(format!("bland-altman-{key}.svg")), svg.as_bytes())?;
        }
        eprintln!(
            "{} Bland–Altman plots in {}{}",
            plots.len(),
            dir.display(),
            if plots.is_empty() {
                " (a plot needs at least two matched pairs with exact reference values)"
            } else {
                ""
            }
        );
    }
    let mut out = std::io::stdout().lock();
    out.write_all(render_text(&evaluation).as_bytes())?;
    out.flush()?;
    Ok(())
}
