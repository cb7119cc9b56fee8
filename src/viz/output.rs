//! Where a recording goes, and the promise that a saved file is complete or absent.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use rerun::RecordingStream;

use crate::atomic;

/// Recording destination chosen on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Output {
    /// No recording (headless run).
    None,
    /// Write an `.rrd` file: to a temporary name first, renamed when complete.
    Save(PathBuf),
    /// Spawn a Rerun viewer.
    Spawn,
    /// Stream to a running viewer (default `rerun+http://127.0.0.1:9876/proxy`).
    Connect(Option<String>),
    /// Write the recording to standard output.
    Stdout,
}

/// An open recording.
pub struct Recording {
    /// The stream to log to.
    pub rec: RecordingStream,
    file: Option<(PathBuf, PathBuf)>,
}

impl Recording {
    /// Opens the destination; `None` for [`Output::None`].
    pub fn open(
        app: &'static str,
        name: &str,
        output: &Output,
    ) -> anyhow::Result<Option<Recording>> {
        let builder = rerun::RecordingStreamBuilder::new(app).recording_name(name.to_owned());
        let (rec, file) = match output {
            Output::None => return Ok(None),
            Output::Save(path) => {
                atomic::ensure_folder(path)?;
                let tmp = atomic::partial_path(path);
                let rec = builder.save(&tmp).with_context(|| {
                    format!("cannot write a recording next to {}", path.display())
                })?;
                (rec, Some((tmp, path.clone())))
            }
            Output::Spawn => (
                builder
                    .spawn()
                    .context("cannot spawn a Rerun viewer (is `rerun` on PATH?)")?,
                None,
            ),
            Output::Connect(url) => {
                let url = url
                    .clone()
                    .unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_owned());
                // The SDK retries a missing viewer forever and blocks once its queue is full:
                // find out first, within seconds.
                probe_viewer(&url)?;
                let rec = builder
                    .connect_grpc_opts(url.as_str())
                    .context("cannot connect to a Rerun viewer")?;
                (rec, None)
            }
            Output::Stdout => (
                builder
                    .stdout()
                    .context("cannot write the recording to stdout")?,
                None,
            ),
        };
        Ok(Some(Recording { rec, file }))
    }

    /// Flushes everything and, for a file, renames it to its final name.
    pub fn commit(self) -> anyhow::Result<()> {
        self.rec
            .flush_blocking()
            .context("flushing the recording")?;
        self.rec.disconnect();
        drop(self.rec);
        if let Some((tmp, target)) = &self.file {
            atomic::commit(tmp, target)?;
        }
        Ok(())
    }

    /// Drops the recording; a file being written is deleted.
    pub fn abort(self) {
        self.rec.disconnect();
        drop(self.rec);
        if let Some((tmp, _)) = &self.file {
            atomic::discard(tmp);
        }
    }
}

/// No viewer listens at the address given to `--connect`.
#[derive(Debug, thiserror::Error)]
#[error(
    "no Rerun viewer is listening at {url}: start one with `rerun` (pip install rerun-sdk==0.36.3) and run again, use --spawn to start one, or --save FILE.rrd to write a file"
)]
pub struct NoViewer {
    /// The address.
    pub url: String,
}

/// Checks within 3 s per address that something accepts connections at the viewer's host and
/// port (`rerun+http://HOST:PORT/proxy`).
fn probe_viewer(url: &str) -> anyhow::Result<()> {
    use std::net::ToSocketAddrs as _;
    let rest = url.split_once("://").map_or(url, |(_, rest)| rest);
    let host_port = rest.split('/').next().unwrap_or(rest);
    let addrs: Vec<_> = host_port
        .to_socket_addrs()
        .with_context(|| format!("--connect {url}: cannot resolve {host_port}"))?
        .collect();
    let timeout = std::time::Duration::from_secs(3);
    if addrs
        .iter()
        .any(|a| std::net::TcpStream::connect_timeout(a, timeout).is_ok())
    {
        Ok(())
    } else {
        Err(NoViewer {
            url: url.to_string(),
        }
        .into())
    }
}

/// Writes a recording file with `log` (complete or absent): opens `path` under its temporary
/// name, runs `log`, and renames the file when `log` succeeds or deletes it when it fails.
pub fn save_recording(
    path: &Path,
    name: &str,
    log: impl FnOnce(&RecordingStream) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let recording = Recording::open("clutchsim", name, &Output::Save(path.to_owned()))?
        .context("a file output always opens a recording")?;
    match log(&recording.rec) {
        Ok(()) => recording.commit(),
        Err(e) => {
            recording.abort();
            Err(e)
        }
    }
}

/// Sends `blueprint` as the recording's active and default layout.
pub fn send_layout(
    rec: &RecordingStream,
    blueprint: rerun::blueprint::Blueprint,
) -> anyhow::Result<()> {
    blueprint
        .send(
            rec,
            rerun::blueprint::BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        )
        .context("sending the blueprint")
}
