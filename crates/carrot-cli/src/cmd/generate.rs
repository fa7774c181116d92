//! `carrot generate`: models made by a rule, so that benchmarks and
//! comparisons use identical MDPs: seeded random sparse MDPs, and
//! pymdptoolbox's forest-management example.

use std::path::{Path, PathBuf};

use carrot_core::Mdp;
use carrot_formats::Format;

use crate::error::{CliError, Result};
use crate::output;

const EXAMPLES: &str = "\
Examples:
  carrot generate random --states 1000000 --actions 4 --successors 6 --seed 1 --out random-1m.npz
  carrot generate random --states 100 --actions 3 --successors 4 --out small.toml
  carrot generate forest --states 3 --out forest.json
  carrot generate forest --states 10 --r1 4 --r2 2 --p 0.1 --out forest.npz

The format follows the extension of --out: .npz (NumPy arrays), .json (gymnasium-json:
{\"states\", \"actions\", \"P\", \"initial\"}), .toml (carrot's TOML), .course (the course format)
or .pomdp/.mdp (Cassandra's). Every format reads back as an ENV (`carrot solve random-1m.npz`);
.npz keeps the expected reward of each pair, not the reward of each outcome.
gymnasium-json has no discount (it reads back with discount 1): pass --discount to planners.

random: for each pair (s, a) in order, K distinct next states uniformly without replacement,
weights 1 - u normalized, a reward uniform in [0, 1); seeded, so the same flags give the same
model. No terminal states, start state 0, discount 0.95. forest: pymdptoolbox's
mdptoolbox.example.forest(S, r1, r2, p), actions wait and cut, discount 0.9.

The .npz archive (numpy.load) holds, with S states, A actions and T transitions (outcomes):
  offsets     int64   (S*A+1,)  outcomes of pair (s, a) are k in offsets[s*A+a] .. offsets[s*A+a+1]
  next        uint32  (T,)      next state of outcome k
  prob        float64 (T,)      probability of outcome k
  terminates  bool    (T,)      whether outcome k ends the episode
  reward      float64 (S, A)    expected reward of (s, a)
  terminal    bool    (S,)      terminal states (no action taken, value 0)
  start       float64 (S,)      start distribution
  discount    float64 ()        the model's discount
In scipy: P = scipy.sparse.csr_matrix((z['prob'], z['next'], z['offsets']), shape=(S*A, S)), so that
row s*A + a of P is the distribution of the next state (duplicate entries are summed);
pymdptoolbox's P[a] is P[a::A] and its R is z['reward'].";

/// `carrot generate`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct GenerateArgs {
    /// The model to generate.
    #[command(subcommand)]
    pub model: GenerateModel,
}

/// The generators.
#[derive(Debug, clap::Subcommand)]
pub enum GenerateModel {
    /// A seeded random sparse MDP: N states, A actions, K successors per pair.
    #[command(after_help = EXAMPLES)]
    Random(RandomArgs),
    /// pymdptoolbox's forest-management example.
    #[command(after_help = EXAMPLES)]
    Forest(ForestArgs),
}

/// `carrot generate random`.
#[derive(Debug, clap::Args)]
pub struct RandomArgs {
    /// N, the number of states.
    #[arg(long, value_name = "N")]
    pub states: usize,
    /// A, the number of actions.
    #[arg(long, value_name = "A", default_value_t = carrot_envs::generate::RANDOM_ACTIONS)]
    pub actions: usize,
    /// K, the number of distinct next states of each (state, action).
    #[arg(long, value_name = "K", default_value_t = carrot_envs::generate::RANDOM_SUCCESSORS)]
    pub successors: usize,
    /// Seed of the generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Override the discount (default 0.95).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub discount: Option<f64>,
    /// The file to write (.npz, .json, .toml or .course).
    #[arg(long, short, value_name = "FILE")]
    pub out: PathBuf,
}

/// `carrot generate forest`.
#[derive(Debug, clap::Args)]
pub struct ForestArgs {
    /// S, the number of states (ages of the forest).
    #[arg(long, value_name = "S", default_value_t = carrot_envs::generate::FOREST_STATES)]
    pub states: usize,
    /// Reward for waiting in the oldest state.
    #[arg(long, value_name = "R1", default_value_t = carrot_envs::generate::FOREST_R1, allow_negative_numbers = true)]
    pub r1: f64,
    /// Reward for cutting in the oldest state.
    #[arg(long, value_name = "R2", default_value_t = carrot_envs::generate::FOREST_R2, allow_negative_numbers = true)]
    pub r2: f64,
    /// Probability of a fire each year.
    #[arg(long, value_name = "P", default_value_t = carrot_envs::generate::FOREST_P, allow_negative_numbers = true)]
    pub p: f64,
    /// Override the discount (default 0.9).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub discount: Option<f64>,
    /// The file to write (.npz, .json, .toml or .course).
    #[arg(long, short, value_name = "FILE")]
    pub out: PathBuf,
}

/// The registry's writer for `--out`, refused before the work (exit code 2).
fn out_format(path: &Path) -> Result<&'static Format> {
    crate::error::written(carrot_formats::registry::writer_for(path))
}

/// Bytes of working memory while generating and writing, by the format's
/// row ([`carrot_formats::registry::WriteCost`]).
fn bytes_needed(format: &Format, pairs: u128, transitions: u128) -> u128 {
    let c = format.write_cost;
    transitions * c.per_transition as u128 + pairs * c.per_pair as u128
}

/// Refuse sizes that cannot be built: overflow, the model's index limits,
/// an archive member past 4 GiB, or more memory than the machine has.
fn check_size(states: usize, actions: usize, successors: usize, format: &Format) -> Result<()> {
    if states == 0 || actions == 0 || successors == 0 {
        return Err(CliError::usage(format!(
            "--states, --actions and --successors must be at least 1, found {states}, {actions} and {successors}"
        )));
    }
    if successors > states {
        return Err(CliError::usage(format!(
            "--successors {successors} is more than the number of states ({states}): the next states of a pair are distinct"
        )));
    }
    if states > carrot_core::MAX_STATES {
        return Err(CliError::usage(format!(
            "--states {states} is more than a model can index ({})",
            carrot_core::MAX_STATES
        )));
    }
    let pairs = states as u128 * actions as u128;
    let transitions = pairs * successors as u128;
    let what = format!("{states} states x {actions} actions x {successors} successors = {transitions} transitions");
    if let Some(max) = format.max_transitions.filter(|&m| transitions > m as u128) {
        return Err(CliError::usage(format!(
            "{what}: too large for the {} format (at most {max} transitions; an .npz member must stay under 4 GiB)",
            format.name
        )));
    }
    let need = bytes_needed(format, pairs, transitions);
    let have = carrot_lab::memory::available_memory().unwrap_or(u64::MAX as u128);
    if need > have || transitions > usize::MAX as u128 / 16 {
        return Err(CliError::usage(format!(
            "{what}: generating and writing it needs about {} of memory, and {} is available \
             (the model alone takes 12 bytes per transition and 16 per pair{})",
            carrot_lab::memory::gib(need),
            carrot_lab::memory::gib(have),
            if format.write_cost.per_transition < 100 {
                ""
            } else {
                "; text formats take about 100 bytes more per transition"
            }
        )));
    }
    Ok(())
}

pub fn run(args: GenerateArgs) -> Result<()> {
    let (mut m, out, discount) = match args.model {
        GenerateModel::Random(a) => {
            let format = out_format(&a.out)?;
            carrot_formats::atomic::check_outputs(&[("--out", &a.out)])?;
            check_size(a.states, a.actions, a.successors, format)?;
            let m = carrot_envs::generate::random(a.states, a.actions, a.successors, a.seed)
                .map_err(|source| CliError::Generate { what: "random", source })?;
            (m, a.out, a.discount)
        }
        GenerateModel::Forest(a) => {
            let format = out_format(&a.out)?;
            carrot_formats::atomic::check_outputs(&[("--out", &a.out)])?;
            check_size(a.states, 2, 2.min(a.states), format)?;
            let m = carrot_envs::generate::forest(a.states, a.r1, a.r2, a.p)
                .map_err(|source| CliError::Generate { what: "forest", source })?;
            (m, a.out, a.discount)
        }
    };
    if let Some(g) = discount {
        if !(0.0..=1.0).contains(&g) {
            return Err(CliError::usage(format!("--discount must be in [0, 1], found {g}")));
        }
        m.set_discount(g);
    }
    write_model(&m, &out)?;
    output::print(&format!(
        "wrote {}: {} ({} states x {} actions, {} transitions, discount {})\n",
        out.display(),
        m.name(),
        m.num_states(),
        m.num_actions(),
        m.num_transitions(),
        m.discount()
    ))
}

/// Write any model in the format of `path`'s extension: the registry's writer.
/// A failed write is a runtime failure; a model the format cannot say (a
/// field it would drop) is refused as invalid input, and leaves no file.
pub fn write_model(m: &Mdp, path: &Path) -> Result<()> {
    match carrot_formats::registry::write_model(m, path) {
        Err(e) if e.kind == carrot_formats::ErrorKind::Io => crate::error::written(Err(e)),
        r => Ok(r?),
    }
}
