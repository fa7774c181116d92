//! Serve a built-in model over TCP until SIGINT or SIGTERM.
//!
//! ```text
//! cargo run -p carrot-remote --example serve -- personality 127.0.0.1:0
//! ```
//!
//! Prints `listening on ADDR` once bound. The model is `personality` or
//! `delivery-grid`.

use std::sync::Arc;

use carrot_remote::{EnvFactory, Server, ServerConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("personality", String::as_str);
    let addr = args.get(2).map_or("127.0.0.1:0", String::as_str);
    let mdp = match name {
        "delivery-grid" => carrot_envs::delivery::delivery_grid(),
        _ => carrot_envs::personality::personality(),
    };
    let server = Server::bind(addr, ServerConfig::default())?;
    server.shutdown_handle().on_signals()?;
    println!("listening on {}", server.local_addr());
    let summary = server.run(EnvFactory::model(Arc::new(mdp)))?;
    println!("stopped after serving {} connections ({} refused)", summary.served, summary.refused);
    Ok(())
}
