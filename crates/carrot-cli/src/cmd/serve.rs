//! `carrot serve`: serve an environment over TCP with protocol 1
//! (`docs/protocol.md`), one environment per connection, many at once.
//!
//! The first line on standard output is `listening on HOST:PORT`, flushed
//! as soon as the socket is bound, so that a script can start the server
//! with port 0 and read the port it got. The server stops cleanly on SIGINT
//! or SIGTERM: it stops accepting, lets open connections see the stop, and
//! prints a summary on standard error.

use std::io::Write;
use std::sync::Arc;
use std::time::Duration;

use carrot_core::TimeLimit;
use carrot_remote::{EnvFactory, RemoteEnv, RemoteError, SeededEnv, Server, ServerConfig, Session};

use crate::envarg;
use crate::error::{CliError, Result};
use crate::flags::EnvOpts;

const SERVE_EXAMPLES: &str = "\
Examples:
  carrot serve personality --listen 127.0.0.1:0        prints `listening on 127.0.0.1:PORT`
  carrot serve examples/personality.course --listen 127.0.0.1:5000
  carrot serve --env-cmd \"python3 my_env.py\" --listen 127.0.0.1:5000   one child per connection
  python3 python/examples/random_agent.py 127.0.0.1:PORT --episodes 5

Clients speak protocol 1 (docs/protocol.md): one JSON request line, one JSON reply line.
Only loopback addresses are served unless --public is given. Stop with Ctrl-C or SIGTERM.";

/// `carrot serve`.
#[derive(Debug, clap::Args)]
#[command(after_help = SERVE_EXAMPLES)]
pub struct ServeArgs {
    /// The environment to serve: a built-in or a model file (omitted with --env-cmd).
    #[arg(value_name = "ENV")]
    pub env: Option<String>,
    #[command(flatten)]
    pub env_opts: EnvOpts,
    /// The address to listen on; port 0 picks a free port (printed on the first line).
    #[arg(long, value_name = "HOST:PORT", default_value = "127.0.0.1:0")]
    pub listen: String,
    /// Allow an address that is not loopback (anyone who can reach it can connect).
    #[arg(long)]
    pub public: bool,
    /// Connections served at once. At the limit, a new client takes the place of the connection idle the
    /// longest (if idle for 1 s or more); otherwise it is refused with the error `busy`.
    #[arg(long, value_name = "N", default_value_t = carrot_remote::server::DEFAULT_MAX_CONNECTIONS)]
    pub max_connections: usize,
    /// Seconds a connection may stay silent (or take to send one request line) before it is closed.
    #[arg(long, value_name = "SECONDS", default_value_t = 300.0, allow_negative_numbers = true)]
    pub idle_timeout: f64,
    /// The longest request line accepted, in bytes.
    #[arg(long, value_name = "BYTES", default_value_t = carrot_remote::protocol::DEFAULT_MAX_REQUEST_LINE)]
    pub max_line: usize,
    /// The largest reply built for one connection, in bytes (a served model is sent from one shared copy).
    #[arg(long, value_name = "BYTES", default_value_t = carrot_remote::server::DEFAULT_MAX_REPLY_BUFFER)]
    pub max_reply_buffer: usize,
}

pub fn run(args: ServeArgs) -> Result<()> {
    let idle_timeout = match Duration::try_from_secs_f64(args.idle_timeout) {
        Ok(d) if args.idle_timeout > 0.0 => d,
        _ => {
            return Err(CliError::usage(format!(
                "--idle-timeout must be a positive number of seconds, found {}",
                args.idle_timeout
            )))
        }
    };
    if args.max_connections == 0 || args.max_line == 0 || args.max_reply_buffer == 0 {
        return Err(CliError::usage("--max-connections, --max-line and --max-reply-buffer must be at least 1"));
    }
    let opts = &args.env_opts;
    if (opts.env_cmd.is_some() || opts.env_tcp.is_some()) && args.env.is_some() {
        return Err(CliError::usage("give either ENV or --env-cmd/--env-tcp, not both"));
    }
    let timeout = envarg::env_timeout(opts)?;
    let limits = envarg::env_limits(opts)?;
    let (factory, what) = if let Some(cmd) = &opts.env_cmd {
        // Start the program once now, so that a program that cannot start fails here, not per connection.
        let probe = RemoteEnv::spawn_with(cmd, timeout, limits)?;
        let _ = probe.close();
        (EnvFactory::program_with(cmd.clone(), timeout, limits), format!("the program `{cmd}`"))
    } else if let Some(addr) = &opts.env_tcp {
        let probe = RemoteEnv::connect_with(addr, timeout, limits)?;
        let _ = probe.close();
        let upstream = addr.clone();
        let factory = EnvFactory::custom(move || {
            RemoteEnv::connect_with(&upstream, timeout, limits)
                .map(|e| Box::new(e) as Box<dyn Session>)
                .map_err(|e| carrot_core::EnvError::new(e.to_string()))
        });
        (factory, format!("the server at {addr}"))
    } else {
        let spec =
            args.env.as_deref().ok_or_else(|| CliError::usage("no environment given: name one, or use --env-cmd"))?;
        match envarg::load(Some(spec), None, opts)? {
            envarg::Loaded::Simulator(sim) => {
                // each connection runs its own copy, under the simulator's own time limit; `model` answers no_model
                let what = format!("the simulator {spec}");
                let factory = EnvFactory::custom(move || {
                    let mut own = (*sim).clone();
                    let limit = own.spec().max_steps;
                    Ok(carrot_envs::with_sim!(own, env => {
                        Box::new(SeededEnv::new(TimeLimit::with_limit(env.clone(), limit), None)) as Box<dyn Session>
                    }))
                });
                (factory, what)
            }
            envarg::Loaded::Model(mdp) => (EnvFactory::model(Arc::new(*mdp)), spec.to_string()),
            envarg::Loaded::Remote(_) => return Err(CliError::usage("give either ENV or --env-cmd/--env-tcp")),
        }
    };
    let config = ServerConfig {
        public: args.public,
        max_connections: args.max_connections,
        idle_timeout,
        max_line: args.max_line,
        max_reply_buffer: args.max_reply_buffer,
        ..ServerConfig::default()
    };
    let server = Server::bind(&args.listen, config).map_err(|e| match e {
        RemoteError::NotLoopback { addr } => CliError::usage(format!(
            "refusing to listen on {addr}, which is not a loopback address: give --public to serve other machines"
        )),
        e => CliError::Serve(e),
    })?;
    let stop = server.shutdown_handle();
    crate::interrupt::on_interrupt(move || stop.shutdown());
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "listening on {}", server.local_addr())?;
        out.flush()?;
    }
    eprintln!("serving {what} (protocol 1); stop with Ctrl-C or SIGTERM");
    let summary = server.run(factory).map_err(CliError::Serve)?;
    eprintln!(
        "stopped after serving {} connections ({} refused as busy, {} idle ones closed to make room)",
        summary.served, summary.refused, summary.evicted
    );
    Ok(())
}
