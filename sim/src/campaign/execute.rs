//! Runs a campaign (or one shard of it) on worker threads: one run per job, results written
//! atomically to `runs/r<id>.json`, so `resume` skips every finished run and a killed campaign
//! loses only the runs in flight. Progress: a bar with ETA on a terminal, else one status line
//! every 10 s (for batch logs).

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::expand::Plan;
use super::flight::{self, ControllerFactory};
use super::results::{self, CampaignInfo, RunResult};
use super::{CampaignError, Shard, write_atomic, write_error};

/// How to execute.
pub struct ExecOptions<'a> {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (>= 1).
    pub jobs: usize,
    /// The runs of this process.
    pub shard: Shard,
    /// Skip runs that already have a result (without it, finished runs of this shard in `out`
    /// are an error).
    pub resume: bool,
    /// Show progress on stderr.
    pub progress: bool,
    /// Builds each run's controller.
    pub factory: &'a ControllerFactory<'a>,
    /// Set to stop: no run is started after it, the runs in flight end (`interrupted`) and are
    /// not recorded (a `--resume` flies them again).
    pub cancel: Option<&'a AtomicBool>,
}

/// What an execution did.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecSummary {
    /// Runs of the whole campaign.
    pub total: u64,
    /// Runs of this shard.
    pub owned: u64,
    /// Runs of this shard found finished (resume).
    pub skipped: u64,
    /// Runs flown now.
    pub ran: u64,
    /// Of those, how many ended `crashed` and `error`.
    pub crashed: u64,
    /// Runs flown now that ended `error`.
    pub errors: u64,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// True when every run of the campaign has a result in `out` (ready to merge).
    pub complete: bool,
    /// True when [`ExecOptions::cancel`] stopped it before every pending run was flown.
    pub interrupted: bool,
}

/// The runs of `out/runs` that belong to `fingerprint` (ids).
pub fn finished(out: &Path, fingerprint: &str) -> Result<BTreeSet<u64>, CampaignError> {
    Ok(read_results(out)?
        .into_iter()
        .filter(|r| r.campaign == fingerprint)
        .map(|r| r.run)
        .collect())
}

/// Every readable result file in `out/runs` (temp files and unreadable files are skipped:
/// they are runs that were in flight when a process was killed).
pub fn read_results(out: &Path) -> Result<Vec<RunResult>, CampaignError> {
    let dir = out.join("runs");
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => return Err(CampaignError::Io { path: dir, source }),
    };
    let mut out = Vec::new();
    for e in entries {
        let path = e.map_err(|source| CampaignError::Io {
            path: dir.clone(),
            source,
        })?;
        let name = path.file_name().to_string_lossy().into_owned();
        if !(name.starts_with('r') && name.ends_with(".json")) {
            continue;
        }
        // A record is a small regular file; anything else there is not a record.
        let Ok(text) = crate::files::read_text(&path.path(), crate::limits::MAX_SUMMARY_BYTES) else {
            continue;
        };
        if let Ok(r) = serde_json::from_str::<RunResult>(&text) {
            out.push(r);
        }
    }
    out.sort_by_key(|r| r.run);
    Ok(out)
}

/// Writes `campaign.json` into `out`, or checks that the one there is this campaign's. A
/// folder is never taken over: a `campaign.json` that does not read as a campaign description
/// is refused (not replaced), and `--resume` into a folder that holds files but no
/// `campaign.json` is refused (it is not this campaign's). Nothing is written when refused.
fn claim_folder(out: &Path, info: &CampaignInfo, resume: bool) -> Result<(), CampaignError> {
    let path = out.join("campaign.json");
    let refuse = |reason: String| CampaignError::Folder {
        path: out.to_path_buf(),
        reason,
    };
    if std::fs::symlink_metadata(&path).is_ok() {
        let there = crate::files::read_text(&path, crate::limits::MAX_CAMPAIGN_JSON_BYTES)
            .map_err(|e| e.to_string())
            .and_then(|text| serde_json::from_str::<CampaignInfo>(&text).map_err(|e| e.to_string()))
            .map_err(|why| {
                refuse(format!(
                    "holds a campaign.json that is not a campaign description ({why}); it is left as it is: choose another --out"
                ))
            })?;
        if there.fingerprint != info.fingerprint {
            return Err(refuse(format!(
                "holds results of another campaign (`{}`, fingerprint {}; this one is {}); choose another --out",
                there.name, there.fingerprint, info.fingerprint
            )));
        }
    } else if resume && holds_foreign_files(out) {
        return Err(refuse(
            "has no campaign.json but holds other files: there is nothing of this campaign to resume; choose another --out"
                .into(),
        ));
    }
    std::fs::create_dir_all(out.join("runs")).map_err(write_error(out))?;
    let json = serde_json::to_string_pretty(info).map_err(|e| CampaignError::Data {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    write_atomic(&path, json.as_bytes())
}

/// True when `out` holds an entry other than what a campaign's shards write there (`runs/`,
/// `campaign.json` and the `.name.pid.tmp` files of atomic writes in flight, from a shard
/// starting at the same moment).
fn holds_foreign_files(out: &Path) -> bool {
    std::fs::read_dir(out).is_ok_and(|d| {
        d.flatten().any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            !(name == "runs" || name == "campaign.json" || (name.starts_with('.') && name.ends_with(".tmp")))
        })
    })
}

/// Executes the runs of `opts.shard` that are not finished yet.
pub fn execute(plan: &Plan, opts: &ExecOptions<'_>) -> Result<ExecSummary, CampaignError> {
    if opts.jobs == 0 {
        return Err(CampaignError::Usage("--jobs must be at least 1".into()));
    }
    let start = Instant::now();
    let info = CampaignInfo::of(plan);
    claim_folder(&opts.out, &info, opts.resume)?;
    let done = finished(&opts.out, &info.fingerprint)?;
    let owned: Vec<u64> = (0..plan.len()).filter(|&id| opts.shard.owns(id)).collect();
    let already = owned.iter().filter(|id| done.contains(id)).count() as u64;
    if already > 0 && !opts.resume {
        return Err(CampaignError::Folder {
            path: opts.out.clone(),
            reason: format!(
                "already holds {already} finished runs of this campaign (shard {}); add --resume to skip them, or choose another --out",
                opts.shard
            ),
        });
    }
    let pending: Vec<u64> = owned.iter().copied().filter(|id| !done.contains(id)).collect();
    let runs_dir = opts.out.join("runs");
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<Result<String, CampaignError>>();
    let workers = opts.jobs.min(pending.len().max(1));
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let mut counts = (0u64, 0u64, 0u64);
    let mut first_error = None;
    std::thread::scope(|s| {
        for _ in 0..workers {
            let tx = tx.clone();
            let (next, pending, runs_dir) = (&next, &pending, &runs_dir);
            s.spawn(move || {
                loop {
                    if cancelled() {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&id) = pending.get(i) else { break };
                    let result = flight::fly(plan, &plan.run(id), opts.factory, opts.cancel);
                    // A run cut short by the cancel is not a result: resume flies it again.
                    if result.status == results::status_name(crate::runner::Status::Interrupted) {
                        break;
                    }
                    let path = runs_dir.join(results::file_name(id));
                    let written = serde_json::to_vec(&result)
                        .map_err(|e| CampaignError::Data {
                            path: path.clone(),
                            reason: e.to_string(),
                        })
                        .and_then(|json| write_atomic(&path, &json))
                        .map(|()| result.status);
                    let failed = written.is_err();
                    if tx.send(written).is_err() || failed {
                        // Stop taking work: the folder cannot be written.
                        next.store(pending.len(), Ordering::Relaxed);
                    }
                }
            });
        }
        drop(tx);
        let mut shown = Progress::new(opts.progress, &plan.campaign.name, pending.len() as u64, already);
        loop {
            match rx.recv_timeout(Duration::from_millis(250)) {
                Ok(Ok(status)) => {
                    counts.0 += 1;
                    counts.1 += u64::from(status == "crashed");
                    counts.2 += u64::from(status == "error");
                    shown.update(counts.0, counts.2);
                }
                Ok(Err(e)) => {
                    first_error.get_or_insert(e);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => shown.update(counts.0, counts.2),
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
        shown.finish(counts.0, counts.2);
    });
    if let Some(e) = first_error {
        return Err(e);
    }
    let complete = finished(&opts.out, &info.fingerprint)?.len() as u64 == plan.len();
    Ok(ExecSummary {
        total: plan.len(),
        owned: owned.len() as u64,
        skipped: already,
        ran: counts.0,
        crashed: counts.1,
        errors: counts.2,
        wall_s: start.elapsed().as_secs_f64(),
        complete,
        interrupted: cancelled() && counts.0 < pending.len() as u64,
    })
}

/// The progress display: a bar on a terminal, plain lines every 10 s otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    label: String,
    total: u64,
    start: Instant,
    last_line: Instant,
}

impl Progress {
    fn new(on: bool, label: &str, total: u64, skipped: u64) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (on && terminal).then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} [{bar:40}] {pos}/{len} runs, {per_sec}, {elapsed_precise}, ETA {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message(label.to_string());
            b
        });
        if on {
            let resumed = if skipped > 0 {
                format!(" ({skipped} finished runs skipped)")
            } else {
                String::new()
            };
            eprintln!("campaign {label}: {total} runs to fly{resumed}");
        }
        let now = Instant::now();
        Self {
            bar,
            lines: on && !terminal,
            label: label.to_string(),
            total,
            start: now,
            last_line: now,
        }
    }

    fn line(&self, done: u64, errors: u64) {
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = done as f64 / elapsed.max(1e-9);
        let eta = if done > 0 {
            format!("{:.0} s", (self.total - done) as f64 / rate)
        } else {
            "?".to_string()
        };
        eprintln!(
            "campaign {}: {done}/{} runs ({:.0} %), {errors} errors, {:.1} runs/s, elapsed {elapsed:.0} s, ETA {eta}",
            self.label,
            self.total,
            100.0 * done as f64 / self.total.max(1) as f64,
            rate,
        );
    }

    fn update(&mut self, done: u64, errors: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        } else if self.lines && self.last_line.elapsed() >= Duration::from_secs(10) {
            self.last_line = Instant::now();
            self.line(done, errors);
        }
    }

    fn finish(&self, done: u64, errors: u64) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        if self.bar.is_some() || self.lines {
            self.line(done, errors);
        }
    }
}
