//! Where a recording goes: an `.rrd` file, a running viewer over gRPC, a spawned viewer.

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use rerun::blueprint::{Blueprint, BlueprintActivation};
use rerun::external::re_log_encoding::{CrateVersion, Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::LogSink;
use rerun::{RecordingStream, RecordingStreamBuilder};

/// Where the recording goes.
#[derive(Debug, Clone, Default)]
pub struct RerunSinks {
    /// Write this `.rrd` file.
    pub file: Option<RrdTarget>,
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

    /// Opens a stream named `name` to every sink, with `layout` as its default layout; the
    /// `.rrd` file, if any, comes back as the handle that finishes it, and the viewer, if any,
    /// as the handle that says what it missed.
    pub(super) fn open(
        &self,
        name: &str,
        layout: &Layout,
    ) -> anyhow::Result<(RecordingStream, Option<RrdFile>, Option<ViewerLink>)> {
        let builder = RecordingStreamBuilder::new(APPLICATION_ID).recording_name(name);
        if let (Some(url), false) = (&self.connect, self.spawn)
            && !viewer_listening(url)?
        {
            anyhow::bail!(
                "--connect {url}: no Rerun viewer is listening there (start one with `rerun`, or use --spawn)"
            );
        }
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        let rrd_file = match &self.file {
            Some(target) => {
                let file = RrdFile::create(target)?;
                sinks.push(Box::new(file.sink()));
                Some(file)
            }
            None => None,
        };
        if self.spawn {
            let options = rerun::SpawnOptions {
                wait_for_bind: true,
                ..Default::default()
            };
            rerun::spawn(&options).context(
                "cannot spawn a Rerun viewer (is `rerun` on PATH? pip install rerun-sdk==0.36.3)",
            )?;
            // A viewer that could not start (no display) would leave the stream waiting on it
            // for ever.
            if !viewer_listening(rerun::DEFAULT_CONNECT_URL)? {
                anyhow::bail!(
                    "--spawn: the Rerun viewer did not start (no display? DISPLAY and \
                     WAYLAND_DISPLAY are unset or unusable); record to the .rrd file and view \
                     it later with `rerun FILE.rrd`"
                );
            }
        }
        let viewer = if self.connect.is_some() || self.spawn {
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
            let (sink, link) = ViewerSink::new(rerun::sink::GrpcSink::new(uri));
            sinks.push(Box::new(sink));
            Some(link)
        } else {
            None
        };
        let stream = builder.set_sinks(sinks)?;
        for msg in layout.messages()? {
            stream.record_msg(msg);
        }
        Ok((stream, rrd_file, viewer))
    }
}

/// The application every recording belongs to.
const APPLICATION_ID: &str = "twmr_sim";

/// A viewer layout: a blueprint, made by `make` and named by `key` (the same key, the same
/// blueprint).
pub(super) struct Layout {
    pub key: String,
    pub make: fn(&str) -> Blueprint,
}

impl Layout {
    /// The blueprint's messages, made once per key and process: building a blueprint through
    /// Rerun (0.36.3) leaks a recording stream and its two threads (its memory sink holds its
    /// own stream), which a sweep of thousands of recorded runs would pile up.
    fn messages(&self) -> anyhow::Result<Vec<LogMsg>> {
        static MADE: Mutex<Vec<(String, Vec<LogMsg>)>> = Mutex::new(Vec::new());
        let mut made = lock(&MADE);
        if let Some((_, msgs)) = made.iter().find(|(k, _)| *k == self.key) {
            return Ok(msgs.clone());
        }
        let collected = Arc::new(Mutex::new(Vec::new()));
        {
            let stream = RecordingStreamBuilder::new(APPLICATION_ID)
                .set_sinks(vec![
                    Box::new(CollectSink(collected.clone())) as Box<dyn LogSink>
                ])?;
            (self.make)(&self.key).send(&stream, BlueprintActivation::default())?;
            stream.flush_blocking()?;
        }
        // Only the blueprint's own messages (with its activation), not the collecting stream's.
        let msgs: Vec<LogMsg> = std::mem::take(&mut *lock(&collected))
            .into_iter()
            .filter(|m| m.store_id().is_blueprint())
            .collect();
        made.push((self.key.clone(), msgs.clone()));
        Ok(msgs)
    }
}

/// Keeps every message it is sent.
struct CollectSink(Arc<Mutex<Vec<LogMsg>>>);

impl LogSink for CollectSink {
    fn send(&self, msg: LogMsg) {
        lock(&self.0).push(msg);
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), rerun::sink::SinkFlushError> {
        Ok(())
    }
}

/// The `.rrd` file a run records to.
#[derive(Debug, Clone)]
pub struct RrdTarget {
    /// The file to write (the output's temporary file).
    pub write_to: PathBuf,
    /// The name to give in messages (the output's final path).
    pub name: PathBuf,
}

/// An `.rrd` file written on Rerun's forwarding thread, with its first write error kept for
/// the run to report.
///
/// Rerun's own `FileSink` (0.36.3) writes on a thread of its own that ends at the first write
/// error (a full disk), after which its flush, and so the drop of the recording stream, waits
/// forever. Here a write error is stored, later messages are dropped, and the run ends with
/// the error naming the file.
#[derive(Clone)]
pub(super) struct RrdFile {
    shared: Arc<RrdShared>,
}

struct RrdShared {
    name: PathBuf,
    encoder: Mutex<Option<Encoder<BufWriter<File>>>>,
    error: Mutex<Option<String>>,
    failed: AtomicBool,
}

impl RrdFile {
    fn create(target: &RrdTarget) -> anyhow::Result<Self> {
        let name = &target.name;
        // The temporary file exists (created exclusively); it is opened, never created here.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .truncate(true)
            .open(&target.write_to)
            .with_context(|| format!("cannot write {}", name.display()))?;
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            BufWriter::new(file),
        )
        .with_context(|| format!("cannot write {}", name.display()))?;
        Ok(RrdFile {
            shared: Arc::new(RrdShared {
                name: name.clone(),
                encoder: Mutex::new(Some(encoder)),
                error: Mutex::new(None),
                failed: AtomicBool::new(false),
            }),
        })
    }

    fn sink(&self) -> RrdFileSink {
        RrdFileSink(self.clone())
    }

    /// The first write error, once a write has failed (the run should end).
    pub(super) fn error(&self) -> Option<String> {
        if !self.shared.failed.load(Ordering::Relaxed) {
            return None;
        }
        lock(&self.shared.error).clone()
    }

    /// Keeps the first error and stops writing.
    fn fail(&self, what: impl std::fmt::Display) {
        let mut error = lock(&self.shared.error);
        if error.is_none() {
            *error = Some(format!(
                "cannot write {}: {what}",
                self.shared.name.display()
            ));
        }
        self.shared.failed.store(true, Ordering::Relaxed);
        // Unwrapped without its footer: nothing more goes to a file that failed.
        if let Some(encoder) = lock(&self.shared.encoder).take() {
            encoder.into_inner().ok();
        }
    }

    /// Writes the footer and flushes the file; the first error of the whole recording, if any.
    /// Call after the stream has been flushed.
    pub(super) fn finish(&self) -> anyhow::Result<()> {
        let encoder = lock(&self.shared.encoder).take();
        if let Some(mut encoder) = encoder {
            let finished = encoder
                .finish()
                .map_err(|e| e.to_string())
                .and_then(|()| encoder.into_inner().map_err(|e| e.to_string()))
                .and_then(|w| w.into_inner().map_err(|e| e.error().to_string()))
                .and_then(|f| f.sync_all().map_err(|e| e.to_string()));
            if let Err(e) = finished {
                self.fail(e);
            }
        }
        match lock(&self.shared.error).clone() {
            Some(e) => Err(anyhow::anyhow!(e)),
            None => Ok(()),
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

struct RrdFileSink(RrdFile);

impl LogSink for RrdFileSink {
    fn send(&self, msg: LogMsg) {
        let appended = match lock(&self.0.shared.encoder).as_mut() {
            Some(encoder) => encoder.append(&msg).map(|_| ()),
            None => return,
        };
        if let Err(e) = appended {
            self.0.fail(e);
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), rerun::sink::SinkFlushError> {
        let flushed = match lock(&self.0.shared.encoder).as_mut() {
            Some(encoder) => encoder.flush_blocking(),
            None => return Ok(()),
        };
        flushed.map_err(|e| {
            self.0.fail(&e);
            rerun::sink::SinkFlushError::failed(e.to_string())
        })
    }
}

/// Whether a viewer listens at `url`: Rerun's gRPC sink would otherwise retry,
/// and block forever at the end of the run waiting to deliver.
fn viewer_listening(url: &str) -> anyhow::Result<bool> {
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
    Ok(addrs
        .iter()
        .any(|a| TcpStream::connect_timeout(a, timeout).is_ok()))
}

/// How long, over a whole recording, the stream may wait on a viewer that does not keep up
/// before the viewer is let go (and the rest of the recording goes to the file only).
const VIEWER_PATIENCE: Duration = Duration::from_secs(10);

/// Messages queued for the viewer beyond those Rerun's gRPC client holds (100).
const VIEWER_QUEUE: usize = 1024;

/// A live viewer fed from a queue and a thread of its own.
///
/// Rerun's stream hands each message to every sink in turn on one thread, and its gRPC sink
/// blocks while its queue is full: a viewer that stops reading would then hold up the `.rrd`
/// file too, which kept half of a 60 s run with the status `completed`. Here a full queue
/// waits at most [`VIEWER_PATIENCE`] over the whole recording (a slow viewer slows the run a
/// little and misses nothing); past that the viewer is let go, the messages it misses are
/// counted, and the file gets every message whatever the viewer does.
struct ViewerSink {
    queue: SyncSender<ViewerCmd>,
    link: ViewerLink,
    /// Patience left, shared by every send.
    patience: Mutex<Duration>,
}

enum ViewerCmd {
    Msg(LogMsg),
    Flush(SyncSender<Result<(), String>>, Duration),
}

/// What a run learns of its viewer.
#[derive(Clone, Default)]
pub(super) struct ViewerLink {
    missed: Arc<AtomicUsize>,
    let_go: Arc<AtomicBool>,
}

impl ViewerLink {
    /// Messages the viewer did not get, once it was let go.
    pub(super) fn missed(&self) -> usize {
        self.missed.load(Ordering::Relaxed)
    }
}

impl ViewerSink {
    fn new(grpc: rerun::sink::GrpcSink) -> (Self, ViewerLink) {
        let (queue, commands) = std::sync::mpsc::sync_channel(VIEWER_QUEUE);
        // The thread ends when the queue's sender is dropped, or with the process if the
        // viewer never takes what it was sent.
        std::thread::Builder::new()
            .name("twmr-viewer".into())
            .spawn(move || feed_viewer(grpc, commands))
            .ok();
        let link = ViewerLink::default();
        let sink = ViewerSink {
            queue,
            link: link.clone(),
            patience: Mutex::new(VIEWER_PATIENCE),
        };
        (sink, link)
    }

    /// Queues `cmd`, waiting while the queue is full for as long as patience lasts.
    fn queue(&self, mut cmd: ViewerCmd) -> bool {
        if self.link.let_go.load(Ordering::Relaxed) {
            return false;
        }
        let mut patience = lock(&self.patience);
        let start = Instant::now();
        loop {
            match self.queue.try_send(cmd) {
                Ok(()) => break,
                Err(TrySendError::Full(back)) if start.elapsed() < *patience => {
                    cmd = back;
                    std::thread::sleep(Duration::from_millis(1));
                }
                Err(_) => {
                    self.link.let_go.store(true, Ordering::Relaxed);
                    *patience = Duration::ZERO;
                    return false;
                }
            }
        }
        *patience = patience.saturating_sub(start.elapsed());
        true
    }
}

fn feed_viewer(grpc: rerun::sink::GrpcSink, commands: Receiver<ViewerCmd>) {
    for cmd in commands {
        match cmd {
            ViewerCmd::Msg(msg) => grpc.send(msg),
            ViewerCmd::Flush(done, timeout) => {
                done.send(grpc.flush_blocking(timeout).map_err(|e| e.to_string()))
                    .ok();
            }
        }
    }
}

impl LogSink for ViewerSink {
    fn send(&self, msg: LogMsg) {
        if !self.queue(ViewerCmd::Msg(msg)) {
            self.link.missed.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), rerun::sink::SinkFlushError> {
        // Never longer than the patience a run has for its viewer.
        let timeout = timeout.min(VIEWER_PATIENCE);
        let (done, result) = std::sync::mpsc::sync_channel(1);
        if !self.queue(ViewerCmd::Flush(done, timeout)) {
            return Err(rerun::sink::SinkFlushError::Timeout);
        }
        match result.recv_timeout(timeout + Duration::from_secs(1)) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(rerun::sink::SinkFlushError::failed(e)),
            Err(_) => {
                self.link.let_go.store(true, Ordering::Relaxed);
                Err(rerun::sink::SinkFlushError::Timeout)
            }
        }
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        // As Rerun's gRPC sink: a live stream.
        rerun::log::ChunkBatcherConfig::LOW_LATENCY
    }
}
