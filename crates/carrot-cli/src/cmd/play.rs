//! `carrot play`: watch a Q-table's greedy policy act, step by step. For
//! the drone it draws the city with the drone, and can write the first
//! episode's route and altitude profile as pictures (`--route`, `--profile`).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Duration;

use carrot_algos::driver::{run_episodes, Acting, Budget, Run};
use carrot_core::{Env, EnvSpec, Event, Experience, MdpEnv, Observer, TimeLimit};
use carrot_envs::drone::Drone;
use carrot_plot::drone::{city_text, AltitudeProfile, CityMap, RouteMap, RoutePoint, MAX_ROUTE_POINTS};
use carrot_plot::figure::MAX_GRID_CELLS;
use carrot_plot::term::{self, ColorChoice, Paint};
use carrot_plot::{render, ImageFormat, PlotLimits};
use clap::Args;

use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::flags::{ModelOpts, RngKind};

/// The longest `--delay`, in seconds.
pub const MAX_DELAY_SECONDS: f64 = 60.0;

/// `carrot play`.
#[derive(Debug, Args)]
pub struct PlayArgs {
    /// The environment: a built-in name (with options) or a model file.
    #[arg(value_name = "ENV")]
    pub env: String,
    /// The Q-table whose greedy policy plays (ties broken at random).
    #[arg(value_name = "Q-FILE")]
    pub qfile: PathBuf,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// Seconds between steps when animating in a terminal (at most 60).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.5, allow_negative_numbers = true)]
    pub delay: f64,
    /// Episodes to play.
    #[arg(long, default_value_t = 1)]
    pub episodes: u64,
    /// Seed of the agent's tie-breaking and the environment's draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Colour: auto (a terminal without NO_COLOR), always or never.
    #[arg(long, value_name = "WHEN", default_value = "auto", value_parser = ["auto", "always", "never"])]
    pub color: String,
    /// Drone environments: draw the first episode's route over the city, coloured by battery, to this .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub route: Option<PathBuf>,
    /// Drone environments: draw the first episode's altitude profile (with the buildings under the route) to this
    /// .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,
}

/// A drone's city and flight, drawn by `carrot_plot::drone`.
struct Flight {
    drone: Drone,
    city: CityMap,
    /// The current episode's route.
    route: Vec<RoutePoint>,
    /// The first episode's.
    first: Option<Vec<RoutePoint>>,
}

impl Flight {
    fn new(drone: Drone) -> Flight {
        let c = drone.city();
        let heights = (0..c.height).flat_map(|y| (0..c.width).map(move |x| c.obstacle_height(x, y))).collect();
        let letters = c.addresses.iter().enumerate().map(|(i, &(x, y))| (x, y, (b'a' + i as u8) as char));
        let city = CityMap {
            width: c.width,
            height: c.height,
            levels: c.levels,
            heights,
            trees: c.cells.iter().map(|&b| b == b'T').collect(),
            marks: std::iter::once((c.depot.0, c.depot.1, 'D')).chain(letters).collect(),
        };
        Flight { drone, city, route: Vec::new(), first: None }
    }

    fn point(&self, s: usize) -> RoutePoint {
        let st = self.drone.decode(s);
        let full = (self.drone.config().battery_levels - 1) as f64;
        RoutePoint { x: st.x as f64 + 0.5, y: st.y as f64 + 0.5, z: st.z as f64, battery: st.battery as f64 / full }
    }

    fn visit(&mut self, e: &Experience<'_>) {
        if self.route.is_empty() {
            self.route.push(self.point(e.state));
        }
        if self.route.len() < MAX_ROUTE_POINTS {
            self.route.push(self.point(e.next_state));
        }
    }

    /// The city with the route flown so far and the drone in state `s`.
    fn text(&self, s: usize, paint: Paint) -> String {
        let cells: Vec<(usize, usize)> = self.route.iter().map(|p| (p.x as usize, p.y as usize)).collect();
        let st = self.drone.decode(s);
        // A city past the picture cap (PlotLimits::max_grid_cells) is left out, as a grid's map is.
        city_text(&self.city, &cells, Some((st.x, st.y, st.z)), paint, &PlotLimits::default()).unwrap_or_default()
    }
}

/// Shows each step: a redrawn frame in a terminal, a trace line otherwise.
struct Player<'a, W: Write> {
    spec: &'a EnvSpec,
    /// The model's grid, when it has one: its layout and terminal states.
    grid: Option<(&'a carrot_core::GridLayout, &'a [bool])>,
    flight: Option<Flight>,
    out: W,
    animate: bool,
    paint: Paint,
    delay: Duration,
    failed: Option<std::io::Error>,
}

impl<W: Write> Player<'_, W> {
    fn write(&mut self, text: &str) {
        if self.failed.is_none() {
            if let Err(e) = self.out.write_all(text.as_bytes()).and_then(|()| self.out.flush()) {
                self.failed = Some(e);
            }
        }
    }
}

impl<W: Write> Observer for Player<'_, W> {
    fn step(&mut self, e: &Experience<'_>) {
        let line = match &self.flight {
            Some(f) if self.spec.state_names.is_empty() => {
                term::step_line_named(|s| f.drone.state_name(s), &self.spec.action_names, e)
            }
            _ => term::step_line(&self.spec.state_names, &self.spec.action_names, e),
        };
        if let Some(f) = &mut self.flight {
            f.visit(e);
        }
        if !self.animate {
            self.write(&format!("{line}\n"));
            return;
        }
        let mut frame = String::from("\x1b[H\x1b[2J");
        if let Some(f) = &self.flight {
            frame.push_str(&f.text(e.next_state, self.paint));
            frame.push('\n');
        } else if let Some((layout, terminal)) = self.grid {
            if let Ok(map) = term::agent_map(layout, terminal, e.next_state, self.paint, MAX_GRID_CELLS) {
                frame.push_str(&map);
                frame.push('\n');
            }
        }
        frame.push_str(&line);
        frame.push('\n');
        self.write(&frame);
        std::thread::sleep(self.delay);
    }

    fn observe(&mut self, event: &Event) {
        if let Event::Episode(s) = event {
            if let Some(f) = &mut self.flight {
                // Traced, the city with the whole route once the episode ends.
                let map = (!self.animate).then(|| f.text(s.final_state, self.paint));
                let route = std::mem::take(&mut f.route);
                f.first.get_or_insert(route);
                if let Some(map) = map {
                    self.write(&map);
                }
            }
            let end = if s.terminated { "terminated" } else { "truncated" };
            self.write(&format!("episode {}: return {} in {} steps ({end})\n", s.episode, s.return_, s.steps));
            if self.animate {
                std::thread::sleep(self.delay * 2);
            }
        }
    }

    fn should_stop(&self) -> bool {
        self.failed.is_some()
    }
}

pub fn run(args: PlayArgs) -> Result<()> {
    if !(args.delay.is_finite() && (0.0..=MAX_DELAY_SECONDS).contains(&args.delay)) {
        return Err(CliError::usage(format!("--delay must be between 0 and {MAX_DELAY_SECONDS} seconds")));
    }
    if args.episodes == 0 {
        return Err(CliError::usage("--episodes must be at least 1"));
    }
    let figure_format = |flag: &str, path: &Option<PathBuf>| -> Result<Option<(PathBuf, ImageFormat)>> {
        path.as_ref().map(|p| Ok((p.clone(), CliError::image_format(flag, p)?))).transpose()
    };
    let (route_out, profile_out) = (figure_format("--route", &args.route)?, figure_format("--profile", &args.profile)?);
    let flight = match carrot_envs::drone::from_spec(&args.env) {
        Some(d) => Some(Flight::new(d.map_err(|e| CliError::usage(e.to_string()))?)),
        None if route_out.is_some() || profile_out.is_some() => {
            return Err(CliError::usage(format!(
                "--route and --profile draw a drone's flight: {} is not a drone environment",
                args.env
            )))
        }
        None => None,
    };
    let q = carrot_lab::grading::read_policy_table(&args.qfile)?;
    let mut player = match envarg::load(Some(&args.env), None, &args.env_opts.to_env_opts())? {
        Loaded::Model(mut mdp) => {
            // Episodes last as long as `carrot learn`'s and `carrot eval`'s: the one time-limit rule.
            let recipe = carrot_lab::recipes::recipe_for(&args.env, Some(&mdp));
            let (limit, _) = carrot_lab::recipes::time_limit(None, &EnvSpec::of(&mdp), &recipe);
            if limit.is_none() && !carrot_lab::grading::has_goal(Some(&mdp)) {
                return Err(CliError::usage(
                    "this model has no terminal state, so an episode without a time limit never ends: give --time-limit N",
                ));
            }
            mdp.set_max_steps(limit);
            let spec = EnvSpec::of(&mdp);
            check_fits(&q, &spec, &args)?;
            let grid = mdp.layout().map(|l| (l, mdp.terminal_states()));
            play_in(MdpEnv::timed(&mdp), &spec, grid, flight, &q, &args)?
        }
        Loaded::Simulator(mut sim) => {
            let spec = sim.spec().clone();
            let recipe = carrot_lab::recipes::recipe_for(&args.env, None);
            let (limit, _) = carrot_lab::recipes::time_limit(args.env_opts.time_limit, &spec, &recipe);
            check_fits(&q, &spec, &args)?;
            carrot_envs::with_sim!(sim, env => {
                play_in(TimeLimit::with_limit(env, limit), &spec, None, flight, &q, &args)?
            })
        }
        Loaded::Remote(_) => return Err(CliError::usage("carrot play runs a built-in or a model file")),
    };
    if let Some(f) = &player.flight {
        let route = f.first.as_deref().unwrap_or_default();
        let title = format!("{}, first episode", args.env);
        let write = |out: &(PathBuf, ImageFormat), bytes: std::result::Result<Vec<u8>, carrot_plot::PlotError>| {
            let bytes = bytes.map_err(|e| CliError::draw(format!("cannot draw {}", out.0.display()), e))?;
            crate::error::written(carrot_formats::qtable_io::write_atomic(&out.0, &bytes))
        };
        let limits = PlotLimits::default();
        if let Some(out) = &route_out {
            let fig = RouteMap { title: format!("Route: {title}"), city: &f.city, route };
            write(out, render(&fig, out.1, None, &limits))?;
        }
        if let Some(out) = &profile_out {
            let fig = AltitudeProfile { title: format!("Altitude: {title}"), city: &f.city, route };
            write(out, render(&fig, out.1, None, &limits))?;
        }
    }
    match player.failed.take() {
        Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Some(e) => Err(CliError::Trace(e)),
        None => Ok(()),
    }
}

/// What the run left: the flight's routes and a failed write.
struct Played {
    flight: Option<Flight>,
    failed: Option<std::io::Error>,
}

fn check_fits(q: &carrot_core::QTable, spec: &EnvSpec, args: &PlayArgs) -> Result<()> {
    let states = spec.states.unwrap_or(0);
    // A time-aware table plays the row of each step (`Policy` for `QTable` reads the clock).
    if q.states() != states || q.actions() != spec.actions {
        return Err(CliError::input(format!(
            "{}: a {}{}x{} table does not fit {} ({} states, {} actions)",
            args.qfile.display(),
            q.horizon().map_or(String::new(), |h| format!("{h}x")),
            q.states(),
            q.actions(),
            args.env,
            states,
            spec.actions
        )));
    }
    Ok(())
}

/// Run the greedy policy of `q` in `env` (which keeps the time limit), showing each step.
fn play_in<E: Env>(
    mut env: TimeLimit<E>,
    spec: &EnvSpec,
    grid: Option<(&carrot_core::GridLayout, &[bool])>,
    flight: Option<Flight>,
    q: &carrot_core::QTable,
    args: &PlayArgs,
) -> Result<Played> {
    let stdout = std::io::stdout();
    let is_terminal = stdout.is_terminal();
    let choice = ColorChoice::from_name(&args.color).unwrap_or_default();
    let paint = Paint::new(term::use_colour(choice, is_terminal, std::env::var_os("NO_COLOR").as_deref()));
    let mut player = Player {
        spec,
        grid,
        flight,
        out: stdout.lock(),
        animate: is_terminal,
        paint,
        delay: Duration::from_secs_f64(args.delay),
        failed: None,
    };
    let (mut agent_rng, mut env_rng) = envarg::rngs(args.seed, RngKind::Carrot);
    run_episodes(
        &mut env,
        &mut Acting(q),
        &Run::new(Budget::Episodes(args.episodes)),
        &mut agent_rng,
        &mut env_rng,
        &mut player,
    )
    .map_err(CliError::Rollout)?;
    Ok(Played { flight: player.flight, failed: player.failed })
}
