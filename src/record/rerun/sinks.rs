//! Where a recording goes: an `.rrd` file, a running viewer over gRPC, a spawned viewer.

use anyhow::Context;
use rerun::blueprint::Blueprint;
use rerun::{RecordingStream, RecordingStreamBuilder};

/// Where the recording goes.
#[derive(Debug, Clone, Default)]
pub struct RerunSinks {
    /// Write this `.rrd` file.
    pub file: Option<std::path::PathBuf>,
    /// Stream to a running viewer at this gRPC URL.
    pub connect: Option<String>,
    /// Start a viewer and stream to it.
    pub spawn: bool,
}

impl RerunSinks {
    /// Whether there is anywhere to record to.
    pub fn any(&self) -> bool {
        self.file.is_some() || self.connect.is_some() || self.spawn
    }

    /// Opens a stream named `name` to every sink, with `blueprint` as its default layout.
    pub(super) fn open(&self, name: &str, blueprint: Blueprint) -> anyhow::Result<RecordingStream> {
        let builder = RecordingStreamBuilder::new("twmr_sim")
            .recording_name(name)
            .with_blueprint(blueprint);
        if let (Some(url), false) = (&self.connect, self.spawn) {
            check_viewer_listening(url)?;
        }
        let mut sinks: Vec<Box<dyn rerun::sink::LogSink>> = Vec::new();
        if let Some(path) = &self.file {
            sinks
                .push(Box::new(rerun::sink::FileSink::new(path).with_context(
                    || format!("cannot create {}", path.display()),
                )?));
        }
        if self.spawn {
            rerun::spawn(&rerun::SpawnOptions::default()).context(
                "cannot spawn a Rerun viewer (is `rerun` on PATH? pip install rerun-sdk==0.36.3)",
            )?;
        }
        if self.connect.is_some() || self.spawn {
            let url = self
                .connect
                .clone()
                .unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_string());
            let uri: rerun::external::re_uri::ProxyUri = url.parse().with_context(|| {
                format!(
                    "--connect {url}: not a Rerun gRPC URL (expected e.g. {})",
                    rerun::DEFAULT_CONNECT_URL
                )
            })?;
            sinks.push(Box::new(rerun::sink::GrpcSink::new(uri)));
        }
        Ok(builder.set_sinks(sinks)?)
    }
}

/// Fails fast when nothing listens at a viewer URL: Rerun's gRPC sink would otherwise retry,
/// and block forever at the end of the run waiting to deliver.
fn check_viewer_listening(url: &str) -> anyhow::Result<()> {
    use std::net::{TcpStream, ToSocketAddrs};
    let authority = url
        .split("://")
        .nth(1)
        .unwrap_or(url)
        .split('/')
        .next()
        .unwrap_or("");
    let addrs: Vec<_> = authority
        .to_socket_addrs()
        .map_err(|e| anyhow::anyhow!("--connect {url}: cannot resolve `{authority}`: {e}"))?
        .collect();
    let timeout = std::time::Duration::from_secs(2);
    if addrs
        .iter()
        .any(|a| TcpStream::connect_timeout(a, timeout).is_ok())
    {
        Ok(())
    } else {
        anyhow::bail!(
            "--connect {url}: no Rerun viewer is listening there (start one with `rerun`, or use --spawn)"
        )
    }
}
