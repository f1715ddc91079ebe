//! `quadsim campaign FILE [--out DIR] [--jobs N] [--shard I/N] [--shards N] [--resume]
//! [--dry-run]` and `quadsim campaign merge DIR... [--out DIR]`: the clap arguments and the
//! functions that run them (the binary only parses and maps errors to exit codes: 2 for
//! input errors, see [`CampaignError::is_input_error`]).

use std::path::PathBuf;

use super::execute::{ExecOptions, ExecSummary, execute};
use super::expand::Plan;
use super::flight::from_registry;
use super::merge::{MergeOutput, merge};
use super::{CampaignError, Shard, spec};
use crate::session::Session;

/// `quadsim campaign ...`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignCommand {
    /// `merge`.
    #[command(subcommand)]
    pub command: Option<CampaignSubcommand>,
    /// Running a campaign.
    #[command(flatten)]
    pub run: CampaignArgs,
}

/// Subcommands of `quadsim campaign`.
#[derive(Debug, clap::Subcommand)]
pub enum CampaignSubcommand {
    /// Merge result folders (shards) into results.csv, results.parquet and report.md.
    Merge(MergeArgs),
}

/// Arguments of `quadsim campaign FILE`.
#[derive(Debug, Clone, clap::Args)]
pub struct CampaignArgs {
    /// Campaign file (TOML).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// Output folder (default: `renders/campaigns/<campaign name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (0-based), e.g. 0/4 (default: SLURM_ARRAY_TASK_ID and
    /// SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX, else every run).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Shard count for a bare JOB_COMPLETION_INDEX (default: the campaign's `shards`).
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
    /// Skip runs that already have a result in the output folder.
    #[arg(long)]
    pub resume: bool,
    /// Print the expanded runs (of this shard) and exit.
    #[arg(long)]
    pub dry_run: bool,
    /// No progress display (the summary lines are still printed).
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `quadsim campaign merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// Result folders of one campaign (one per shard, or one shared folder).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the table and the report (default: the first folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// What `quadsim campaign FILE` did.
#[derive(Debug)]
pub enum CampaignOutcome {
    /// `--dry-run`: the table that was printed, and the run count.
    DryRun(u64),
    /// The runs were flown; when the folder then held every run, it was merged.
    Ran(ExecSummary, Option<Box<MergeOutput>>),
}

/// The expanded runs of `shard` as a tab-separated table (header first).
pub fn dry_run_table(plan: &Plan, shard: Shard) -> String {
    let c = &plan.campaign;
    let mut s = String::from("run\tcase\tcontroller\tseed");
    for a in &c.axes {
        s.push('\t');
        s.push_str(&a.key);
    }
    s.push('\n');
    for id in (0..plan.len()).filter(|&i| shard.owns(i)) {
        let r = plan.run(id);
        s.push_str(&format!(
            "{}\t{}\t{}\t{}",
            r.id, r.case, c.controllers[r.controller], r.seed
        ));
        for v in &r.values {
            s.push('\t');
            s.push_str(&v.to_string());
        }
        s.push('\n');
    }
    s
}

/// Runs `quadsim campaign FILE` (printing the dry-run table or a summary to stdout) with the
/// controllers of `session`.
pub fn run_campaign(session: &Session<'_>, args: &CampaignArgs) -> Result<CampaignOutcome, CampaignError> {
    let file = args
        .file
        .as_ref()
        .ok_or_else(|| CampaignError::Usage("quadsim campaign: name a campaign file".into()))?;
    let plan = Plan::new(spec::load(file, session.registry)?);
    let shard = Shard::resolve(args.shard, args.shards.or(plan.campaign.shards), |k| {
        std::env::var(k).ok()
    })?;
    if args.dry_run {
        let table = dry_run_table(&plan, shard);
        out!("{table}");
        let n = (0..plan.len()).filter(|&i| shard.owns(i)).count() as u64;
        eprintln!(
            "campaign {}: {} runs ({} cases x {} controllers), {n} in shard {shard}",
            plan.campaign.name,
            plan.len(),
            plan.cases(),
            plan.campaign.controllers.len()
        );
        return Ok(CampaignOutcome::DryRun(n));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("renders/campaigns").join(&plan.campaign.name));
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let summary = execute(
        &plan,
        &ExecOptions {
            out: out.clone(),
            jobs,
            shard,
            resume: args.resume,
            progress: !args.quiet,
            factory: &from_registry(session.registry),
            cancel: session.cancel,
        },
    )?;
    if summary.interrupted {
        let by = session
            .cancel_signal
            .and_then(|s| crate::session::signal_name(s.load(std::sync::atomic::Ordering::SeqCst)))
            .map_or(String::new(), |s| format!(" by {s}"));
        let finished = summary.skipped + summary.ran;
        return Err(CampaignError::Interrupted(format!(
            "campaign {} interrupted{by}: {finished} of the {} runs of shard {shard} are finished in {} (the runs in flight \
             were dropped); to go on: quadsim campaign {} --out {} --resume{}",
            plan.campaign.name,
            summary.owned,
            out.display(),
            file.display(),
            out.display(),
            args.shard.map_or(String::new(), |s| format!(" --shard {s}")),
        )));
    }
    outln!(
        "campaign {}: shard {shard}: {} runs flown in {:.1} s ({:.0} runs/min; {} crashed, {} errors), {} skipped as finished; results in {}",
        plan.campaign.name,
        summary.ran,
        summary.wall_s,
        60.0 * summary.ran as f64 / summary.wall_s.max(1e-9),
        summary.crashed,
        summary.errors,
        summary.skipped,
        out.join("runs").display()
    );
    let merged = if summary.complete {
        let m = merge(std::slice::from_ref(&out), &out)?;
        print_merge(&m);
        Some(Box::new(m))
    } else {
        outln!(
            "not every run of the campaign is in {} yet: when all shards are done, run `quadsim campaign merge DIR...`",
            out.display()
        );
        None
    };
    Ok(CampaignOutcome::Ran(summary, merged))
}

fn print_merge(m: &MergeOutput) {
    outln!(
        "table: {} ({} runs{})",
        m.csv.display(),
        m.table.rows.len(),
        if m.table.missing() > 0 {
            format!(", {} missing", m.table.missing())
        } else {
            String::new()
        }
    );
    if let Some(p) = &m.parquet {
        outln!("table: {}", p.display());
    }
    outln!("report: {}", m.report.display());
}

/// Runs `quadsim campaign merge DIR...`.
pub fn run_merge(args: &MergeArgs) -> Result<MergeOutput, CampaignError> {
    let out = args
        .out
        .clone()
        .or_else(|| args.dirs.first().cloned())
        .ok_or_else(|| CampaignError::Usage("campaign merge: name at least one folder".into()))?;
    let m = merge(&args.dirs, &out)?;
    print_merge(&m);
    Ok(m)
}

/// Runs whichever of the two the command line asked for.
pub fn dispatch(session: &Session<'_>, cmd: &CampaignCommand) -> Result<(), CampaignError> {
    match &cmd.command {
        Some(CampaignSubcommand::Merge(m)) => run_merge(m).map(|_| ()),
        None => run_campaign(session, &cmd.run).map(|_| ()),
    }
}
