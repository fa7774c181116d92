//! carrot's environment-program protocol (version 1, JSON Lines; the
//! reference is `docs/protocol.md`).
//!
//! * [`RemoteEnv`] drives an environment that lives in another program,
//!   written in any language: a child process over stdin/stdout
//!   ([`RemoteEnv::spawn`]) or a server over TCP ([`RemoteEnv::connect`]).
//!   It implements [`carrot_core::Env`], so every learner runs on it.
//! * [`Server`] serves any environment over TCP, one environment per
//!   connection, made by an [`EnvFactory`]: an explicit model, a child
//!   program (as a proxy), or any [`Session`].
//! * [`protocol`] holds the messages, the error codes and the bounded line reader.
//! * [`limits`] holds the caps on what a remote environment can make carrot
//!   hold ([`Limits`]); every read and write has a deadline.
//!
//! ```no_run
//! use std::time::Duration;
//! use carrot_core::{seeded, Env};
//! use carrot_remote::RemoteEnv;
//!
//! let mut env = RemoteEnv::spawn("python3 python/examples/corridor_env.py", Duration::from_secs(10))?;
//! let mut rng = seeded(7);
//! let start = env.reset(&mut rng)?;
//! let step = env.step(1, &mut rng)?;
//! println!("{} -> {} ({})", start.state, step.state, step.reward);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod client;
mod deadline;
pub mod error;
pub mod limits;
pub mod protocol;
pub mod server;
pub mod shutdown;

pub use client::RemoteEnv;
pub use error::{RemoteError, ReplyError, SpecError};
pub use limits::{display_safe, Cap, Limits};
pub use protocol::{ErrorCode, SpecReply, DEFAULT_TIMEOUT, PROTOCOL_VERSION};
pub use server::{EnvFactory, SeededEnv, ServeSummary, Server, ServerConfig, Session, ShutdownHandle};
