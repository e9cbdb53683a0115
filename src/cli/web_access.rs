//! The view's access options of `coaxsim run`: the origins and host names it accepts besides
//! its own, the token that `--web-control` needs off loopback, and the most pages at once.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};

/// Shortest token a `--web-token-file` may hold, characters.
const MIN_TOKEN_CHARS: usize = 16;

/// Options of the view's access.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct WebAccessArgs {
    /// Another origin whose pages may use the view (repeatable), as the browser sends it:
    /// `http://host:port`, e.g. a dashboard that embeds the state stream. The view's own origin
    /// (its address and port, `localhost` and `127.0.0.1` either way) is always accepted.
    #[arg(long, value_name = "URL", requires = "web")]
    pub web_allow_origin: Vec<String>,
    /// A host name the view answers to besides IP addresses and `localhost` (repeatable), e.g.
    /// the name a reverse proxy forwards as `Host`. Other names get 403 (no DNS rebinding).
    #[arg(long, value_name = "NAME", requires = "web")]
    pub web_allow_host: Vec<String>,
    /// The token that `--web-control` needs off loopback, from a file (its first line;
    /// at least 16 characters). Without it a random one is made at start and logged as a URL.
    #[arg(long, value_name = "FILE", requires = "web_control")]
    pub web_token_file: Option<PathBuf>,
    /// Most pages open at once; further ones are refused with a message.
    #[arg(long, value_name = "N", default_value_t = coaxsim::web::DEFAULT_MAX_PAGES as u16,
          value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub web_max_pages: u16,
}

impl WebAccessArgs {
    /// The view's access for a view bound at `bound`, with control or not: a token when control
    /// is on and the address is not loopback (read from the file, or made and logged).
    pub fn access(&self, bound: SocketAddr, control: bool) -> Result<coaxsim::web::Access> {
        for o in &self.web_allow_origin {
            let ok = (o.starts_with("http://") || o.starts_with("https://"))
                && !o.trim_end_matches('/').ends_with("://");
            if !ok {
                bail!("--web-allow-origin `{o}`: expected an origin such as http://dashboard.lab:3000");
            }
        }
        let mut allow_hosts = self.web_allow_host.clone();
        let token = match (control, bound.ip().is_loopback()) {
            (true, false) => {
                let token = match &self.web_token_file {
                    Some(path) => read_token(path)?,
                    None => coaxsim::web::guard::new_token()
                        .context("cannot make a token for --web-control")?,
                };
                let host = if bound.ip().is_unspecified() {
                    let name = host_name();
                    allow_hosts.push(name.clone());
                    name
                } else {
                    bound.ip().to_string()
                };
                tracing::info!(
                    "web view control needs a token off loopback: open http://{host}:{}/?token={token}",
                    bound.port()
                );
                Some(token)
            }
            _ => {
                if self.web_token_file.is_some() {
                    tracing::info!(
                        "web view on loopback: --web-token-file is not needed and not used"
                    );
                }
                None
            }
        };
        Ok(coaxsim::web::Access {
            allow_hosts,
            allow_origins: self.web_allow_origin.clone(),
            token,
            max_pages: usize::from(self.web_max_pages),
        })
    }
}

/// The token in `path`: its first line, trimmed.
fn read_token(path: &std::path::Path) -> Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--web-token-file {}", path.display()))?;
    let token = text.lines().next().unwrap_or("").trim().to_string();
    if token.chars().count() < MIN_TOKEN_CHARS || token.chars().any(|c| c.is_whitespace()) {
        bail!(
            "--web-token-file {}: the token must be one word of at least {MIN_TOKEN_CHARS} characters",
            path.display()
        );
    }
    Ok(token)
}

/// This machine's name (for the printed URL when the view listens on every interface).
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_ascii_lowercase())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "localhost".to_string())
}
