//! `clutchsim optimize`: a multi-objective, tolerance-robust design search over any numeric
//! scene keys, judged by any numbers of the run summary ([`crate::optimize`]).

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::atomic::Ordering;

use clap::Args;
use rayon::prelude::*;

use super::out::outln;
use super::{Interrupted, SetArgs, UsageError};
use crate::optimize::{self, Evaluated, Outcome, Rng, Settings};
use crate::report::RunReport;
use crate::scene::Scenario;
use crate::sim::{self, NullSink};
use crate::summary_paths::{self, at_path, known_paths};

/// `clutchsim optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Scene whose design to search.
    #[arg(value_name = "SCENE.toml")]
    pub scene: PathBuf,
    /// A numeric scene key and its search range (repeatable): clutch.shoe_mass_kg=0.05:0.2.
    #[arg(long = "param", value_name = "KEY=LO:HI", required = true)]
    pub params: Vec<String>,
    /// A number of the run summary to minimise, by its dotted --summary-json path
    /// (repeatable): cycle.clutch_heat_j, shifts.lock_up_accel_step_m_s2.max_abs.
    #[arg(long, value_name = "PATH")]
    pub minimize: Vec<String>,
    /// A number of the run summary to maximise (repeatable): wear.life_km. Objectives are
    /// ordered --minimize first, then --maximize.
    #[arg(long, value_name = "PATH")]
    pub maximize: Vec<String>,
    /// A requirement on a summary number (repeatable): "cycle.lock_ups>=1",
    /// "thermal.drum_peak_c<=250" (>=, <=, >, <, ==); a design that fails one is infeasible.
    #[arg(long, value_name = "PATH>=V")]
    pub require: Vec<String>,
    /// A toleranced key and its ± share (repeatable): clutch.spring_preload_n=10%. Each design
    /// is judged over --samples variants drawn uniformly within the tolerances.
    #[arg(long, value_name = "KEY=P%")]
    pub tolerance: Vec<String>,
    /// Toleranced variants per design (the same draws for every design).
    #[arg(long, default_value_t = 16)]
    pub samples: usize,
    /// With tolerances: an objective is this quantile of its samples (the bad side: the upper
    /// one of a minimised number, the lower one of a maximised), and a requirement must hold
    /// for at least this share of them.
    #[arg(long, default_value_t = 0.9)]
    pub quantile: f64,
    /// Designs to evaluate in all.
    #[arg(long, default_value_t = 600)]
    pub budget: usize,
    /// Designs per generation.
    #[arg(long, default_value_t = 40)]
    pub population: usize,
    /// Random seed (the same seed and thread count give the same files).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Configuration to search in [default: the scene's].
    #[arg(long, value_name = "A|B")]
    pub config: Option<String>,
    /// The front as CSV: one row per design.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Also a recording of the search: the front in objective and parameter space and the
    /// hypervolume over evaluations.
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Write the front's knee design as a scene file that `check` and `run` accept.
    #[arg(long, value_name = "FILE.toml")]
    pub best_scene: Option<PathBuf>,
    /// Print the result as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// No progress bar or summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Scene overrides, applied to every design.
    #[command(flatten)]
    pub set: SetArgs,
}

/// A searched key and its range.
#[derive(Debug, Clone)]
struct Param {
    key: String,
    lo: f64,
    hi: f64,
}

/// A comparison of a requirement.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Ge,
    Le,
    Gt,
    Lt,
    Eq,
}

impl Op {
    fn holds(self, v: f64, bound: f64) -> bool {
        match self {
            Op::Ge => v >= bound,
            Op::Le => v <= bound,
            Op::Gt => v > bound,
            Op::Lt => v < bound,
            Op::Eq => v == bound,
        }
    }

    fn text(self) -> &'static str {
        match self {
            Op::Ge => ">=",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Lt => "<",
            Op::Eq => "==",
        }
    }
}

/// A requirement: `path op bound`.
#[derive(Debug, Clone)]
struct Requirement {
    path: String,
    op: Op,
    bound: f64,
}

/// An objective: a summary path, minimised or maximised.
#[derive(Debug, Clone)]
struct Objective {
    path: String,
    maximize: bool,
}

/// A toleranced key: its ± share, and its value when it is not searched.
#[derive(Debug, Clone)]
struct Tolerance {
    key: String,
    share: f64,
    fixed: Option<f64>,
}

/// Everything an evaluation needs, fixed for the search.
struct Problem {
    path: PathBuf,
    source: String,
    base: Vec<String>,
    params: Vec<Param>,
    objectives: Vec<Objective>,
    requirements: Vec<Requirement>,
    tolerances: Vec<Tolerance>,
    /// Common random numbers: per sample, per tolerance, a draw in [−1, 1].
    draws: Vec<Vec<f64>>,
    quantile: f64,
}

/// What one design gave: the reported objectives (in their own sense), the values of every
/// objective and requirement path at the nominal design, and the outcome for the search.
#[derive(Debug, Clone)]
struct DesignResult {
    outcome: Outcome,
    reported: Vec<f64>,
    nominal: Vec<f64>,
}

fn usage(m: String) -> anyhow::Error {
    UsageError(m).into()
}

fn parse_param(text: &str) -> anyhow::Result<Param> {
    let bad = || {
        usage(format!(
            "--param {text:?}: expected KEY=LO:HI with LO < HI, e.g. clutch.shoe_mass_kg=0.05:0.2"
        ))
    };
    let (key, range) = text.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) || key.trim().is_empty() {
        return Err(bad());
    }
    Ok(Param {
        key: key.trim().to_string(),
        lo,
        hi,
    })
}

fn parse_requirement(text: &str) -> anyhow::Result<Requirement> {
    for (sym, op) in [
        (">=", Op::Ge),
        ("<=", Op::Le),
        ("==", Op::Eq),
        (">", Op::Gt),
        ("<", Op::Lt),
    ] {
        if let Some((path, bound)) = text.split_once(sym) {
            let bound: f64 = bound.trim().parse().map_err(|_| {
                usage(format!(
                    "--require {text:?}: {:?} is not a number",
                    bound.trim()
                ))
            })?;
            if path.trim().is_empty() || !bound.is_finite() {
                break;
            }
            return Ok(Requirement {
                path: path.trim().to_string(),
                op,
                bound,
            });
        }
    }
    Err(usage(format!(
        "--require {text:?}: expected PATH OP NUMBER with OP one of >=, <=, >, <, ==, e.g. \"cycle.lock_ups>=1\""
    )))
}

fn parse_tolerance(text: &str) -> anyhow::Result<(String, f64)> {
    let bad = || {
        usage(format!(
            "--tolerance {text:?}: expected KEY=P% with 0 <= P < 100, e.g. clutch.spring_preload_n=10%"
        ))
    };
    let (key, p) = text.split_once('=').ok_or_else(bad)?;
    let p: f64 = p
        .trim()
        .strip_suffix('%')
        .ok_or_else(bad)?
        .trim()
        .parse()
        .map_err(|_| bad())?;
    if !(0.0..100.0).contains(&p) || key.trim().is_empty() {
        return Err(bad());
    }
    Ok((key.trim().to_string(), p / 100.0))
}

/// The value of `key` in the scene as given (the last --set, else the file), for a toleranced
/// key that is not searched.
fn scene_value(source: &str, set: &[String], key: &str) -> Option<f64> {
    for s in set.iter().rev() {
        if let Some((k, v)) = s.split_once('=')
            && k.trim() == key
        {
            return v.trim().parse().ok();
        }
    }
    let table: toml::Table = source.parse().ok()?;
    let mut cur = &toml::Value::Table(table);
    for part in key.split('.') {
        cur = match cur {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    match cur {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl Problem {
    fn overrides(&self, x: &[f64], sample: Option<usize>) -> Vec<String> {
        let mut set = self.base.clone();
        for (p, v) in self.params.iter().zip(x) {
            let mut v = *v;
            if let Some(s) = sample
                && let Some((t, draw)) = self
                    .tolerances
                    .iter()
                    .zip(&self.draws[s])
                    .find(|(t, _)| t.key == p.key)
            {
                v *= 1.0 + t.share * draw;
            }
            set.push(format!("{}={v}", p.key));
        }
        if let Some(s) = sample {
            for (t, draw) in self.tolerances.iter().zip(&self.draws[s]) {
                if let Some(v) = t.fixed {
                    set.push(format!("{}={}", t.key, v * (1.0 + t.share * draw)));
                }
            }
        }
        set
    }

    /// The design's parameters from a point of the unit box.
    fn design(&self, u: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(u)
            .map(|(p, &u)| p.lo + (p.hi - p.lo) * u)
            .collect()
    }

    /// Runs one variant; its summary as JSON, or why it could not run.
    fn run(&self, set: &[String]) -> Result<serde_json::Value, String> {
        let sc = Scenario::parse(&self.path, &self.source, set)
            .map_err(|e| format!("the scene refuses it: {}", e.message))?;
        let s = sim::simulate(&sc.system, &sc.sim, &mut NullSink)
            .map_err(|e| format!("the run failed: {e}"))?;
        serde_json::to_value(RunReport::new(&sc, &s)).map_err(|e| e.to_string())
    }

    /// The paths whose values each design reports: objectives, then requirements not among
    /// them.
    fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.objectives.iter().map(|o| o.path.clone()).collect();
        for r in &self.requirements {
            if !c.contains(&r.path) {
                c.push(r.path.clone());
            }
        }
        c
    }

    fn evaluate(&self, x: &[f64]) -> DesignResult {
        let cols = self.columns();
        let infeasible = |reason: String| DesignResult {
            outcome: Outcome::Infeasible {
                violation: f64::MAX / 4.0,
                reason,
            },
            reported: vec![f64::NAN; self.objectives.len()],
            nominal: vec![f64::NAN; cols.len()],
        };
        let nominal = match self.run(&self.overrides(x, None)) {
            Ok(v) => v,
            Err(e) => return infeasible(e),
        };
        let nominal_values: Vec<f64> = cols
            .iter()
            .map(|p| at_path(&nominal, p).unwrap_or(f64::NAN))
            .collect();
        // Each variant's values of the columns (the nominal design alone without tolerances).
        let variants: Vec<Vec<f64>> = if self.tolerances.is_empty() {
            vec![nominal_values.clone()]
        } else {
            let mut out = Vec::with_capacity(self.draws.len());
            for s in 0..self.draws.len() {
                match self.run(&self.overrides(x, Some(s))) {
                    Ok(v) => out.push(
                        cols.iter()
                            .map(|p| at_path(&v, p).unwrap_or(f64::NAN))
                            .collect(),
                    ),
                    Err(e) => return infeasible(format!("sample {}: {e}", s + 1)),
                }
            }
            out
        };
        let robust = !self.tolerances.is_empty();
        let column = |p: &str| cols.iter().position(|c| c == p).unwrap_or(0);
        // Requirements: the share of variants that meet each must reach the quantile.
        let mut violation = 0.0;
        let mut reasons = Vec::new();
        for r in &self.requirements {
            let k = column(&r.path);
            let met = variants
                .iter()
                .filter(|v| !v[k].is_nan() && r.op.holds(v[k], r.bound))
                .count();
            let need = if robust {
                (self.quantile * variants.len() as f64 - 1e-9).ceil() as usize
            } else {
                1
            };
            if met < need.max(1) {
                let missing = variants.iter().filter(|v| v[k].is_nan()).count();
                let worst = variants
                    .iter()
                    .map(|v| (v[k] - r.bound).abs())
                    .filter(|d| d.is_finite())
                    .fold(0.0, f64::max);
                violation += (need.max(1) - met) as f64 + worst / r.bound.abs().max(1.0);
                reasons.push(if missing == variants.len() {
                    format!("{} {} {}: no value", r.path, r.op.text(), r.bound)
                } else {
                    format!("{} {} {}", r.path, r.op.text(), r.bound)
                });
            }
        }
        // Objectives: the bad-side quantile, made to minimise.
        let mut minimised = Vec::with_capacity(self.objectives.len());
        let mut reported = Vec::with_capacity(self.objectives.len());
        for o in &self.objectives {
            let k = column(&o.path);
            let values: Vec<f64> = variants.iter().map(|v| v[k]).collect();
            if values.iter().any(|v| v.is_nan()) {
                violation += 1.0;
                reasons.push(format!("{}: no value", o.path));
                reported.push(f64::NAN);
                minimised.push(f64::NAN);
                continue;
            }
            let q = if o.maximize {
                1.0 - self.quantile
            } else {
                self.quantile
            };
            let v = if robust {
                optimize::quantile(&values, q)
            } else {
                values[0]
            };
            reported.push(v);
            minimised.push(if o.maximize { -v } else { v });
        }
        DesignResult {
            outcome: if reasons.is_empty() {
                Outcome::Feasible(minimised)
            } else {
                Outcome::Infeasible {
                    violation,
                    reason: reasons.join("; "),
                }
            },
            reported,
            nominal: nominal_values,
        }
    }
}

/// The scene text of a design: the scene's table with every override set (dotted keys), a
/// relative trace path made absolute so the file runs from anywhere.
fn scene_text(problem: &Problem, set: &[String], header: &str) -> anyhow::Result<String> {
    let mut table: toml::Table = problem.source.parse()?;
    for s in set {
        let Some((key, value)) = s.split_once('=') else {
            continue;
        };
        let value: toml::Value = format!("v = {value}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|t| t.get("v").cloned())
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let parts: Vec<&str> = key.trim().split('.').collect();
        let mut cur = &mut table;
        for part in &parts[..parts.len() - 1] {
            cur = cur
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| anyhow::anyhow!("{key}: {part} is not a table"))?;
        }
        cur.insert(parts[parts.len() - 1].to_string(), value);
    }
    if let Some(toml::Value::Table(load)) = table.get_mut("load")
        && let Some(toml::Value::String(trace)) = load.get_mut("trace")
        && trace.ends_with(".csv")
        && std::path::Path::new(trace.as_str()).is_relative()
        && let Some(dir) = problem.path.parent()
    {
        let abs = std::fs::canonicalize(dir.join(trace.as_str()))?;
        *trace = abs.display().to_string();
    }
    Ok(format!("{header}{}", toml::to_string(&table)?))
}

/// The search problem of a command line, every flag checked (nothing run but the middle
/// design of the ranges, to check the summary paths).
/// The search's own numbers and the output's name.
fn check_settings(args: &OptimizeArgs) -> anyhow::Result<()> {
    if !(0.0..=1.0).contains(&args.quantile) {
        return Err(usage(format!(
            "--quantile {}: allowed 0 <= quantile <= 1",
            args.quantile
        )));
    }
    if args.samples == 0 || args.samples > 1000 {
        return Err(usage(format!(
            "--samples {}: allowed 1 <= samples <= 1000",
            args.samples
        )));
    }
    if args.budget < 4 || args.population < 4 {
        return Err(usage(format!(
            "--budget {} --population {}: allowed at least 4 each",
            args.budget, args.population
        )));
    }
    if args.out.extension().is_none_or(|e| e != "csv") {
        return Err(usage(format!(
            "--out {}: the front is written as FILE.csv",
            args.out.display()
        )));
    }
    Ok(())
}

/// The objectives' and requirements' paths must be numbers of the summary: checked on the
/// middle design of the ranges.
fn check_paths(problem: &Problem) -> anyhow::Result<()> {
    let middle = problem.design(&vec![0.5; problem.params.len()]);
    let nominal = problem
        .run(&problem.overrides(&middle, None))
        .map_err(|e| usage(format!("the middle design of the ranges: {e}")))?;
    let known = known_paths(&nominal);
    for o in &problem.objectives {
        let flag = if o.maximize {
            "--maximize"
        } else {
            "--minimize"
        };
        summary_paths::check(flag, &o.path, &known).map_err(usage)?;
    }
    for r in &problem.requirements {
        summary_paths::check("--require", &r.path, &known).map_err(usage)?;
    }
    Ok(())
}

fn build(args: &OptimizeArgs) -> anyhow::Result<Problem> {
    let params: Vec<Param> = args
        .params
        .iter()
        .map(|p| parse_param(p))
        .collect::<anyhow::Result<_>>()?;
    let mut seen = BTreeSet::new();
    for p in &params {
        if !seen.insert(&p.key) {
            return Err(usage(format!("--param {}: given twice", p.key)));
        }
    }
    let objectives: Vec<Objective> = args
        .minimize
        .iter()
        .map(|p| Objective {
            path: p.clone(),
            maximize: false,
        })
        .chain(args.maximize.iter().map(|p| Objective {
            path: p.clone(),
            maximize: true,
        }))
        .collect();
    if objectives.is_empty() {
        return Err(usage(
            "give at least one --minimize PATH or --maximize PATH".into(),
        ));
    }
    let requirements: Vec<Requirement> = args
        .require
        .iter()
        .map(|r| parse_requirement(r))
        .collect::<anyhow::Result<_>>()?;
    check_settings(args)?;
    let source = std::fs::read_to_string(&args.scene)
        .map_err(|e| usage(format!("{}: cannot read: {e}", args.scene.display())))?;
    let mut base = args.set.set.clone();
    if let Some(c) = &args.config {
        base.push(format!("gearbox.configuration=\"{}\"", c.trim()));
    }
    // Each range's ends must be values the scene accepts for its key.
    for p in &params {
        for v in [p.lo, p.hi] {
            let mut set = base.clone();
            set.push(format!("{}={v}", p.key));
            Scenario::parse(&args.scene, &source, &set).map_err(|e| {
                usage(format!(
                    "--param {}={}:{}: {v} is not accepted: {}",
                    p.key,
                    p.lo,
                    p.hi,
                    e.to_string().replace(" (set with --set)", "")
                ))
            })?;
        }
    }
    let mut tolerances = Vec::new();
    for t in &args.tolerance {
        let (key, share) = parse_tolerance(t)?;
        let fixed = if params.iter().any(|p| p.key == key) {
            None
        } else {
            Some(scene_value(&source, &base, &key).ok_or_else(|| {
                usage(format!(
                    "--tolerance {key}: not a number in {} or its --set; give it there (or search it with --param) to tolerance it",
                    args.scene.display()
                ))
            })?)
        };
        tolerances.push(Tolerance { key, share, fixed });
    }
    let mut rng = Rng::new(args.seed ^ 0xc0ff_ee00);
    let draws: Vec<Vec<f64>> = if tolerances.is_empty() {
        Vec::new()
    } else {
        (0..args.samples)
            .map(|_| tolerances.iter().map(|_| 2.0 * rng.unit() - 1.0).collect())
            .collect()
    };
    let problem = Problem {
        path: args.scene.clone(),
        source,
        base,
        params,
        objectives,
        requirements,
        tolerances,
        draws,
        quantile: args.quantile,
    };
    check_paths(&problem)?;
    Ok(problem)
}

/// What a search gave: every evaluated design, each one's result, and the hypervolume after
/// each generation (two objectives). `None` when interrupted.
type Searched = (Vec<Evaluated>, Vec<DesignResult>, Vec<(usize, f64)>);

fn run_search(problem: &Problem, args: &OptimizeArgs) -> anyhow::Result<Option<Searched>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    let cancel = super::cancel::flag();
    let bar = super::out::progress_bar(
        args.quiet,
        args.budget as u64,
        "{bar:40} {pos}/{len} designs, {per_sec}, eta {eta} {msg}",
    );
    let mut results: Vec<DesignResult> = Vec::new();
    let mut history: Vec<(usize, f64)> = Vec::new();
    let two = problem.objectives.len() == 2;
    let archive = optimize::search(
        problem.params.len(),
        Settings {
            population: args.population,
            budget: args.budget,
            seed: args.seed,
        },
        &mut |xs| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let designs: Vec<Vec<f64>> = xs.iter().map(|u| problem.design(u)).collect();
            let out: Vec<DesignResult> =
                pool.install(|| designs.par_iter().map(|x| problem.evaluate(x)).collect());
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            bar.inc(out.len() as u64);
            let outcomes = out.iter().map(|r| r.outcome.clone()).collect();
            results.extend(out);
            Some(outcomes)
        },
        &mut |archive| {
            let f = optimize::front(archive);
            if two {
                let hv = hypervolume(archive, &f);
                history.push((archive.len(), hv));
                bar.set_message(format!("front {}, hypervolume {hv:.4}", f.len()));
            } else {
                bar.set_message(format!("front {}", f.len()));
            }
        },
    );
    bar.finish_and_clear();
    Ok(archive.map(|a| (a, results, history)))
}

/// A finished search's results, for the report.
struct Outcomes<'a> {
    archive: &'a [Evaluated],
    results: &'a [DesignResult],
    designs: &'a [Vec<f64>],
    front: &'a [usize],
    knee: Option<usize>,
    history: &'a [(usize, f64)],
}

/// The report for a person: the front's size, the knee, why designs were infeasible, whether
/// the budget ran out.
fn print_result(
    args: &OptimizeArgs,
    problem: &Problem,
    o: &Outcomes,
    wall: f64,
) -> anyhow::Result<()> {
    let (archive, results, designs, front, knee, history) =
        (o.archive, o.results, o.designs, o.front, o.knee, o.history);
    let cols = problem.columns();
    let infeasible: Vec<&str> = archive
        .iter()
        .filter_map(|e| match &e.outcome {
            Outcome::Infeasible { reason, .. } => Some(reason.as_str()),
            Outcome::Feasible(_) => None,
        })
        .collect();
    outln!(
        "{}: a front of {} from {} evaluations in {wall:.1} s ({} infeasible)",
        args.scene.display(),
        super::plural(front.len() as u64, "design"),
        archive.len(),
        infeasible.len()
    );
    if let Some(k) = knee {
        let params: Vec<String> = problem
            .params
            .iter()
            .zip(&designs[k])
            .map(|(p, v)| format!("{} = {}", p.key, crate::units::fmt_num(*v)))
            .collect();
        let objs: Vec<String> = cols
            .iter()
            .take(problem.objectives.len())
            .zip(&results[k].reported)
            .map(|(c, v)| format!("{c} = {}", crate::units::fmt_num(*v)))
            .collect();
        outln!("knee: {} → {}", params.join(", "), objs.join(", "));
    }
    // Why designs were infeasible, most common first.
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for r in &infeasible {
        match counts.iter_mut().find(|(x, _)| x == r) {
            Some((_, n)) => *n += 1,
            None => counts.push((r, 1)),
        }
    }
    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
    for (reason, n) in counts.iter().take(5) {
        outln!("  infeasible: {n} × {reason}");
    }
    if let [.., (_, before), (_, last)] = history {
        outln!(
            "the budget of {} evaluations is spent; the last generation raised the hypervolume by {:.2} %",
            args.budget,
            100.0 * (last - before) / before.abs().max(1e-300)
        );
    } else {
        outln!("the budget of {} evaluations is spent", args.budget);
    }
    Ok(())
}

/// The front as CSV: parameters, objectives (in their own sense), the required numbers; with
/// tolerances each objective's quantile and then its nominal value.
fn front_csv(
    problem: &Problem,
    front: &[usize],
    designs: &[Vec<f64>],
    results: &[DesignResult],
) -> String {
    let cols = problem.columns();
    let robust = !problem.tolerances.is_empty();
    let n_obj = problem.objectives.len();
    let mut header: Vec<String> = problem.params.iter().map(|p| p.key.clone()).collect();
    for (k, c) in cols.iter().enumerate() {
        header.push(c.clone());
        if robust && k < n_obj {
            header.push(format!("{c}.nominal"));
        }
    }
    let mut csv = header.join(",") + "\n";
    for &i in front {
        let r = &results[i];
        let mut row: Vec<String> = designs[i].iter().map(|v| v.to_string()).collect();
        for k in 0..cols.len() {
            if k < n_obj {
                row.push(r.reported[k].to_string());
                if robust {
                    row.push(r.nominal[k].to_string());
                }
            } else {
                row.push(r.nominal[k].to_string());
            }
        }
        csv += &(row.join(",") + "\n");
    }
    csv
}

/// The knee's scene file: the scene with the knee's design set, headed by how it was found,
/// validated before anything is written.
fn best_scene(
    args: &OptimizeArgs,
    problem: &Problem,
    o: &Outcomes,
) -> anyhow::Result<Option<(PathBuf, String)>> {
    let cols = problem.columns();
    match (&args.best_scene, o.knee) {
        (Some(path), Some(k)) => {
            let set = problem.overrides(&o.designs[k], None);
            let header = format!(
                "# The knee of the front of `clutchsim optimize {}` ({}), seed {}.\n# Its objectives: {}.\n",
                args.scene.display(),
                problem
                    .objectives
                    .iter()
                    .map(|o| format!(
                        "{} {}",
                        if o.maximize { "maximize" } else { "minimize" },
                        o.path
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                args.seed,
                cols.iter()
                    .zip(&o.results[k].reported)
                    .map(|(c, v)| format!("{c} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let text = scene_text(problem, &set, &header)?;
            Scenario::parse(path, &text, &[])
                .map_err(|e| anyhow::anyhow!("the knee's scene does not validate: {e}"))?;
            Ok(Some((path.clone(), text)))
        }
        (Some(_), None) => Err(usage(
            "--best-scene: no feasible design, so no knee to write".into(),
        )),
        _ => Ok(None),
    }
}

/// The search recording, with the knee's own run in the same file (drawn as `run --save`
/// draws a run).
fn save_search(
    rrd: &std::path::Path,
    args: &OptimizeArgs,
    problem: &Problem,
    o: &Outcomes,
) -> anyhow::Result<()> {
    use crate::viz::front_rec::{KNEE_PREFIX, KneeRun};
    let knee_scene = o
        .knee
        .map(|k| {
            Scenario::parse(
                &problem.path,
                &problem.source,
                &problem.overrides(&o.designs[k], None),
            )
        })
        .transpose()?;
    let knee_log = |rec: &rerun::RecordingStream| -> anyhow::Result<KneeRun> {
        let sc = knee_scene
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no knee to run"))?;
        let (summary, y_ranges) = super::run_cmd::stream_under(rec, sc, KNEE_PREFIX)?;
        Ok(KneeRun {
            end_time: summary.end_time,
            y_ranges,
        })
    };
    crate::viz::front_rec::save(
        rrd,
        &crate::viz::front_rec::FrontData {
            title: format!("optimize {}", args.scene.display()),
            param_names: problem.params.iter().map(|p| p.key.clone()).collect(),
            objective_names: problem.objectives.iter().map(|o| o.path.clone()).collect(),
            designs: o.designs.to_vec(),
            objectives: o.results.iter().map(|r| r.reported.clone()).collect(),
            feasible: o
                .archive
                .iter()
                .map(|e| matches!(e.outcome, Outcome::Feasible(_)))
                .collect(),
            front: o.front.to_vec(),
            knee: o.knee,
            hypervolume: settled_history(o.archive, o.history),
        },
        knee_scene
            .as_ref()
            .map(|_| &knee_log as &crate::viz::front_rec::LogKnee<'_>),
    )
}

/// The result as JSON: the front's rows by parameter key and summary path, the knee's row,
/// the counts and the hypervolume.
fn front_json(problem: &Problem, o: &Outcomes, infeasible: usize) -> serde_json::Value {
    let cols = problem.columns();
    let rows: Vec<serde_json::Value> = o
        .front
        .iter()
        .map(|&i| {
            let mut m = serde_json::Map::new();
            for (p, v) in problem.params.iter().zip(&o.designs[i]) {
                m.insert(p.key.clone(), (*v).into());
            }
            for (k, c) in cols.iter().enumerate() {
                let v = if k < problem.objectives.len() {
                    o.results[i].reported[k]
                } else {
                    o.results[i].nominal[k]
                };
                m.insert(c.clone(), v.into());
            }
            serde_json::Value::Object(m)
        })
        .collect();
    serde_json::json!({
        "front": rows,
        "knee": o.knee.and_then(|k| o.front.iter().position(|&i| i == k)),
        "evaluations": o.archive.len(),
        "infeasible": infeasible,
        "hypervolume": o.history.last().map(|h| h.1),
    })
}

pub fn run(args: &OptimizeArgs) -> anyhow::Result<()> {
    let problem = build(args)?;
    let start = std::time::Instant::now();
    let Some((archive, results, history)) = run_search(&problem, args)? else {
        return Err(Interrupted.into());
    };
    let wall = start.elapsed().as_secs_f64();
    let front = optimize::front(&archive);
    let infeasible = archive
        .iter()
        .filter(|e| matches!(e.outcome, Outcome::Infeasible { .. }))
        .count();
    let designs: Vec<Vec<f64>> = archive.iter().map(|e| problem.design(&e.x)).collect();
    let csv = front_csv(&problem, &front, &designs, &results);
    let front_objectives: Vec<Vec<f64>> = front
        .iter()
        .filter_map(|&i| match &archive[i].outcome {
            Outcome::Feasible(f) => Some(f.clone()),
            Outcome::Infeasible { .. } => None,
        })
        .collect();
    let outcomes = Outcomes {
        archive: &archive,
        results: &results,
        designs: &designs,
        front: &front,
        knee: optimize::knee(&front_objectives).map(|k| front[k]),
        history: &history,
    };
    // Everything is known before anything is written.
    let best = best_scene(args, &problem, &outcomes)?;
    crate::atomic::write(&args.out, csv.as_bytes())?;
    let mut wrote = vec![args.out.display().to_string()];
    if let Some((path, text)) = &best {
        crate::atomic::write(path, text.as_bytes())?;
        wrote.push(path.display().to_string());
    }
    if let Some(rrd) = &args.save {
        save_search(rrd, args, &problem, &outcomes)?;
        wrote.push(rrd.display().to_string());
    }
    if args.json {
        let json = front_json(&problem, &outcomes, infeasible);
        outln!("{}", serde_json::to_string_pretty(&json)?);
        return Ok(());
    }
    if args.quiet {
        return Ok(());
    }
    print_result(args, &problem, &outcomes, wall)?;
    outln!("wrote {}", wrote.join(" and "));
    Ok(())
}

/// The two objectives of the feasible designs among `indices` of `archive`.
fn objectives_2d(archive: &[Evaluated], indices: impl IntoIterator<Item = usize>) -> Vec<[f64; 2]> {
    indices
        .into_iter()
        .filter_map(|i| match &archive[i].outcome {
            Outcome::Feasible(f) if f.len() == 2 => Some([f[0], f[1]]),
            _ => None,
        })
        .collect()
}

/// The front of `archive` in its two objectives.
fn front_2d(archive: &[Evaluated]) -> Vec<[f64; 2]> {
    objectives_2d(archive, optimize::front(archive))
}

/// The lowest and highest of each objective over `pts`, `None` when there are none.
fn bounds(pts: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2])> {
    if pts.is_empty() {
        return None;
    }
    let lo = [0, 1].map(|k| pts.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min));
    let hi = [0, 1].map(|k| pts.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max));
    Some((lo, hi))
}

/// The hypervolume after each generation, all in the final box (the reference the progress
/// bar used moved as designs arrived, so its values are not comparable over time): rises or
/// stays, never falls.
fn settled_history(archive: &[Evaluated], history: &[(usize, f64)]) -> Vec<(usize, f64)> {
    let Some((lo, hi)) = bounds(&objectives_2d(archive, 0..archive.len())) else {
        return Vec::new();
    };
    history
        .iter()
        .map(|&(n, _)| {
            let part = &archive[..n.min(archive.len())];
            (n, hypervolume_against(&front_2d(part), lo, hi))
        })
        .collect()
}

/// The hypervolume of the front's two objectives (minimised), against the nadir of all
/// feasible evaluations pushed out by 10 % of their spread, normalised by that box: 1 would be
/// a single design at the ideal point. The reference moves as designs arrive; the value is a
/// progress figure, comparable between runs only with [`hypervolume_against`].
fn hypervolume(archive: &[Evaluated], front: &[usize]) -> f64 {
    match bounds(&objectives_2d(archive, 0..archive.len())) {
        Some((lo, hi)) => {
            hypervolume_against(&objectives_2d(archive, front.iter().copied()), lo, hi)
        }
        None => 0.0,
    }
}

/// The hypervolume of `front` in the box from `lo` to `hi` + 10 % of the spread, as a share of
/// that box.
pub fn hypervolume_against(front: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let span = [0, 1].map(|k| (hi[k] - lo[k]).max(1e-300));
    let r = [0, 1].map(|k| hi[k] + 0.1 * span[k]);
    let area = (r[0] - lo[0]) * (r[1] - lo[1]);
    optimize::hypervolume_2d(front, r) / area
}

/// `bench optimize`: the target problem on `scene` (shoe mass 0.05 to 0.2 kg, preload
/// 20 to 700 N; clutch heat and lock-up step; at least one lock-up): the search with `budget`
/// against the front of a dense `grid` × `grid` of the same designs, both hypervolumes in one
/// box (the best to 10 % past the worst feasible objectives of all). Returns (search share,
/// grid share, search seconds, grid seconds, and the tolerance run's seconds if asked).
pub fn bench_front(
    scene: &std::path::Path,
    budget: usize,
    grid: usize,
    tolerance_samples: Option<usize>,
) -> anyhow::Result<(f64, f64, f64, f64, Option<f64>)> {
    let mut args = OptimizeArgs {
        scene: scene.to_owned(),
        params: vec![
            "clutch.shoe_mass_kg=0.05:0.2".into(),
            "clutch.spring_preload_n=20:700".into(),
        ],
        minimize: vec![
            "cycle.clutch_heat_j".into(),
            "shifts.lock_up_accel_step_m_s2.max_abs".into(),
        ],
        maximize: Vec::new(),
        require: vec!["cycle.lock_ups>=1".into()],
        tolerance: Vec::new(),
        samples: 16,
        quantile: 0.9,
        budget,
        population: 40,
        seed: 1,
        threads: 0,
        config: None,
        out: PathBuf::from("front.csv"),
        save: None,
        best_scene: None,
        json: false,
        quiet: true,
        set: SetArgs { set: Vec::new() },
    };
    let problem = build(&args)?;
    let t0 = std::time::Instant::now();
    let (archive, _, _) =
        run_search(&problem, &args)?.ok_or_else(|| anyhow::anyhow!("interrupted"))?;
    let search_s = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let points: Vec<Vec<f64>> = (0..grid * grid)
        .map(|k| {
            let (i, j) = (k / grid, k % grid);
            vec![i as f64 / (grid - 1) as f64, j as f64 / (grid - 1) as f64]
        })
        .collect();
    let designs: Vec<Vec<f64>> = points.iter().map(|u| problem.design(u)).collect();
    let outcomes: Vec<Outcome> = designs
        .par_iter()
        .map(|x| problem.evaluate(x).outcome)
        .collect();
    let grid_s = t0.elapsed().as_secs_f64();
    let grid_archive: Vec<Evaluated> = points
        .into_iter()
        .zip(outcomes)
        .map(|(x, outcome)| Evaluated {
            x,
            outcome,
            generation: 0,
        })
        .collect();
    let all: Vec<[f64; 2]> = objectives_2d(&archive, 0..archive.len())
        .into_iter()
        .chain(objectives_2d(&grid_archive, 0..grid_archive.len()))
        .collect();
    let (lo, hi) = bounds(&all).ok_or_else(|| anyhow::anyhow!("no feasible design"))?;
    let hv_search = hypervolume_against(&front_2d(&archive), lo, hi);
    let hv_grid = hypervolume_against(&front_2d(&grid_archive), lo, hi);
    let tolerance_s = match tolerance_samples {
        None => None,
        Some(n) => {
            args.tolerance = vec![
                "clutch.spring_preload_n=10%".into(),
                "clutch.shoe_mass_kg=5%".into(),
            ];
            args.samples = n;
            let problem = build(&args)?;
            let t0 = std::time::Instant::now();
            run_search(&problem, &args)?.ok_or_else(|| anyhow::anyhow!("interrupted"))?;
            Some(t0.elapsed().as_secs_f64())
        }
    };
    Ok((hv_search, hv_grid, search_s, grid_s, tolerance_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_parse_and_refuse() {
        let p = parse_param("clutch.shoe_mass_kg=0.05:0.2").expect("ok");
        assert_eq!(
            (p.key.as_str(), p.lo, p.hi),
            ("clutch.shoe_mass_kg", 0.05, 0.2)
        );
        assert!(parse_param("clutch.shoe_mass_kg=0.2:0.05").is_err());
        assert!(parse_param("clutch.shoe_mass_kg").is_err());
        let r = parse_requirement("cycle.lock_ups>=1").expect("ok");
        assert_eq!(
            (r.path.as_str(), r.op, r.bound),
            ("cycle.lock_ups", Op::Ge, 1.0)
        );
        let r = parse_requirement("thermal.drum_peak_c < 250").expect("ok");
        assert_eq!(
            (r.path.as_str(), r.op, r.bound),
            ("thermal.drum_peak_c", Op::Lt, 250.0)
        );
        assert!(parse_requirement("cycle.lock_ups").is_err());
        assert!(parse_requirement("cycle.lock_ups>=x").is_err());
        assert_eq!(
            parse_tolerance("clutch.spring_preload_n=10%").expect("ok"),
            ("clutch.spring_preload_n".to_string(), 0.1)
        );
        assert!(parse_tolerance("clutch.spring_preload_n=10").is_err());
        assert!(parse_tolerance("clutch.spring_preload_n=120%").is_err());
    }

    /// Judged in the final box, the front of more evaluations never dominates less: the
    /// recording's convergence curve cannot fall (the progress bar's moving box could).
    #[test]
    fn the_settled_hypervolume_never_falls() {
        let e = |f: [f64; 2]| Evaluated {
            x: vec![],
            outcome: Outcome::Feasible(f.to_vec()),
            generation: 0,
        };
        // A far design arrives last and stretches the box: the moving figure would drop.
        let archive = vec![e([1.0, 1.0]), e([0.5, 0.8]), e([0.2, 0.9]), e([9.0, 9.0])];
        let h = settled_history(&archive, &[(1, 0.0), (2, 0.0), (3, 0.0), (4, 0.0)]);
        assert!(h.windows(2).all(|w| w[1].1 >= w[0].1), "{h:?}");
        // By hand, box (0.2, 0.8) to (9, 9) + 10 %: the first design alone dominates
        // (9.88 − 1) × (9.82 − 1) of (9.88 − 0.2) × (9.82 − 0.8).
        let want = (9.88 - 1.0) * (9.82 - 1.0) / ((9.88 - 0.2) * (9.82 - 0.8));
        assert!((h[0].1 - want).abs() < 1e-12, "{} vs {want}", h[0].1);
    }

    #[test]
    fn hypervolume_share_by_hand() {
        // One point at the ideal (0, 0) in a box to (1, 1): reference (1.1, 1.1), the whole box.
        assert!((hypervolume_against(&[[0.0, 0.0]], [0.0, 0.0], [1.0, 1.0]) - 1.0).abs() < 1e-12);
        // One point at (1, 1): 0.1 × 0.1 of 1.21.
        let hv = hypervolume_against(&[[1.0, 1.0]], [0.0, 0.0], [1.0, 1.0]);
        assert!((hv - 0.01 / 1.21).abs() < 1e-12, "{hv}");
    }
}
