//! [`McapFile`], one `log.mcap` written on a thread of its own, and [`McapLog`], the row sink of
//! one vehicle feeding it (a fleet's vehicles feed one file).
//!
//! The simulation hands chunks of rows over a bounded channel (the log never drops a row; a
//! slow disk holds the simulation up, as the CSV log does); the writer thread splits each row
//! into its messages ([`super::topics::Plan`]), encodes them ([`super::proto`]) and writes them
//! with the `mcap` crate: zstd chunks, message indexes (Foxglove reads a chunk through them),
//! compression on one zstd worker thread beside the writer (a fixed worker count: the same
//! bytes on every run). Log and publish times are the simulation time in ns; nothing
//! reads the clock, so a rerun writes the same bytes.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use foxglove::Encode;
use foxglove::messages::{
    CameraCalibration, FrameTransform, FrameTransforms, Quaternion, RawImage, SceneEntity, SceneUpdate, Vector3,
};
use quadsim_core::log::{ColumnInfo, obstacle_columns};
use quadsim_core::scenario::{McapConfig, McapPrecision};

use super::camera::{self, CameraImage};
use super::out::{Outputs, Result2};
use super::scene::{self, WORLD};
use super::topics::{Plan, PoseColumns};
use super::{COLUMN_INDEX_KEY, COLUMNS_KEY, nanos, proto};
use crate::error::SimError;
use crate::runner::RowSink;
use crate::scene::SceneDescription;

/// Rows per chunk handed to the writer thread.
const CHUNK_ROWS: usize = 256;
/// Chunks waiting for the writer (bounds the memory a slow disk can hold up).
const CHUNKS_IN_FLIGHT: usize = 4;
/// With a live view, a chunk also goes once its first row is this old (wall time), so that a
/// viewer sees a paced run's rows as they come.
const LIVE_CHUNK_AGE: std::time::Duration = std::time::Duration::from_millis(10);
/// Chunks waiting for the writer with a live view (a paced run sends small ones).
const LIVE_CHUNKS_IN_FLIGHT: usize = 64;
/// Uncompressed size of an MCAP chunk, bytes.
const MCAP_CHUNK_BYTES: u64 = 4 << 20;
/// Spacing of the reference path's points, s.
const REFERENCE_EVERY_S: f64 = 0.05;
/// Most points of a reference path.
const MAX_REFERENCE_POINTS: usize = 20_000;

/// What a vehicle's sink sends the writer.
enum Message {
    /// The vehicle's columns, once, before its rows.
    Columns(usize, Vec<String>),
    /// Rows of that vehicle, one after the other.
    Rows(usize, Vec<f64>),
    /// A camera frame of that vehicle.
    Image(usize, Box<CameraImage>),
    /// Answer once everything before is done (a live run's channels are advertised before
    /// its first row).
    Sync(std::sync::mpsc::Sender<()>),
    /// The end: write the summary and close (whatever senders are still alive, such as a
    /// camera rig dropped after the file).
    Finish,
}

/// A vehicle of the file, as the caller describes it.
#[derive(Debug, Clone)]
pub struct VehicleTopics {
    /// Topic prefix and frame name: `vehicle` for a one-vehicle run, the vehicle's name in a
    /// fleet (topics `/<name>/state`, ..., frame `<name>`).
    pub name: String,
    /// Its airframe and rotors, drawn in its frame.
    pub scene: SceneDescription,
    /// Whether its rows carry the dynamic obstacles' poses for the file (one vehicle of a
    /// fleet does: every vehicle's log has the same obstacle columns).
    pub obstacles: bool,
}

/// A `log.mcap` being written; see the module documentation.
pub struct McapFile {
    path: PathBuf,
    vehicles: usize,
    live: bool,
    /// The live view's hub when there is no file: rows nobody watches are not sent.
    live_only: Option<LiveHub>,
    tx: Option<SyncSender<Message>>,
    thread: Option<JoinHandle<Result<(), String>>>,
}

impl std::fmt::Debug for McapFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapFile")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

impl McapFile {
    /// Creates `path` (a fresh file: never through a planted symlink) for `vehicles`, writes
    /// the world's scene, and starts the writer thread. `world` gives the ground and
    /// obstacles.
    pub fn create(
        path: &Path,
        config: &McapConfig,
        world: &SceneDescription,
        vehicles: Vec<VehicleTopics>,
    ) -> Result<McapFile, SimError> {
        Self::create_with(Some(path), config, world, vehicles, None)
    }

    /// [`McapFile::create`] into the file `path` (`None`: no file), the same records also
    /// published to `live` (the live view's hub, feature `live`).
    pub fn create_with(
        path: Option<&Path>,
        config: &McapConfig,
        world: &SceneDescription,
        vehicles: Vec<VehicleTopics>,
        live: Option<LiveHub>,
    ) -> Result<McapFile, SimError> {
        let label = path.map_or_else(|| PathBuf::from("live view"), Path::to_path_buf);
        let file = match path {
            Some(path) => {
                let file = crate::output::create_fresh(path).map_err(|e| io_error(path, e))?;
                let options = mcap::WriteOptions::new()
                    .compression(Some(mcap::Compression::Zstd))
                    .compression_level(config.compression_level)
                    .compression_threads(0)
                    .chunk_size(Some(MCAP_CHUNK_BYTES))
                    .profile("")
                    .library(format!("quadsim {}", env!("CARGO_PKG_VERSION")));
                Some(options.create(BufWriter::new(file)).map_err(|e| io_error(path, e))?)
            }
            None => None,
        };
        let is_live = live.is_some();
        let live_only = if file.is_none() { live.clone() } else { None };
        let in_flight = if live.is_some() {
            LIVE_CHUNKS_IN_FLIGHT
        } else {
            CHUNKS_IN_FLIGHT
        };
        #[cfg(feature = "live")]
        let out = Outputs::new(file, live);
        #[cfg(not(feature = "live"))]
        let out = {
            let _: Option<LiveHub> = live;
            Outputs::new(file)
        };
        let path = label;
        let path = path.as_path();
        let dynamic = obstacle_columns::dynamic_obstacle_names(&world.obstacles);
        let mut state = Writer {
            out,
            precision: config.precision,
            transform_every_s: 1.0 / config.transform_hz,
            scene_channel: 0,
            scene_sequence: 0,
            tf_schema: 0,
            dynamic,
            vehicles: vehicles.iter().map(|v| VehicleState::new(v.clone())).collect(),
            buf: Vec::new(),
        };
        state.start(world).map_err(|e| io_error(path, e))?;
        let (tx, rx) = sync_channel(in_flight);
        let thread = std::thread::Builder::new()
            .name("mcap-log".into())
            .spawn(move || state.run(rx))
            .map_err(|e| io_error(path, e))?;
        Ok(McapFile {
            path: path.to_path_buf(),
            vehicles: vehicles.len(),
            live: is_live,
            live_only,
            tx: Some(tx),
            thread: Some(thread),
        })
    }

    /// The row sink of vehicle `index` (in the order given to [`McapFile::create`]).
    pub fn vehicle(&self, index: usize) -> McapLog {
        debug_assert!(index < self.vehicles);
        McapLog {
            tx: self.tx.clone(),
            index,
            width: 0,
            live: self.live,
            live_only: self.live_only.clone(),
            started: None,
            chunk: Vec::new(),
            path: self.path.clone(),
        }
    }

    /// The camera frames of vehicle `index` (topics `/<v>/camera/<c>/...`, see [`CameraImage`]).
    pub fn camera_feed(&self, index: usize) -> CameraFeed {
        CameraFeed {
            tx: self.tx.clone(),
            index,
            path: self.path.clone(),
        }
    }

    /// Waits for every row sent so far (each vehicle's [`McapLog`] finished or dropped), then
    /// writes the file's summary and closes it.
    pub fn finish(mut self) -> Result<(), SimError> {
        if let Some(tx) = self.tx.take() {
            let _ = tx.send(Message::Finish);
        }
        let result = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err("the MCAP writer thread panicked".into()),
            None => Ok(()),
        };
        result.map_err(|e| io_error(&self.path, e))
    }
}

impl Drop for McapFile {
    fn drop(&mut self) {
        if let Some(tx) = self.tx.take() {
            let _ = tx.send(Message::Finish);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// One vehicle's camera frames into an [`McapFile`].
#[derive(Debug)]
pub struct CameraFeed {
    tx: Option<SyncSender<Message>>,
    index: usize,
    path: PathBuf,
}

impl CameraFeed {
    /// Hands a frame to the writer (it waits when the writer is behind, as rows do).
    pub fn send(&mut self, image: CameraImage) -> Result<(), SimError> {
        let Some(tx) = &self.tx else { return Ok(()) };
        tx.send(Message::Image(self.index, Box::new(image))).map_err(|_| {
            self.tx = None;
            io_error(
                &self.path,
                "the MCAP writer stopped (see the error at the end of the run)",
            )
        })
    }
}

/// One vehicle's rows into an [`McapFile`] (a [`RowSink`]).
pub struct McapLog {
    tx: Option<SyncSender<Message>>,
    index: usize,
    width: usize,
    /// Whether chunks also go by age ([`LIVE_CHUNK_AGE`]).
    live: bool,
    /// When the chunk's first row came (live only).
    started: Option<std::time::Instant>,
    /// See [`McapFile`]'s field.
    #[cfg_attr(not(feature = "live"), allow(dead_code))]
    live_only: Option<LiveHub>,
    chunk: Vec<f64>,
    path: PathBuf,
}

impl std::fmt::Debug for McapLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("index", &self.index)
            .finish_non_exhaustive()
    }
}

impl McapLog {
    fn send(&mut self, m: Message) -> Result<(), SimError> {
        let Some(tx) = &self.tx else { return Ok(()) };
        tx.send(m).map_err(|_| {
            self.tx = None;
            io_error(
                &self.path,
                "the MCAP writer stopped (see the error at the end of the run)",
            )
        })
    }

    fn send_chunk(&mut self) -> Result<(), SimError> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let rows = std::mem::replace(&mut self.chunk, Vec::with_capacity(CHUNK_ROWS * self.width));
        self.send(Message::Rows(self.index, rows))
    }
}

impl RowSink for McapLog {
    fn columns(&mut self, columns: &[String]) -> Result<(), SimError> {
        self.width = columns.len();
        self.chunk = Vec::with_capacity(CHUNK_ROWS * self.width);
        self.send(Message::Columns(self.index, columns.to_vec()))?;
        if self.live {
            // The vehicle's channels are advertised to viewers before its first row.
            let (tx, rx) = std::sync::mpsc::channel();
            self.send(Message::Sync(tx))?;
            let _ = rx.recv();
        }
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        #[cfg(feature = "live")]
        if let Some(hub) = &self.live_only
            && !hub.has_subscriptions()
        {
            // A live view nobody watches, and no file: the row would go nowhere.
            return Ok(());
        }
        self.chunk.extend_from_slice(row);
        let full = self.chunk.len() >= CHUNK_ROWS * self.width.max(1);
        let old = self.live
            && *self.started.get_or_insert_with(std::time::Instant::now) + LIVE_CHUNK_AGE <= std::time::Instant::now();
        if full || old {
            self.started = None;
            self.send_chunk()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), SimError> {
        let r = self.send_chunk();
        self.tx = None;
        r
    }
}

impl Drop for McapLog {
    fn drop(&mut self) {
        // A run that ended in an error still leaves its rows so far in the file.
        let _ = self.send_chunk();
    }
}

/// The live view's hub a file's records are also published to (feature `live`; without it,
/// never anything).
#[cfg(feature = "live")]
pub type LiveHub = std::sync::Arc<crate::live::Hub>;
/// The live view's hub a file's records are also published to (feature `live`; without it,
/// never anything).
#[cfg(not(feature = "live"))]
pub type LiveHub = std::convert::Infallible;

/// A scalar topic's channel and field layout.
struct Channel {
    id: u16,
    columns: Vec<usize>,
    sequence: u32,
}

/// The writer's view of one vehicle.
struct VehicleState {
    topics: VehicleTopics,
    plan: Option<Plan>,
    channels: Vec<Channel>,
    tf: u16,
    tf_sequence: u32,
    transforms_done: u64,
    reference: Vec<[f64; 3]>,
    reference_cols: Option<[usize; 3]>,
    next_reference_s: f64,
    obstacle_cols: Vec<(String, [usize; 7])>,
    /// Each camera's channels: name, image, depth, segmentation, calibration.
    cameras: Vec<(String, [u16; 4], [u32; 4])>,
    /// Frames that came before the vehicle's columns (the cameras render at the first control
    /// instant, before the first row), written once its channels exist.
    early_images: Vec<CameraImage>,
}

impl VehicleState {
    fn new(topics: VehicleTopics) -> Self {
        Self {
            topics,
            plan: None,
            channels: Vec::new(),
            tf: 0,
            tf_sequence: 0,
            transforms_done: 0,
            reference: Vec::new(),
            reference_cols: None,
            next_reference_s: 0.0,
            obstacle_cols: Vec::new(),
            cameras: Vec::new(),
            early_images: Vec::new(),
        }
    }
}

/// The writer thread's state.
struct Writer {
    out: Outputs,
    precision: McapPrecision,
    transform_every_s: f64,
    scene_channel: u16,
    scene_sequence: u32,
    tf_schema: u16,
    dynamic: Vec<String>,
    vehicles: Vec<VehicleState>,
    buf: Vec<u8>,
}

fn schema_of<T: Encode>() -> foxglove::Schema {
    T::get_schema().expect("foxglove's well-known messages have schemas")
}

impl Writer {
    fn add_schema<T: Encode>(&mut self) -> Result2<u16> {
        let s = schema_of::<T>();
        self.out.add_schema(&s.name, &s.encoding, &s.data)
    }

    fn write(&mut self, channel: u16, sequence: u32, t_s: f64, data: &[u8]) -> Result2<()> {
        self.out.write(channel, sequence, nanos(t_s), data)
    }

    fn write_scene(&mut self, entities: Vec<SceneEntity>, t_s: f64) -> Result2<()> {
        let update = SceneUpdate {
            deletions: vec![],
            entities,
        };
        let mut data = Vec::new();
        update.encode(&mut data).map_err(|e| e.to_string())?;
        let (ch, seq) = (self.scene_channel, self.scene_sequence);
        self.scene_sequence += 1;
        self.write(ch, seq, t_s, &data)
    }

    /// The metadata record, the scene and transform schemas, and the world's scene at t = 0.
    fn start(&mut self, world: &SceneDescription) -> Result2<()> {
        let mut meta = BTreeMap::new();
        meta.insert("quadsim_version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        meta.insert("scenario".to_string(), world.scenario.clone());
        meta.insert("controller".to_string(), world.controller.clone());
        meta.insert("plant".to_string(), world.plant.clone());
        meta.insert(
            "vehicles".to_string(),
            serde_json::to_string(&self.vehicles.iter().map(|v| v.topics.name.clone()).collect::<Vec<_>>())
                .unwrap_or_default(),
        );
        self.out.metadata("quadsim", meta)?;
        let scene_schema = self.add_schema::<SceneUpdate>()?;
        let mut scene_meta = BTreeMap::new();
        scene_meta.insert("frame".to_string(), WORLD.to_string());
        scene_meta.insert("units".to_string(), "m, rad".to_string());
        self.scene_channel = self.out.add_channel(scene_schema, "/scene", "protobuf", &scene_meta)?;
        self.tf_schema = self.add_schema::<FrameTransforms>()?;
        let dynamic = self.dynamic.clone();
        self.write_scene(scene::world_entities(world, &dynamic), 0.0)
    }

    fn run(mut self, rx: Receiver<Message>) -> Result2<()> {
        let mut error: Option<String> = None;
        for m in rx {
            if matches!(m, Message::Finish) {
                break;
            }
            if error.is_some() {
                continue;
            }
            let r = match m {
                Message::Finish => Ok(()),
                Message::Sync(tx) => {
                    let _ = tx.send(());
                    Ok(())
                }
                Message::Columns(v, cols) => self.columns(v, &cols),
                Message::Rows(v, rows) => self.rows(v, &rows),
                Message::Image(v, image) => self.image(v, *image),
            };
            error = r.err();
        }
        if let Some(e) = error {
            return Err(e);
        }
        self.references()?;
        self.out.finish()
    }

    /// A vehicle's channels and its entity in the scene.
    fn columns(&mut self, v: usize, columns: &[String]) -> Result2<()> {
        let plan = Plan::of(columns).ok_or("the log has no `t` column")?;
        let name = self.vehicles[v].topics.name.clone();
        let mut channels = Vec::new();
        for topic in &plan.topics {
            let schema_name = format!("{}.{}", proto::PACKAGE, topic.kind.message());
            let data = proto::descriptor(topic.kind.message(), &topic.fields, self.precision);
            let schema = self.out.add_schema(&schema_name, "protobuf", &data)?;
            let index: Vec<usize> = std::iter::once(plan.t).chain(topic.columns.iter().copied()).collect();
            let meta = channel_metadata(&topic.fields, &index, &name);
            let id = self
                .out
                .add_channel(schema, &format!("/{name}/{}", topic.kind.topic()), "protobuf", &meta)?;
            channels.push(Channel {
                id,
                columns: topic.columns.clone(),
                sequence: 0,
            });
        }
        let mut tf_meta = BTreeMap::new();
        tf_meta.insert("frame".to_string(), format!("{WORLD} -> {name}"));
        tf_meta.insert("units".to_string(), "m".to_string());
        let tf = self
            .out
            .add_channel(self.tf_schema, &format!("/{name}/tf"), "protobuf", &tf_meta)?;
        let index = |n: &str| columns.iter().position(|c| quadsim_core::log::base_name(c) == n);
        let obstacle_cols = if self.vehicles[v].topics.obstacles {
            self.dynamic
                .iter()
                .filter_map(|o| {
                    let col = |s: &str| index(&format!("{}{o}_{s}", obstacle_columns::PREFIX));
                    Some((
                        o.clone(),
                        [
                            col("x")?,
                            col("y")?,
                            col("z")?,
                            col("qw")?,
                            col("qx")?,
                            col("qy")?,
                            col("qz")?,
                        ],
                    ))
                })
                .collect()
        } else {
            Vec::new()
        };
        let entity = scene::vehicle_entity(&self.vehicles[v].topics.scene, &name);
        let state = &mut self.vehicles[v];
        state.reference_cols = (|| Some([index("ref_x")?, index("ref_y")?, index("ref_z")?]))();
        state.plan = Some(plan);
        state.channels = channels;
        state.tf = tf;
        state.obstacle_cols = obstacle_cols;
        let early = std::mem::take(&mut state.early_images);
        self.write_scene(vec![entity], 0.0)?;
        for img in early {
            self.image(v, img)?;
        }
        Ok(())
    }

    fn rows(&mut self, v: usize, rows: &[f64]) -> Result2<()> {
        let Some(plan) = self.vehicles[v].plan.take() else {
            return Err("rows before columns".into());
        };
        let width = self.values_width(&plan);
        let r = rows.chunks_exact(width).try_for_each(|row| self.row(v, &plan, row));
        self.vehicles[v].plan = Some(plan);
        r
    }

    fn values_width(&self, plan: &Plan) -> usize {
        1 + plan.topics.iter().map(|t| t.columns.len()).sum::<usize>()
    }

    fn row(&mut self, v: usize, plan: &Plan, row: &[f64]) -> Result2<()> {
        let t = row[plan.t];
        for k in 0..self.vehicles[v].channels.len() {
            let ch = &self.vehicles[v].channels[k];
            if !self.out.wanted(ch.id) {
                continue;
            }
            let mut buf = std::mem::take(&mut self.buf);
            proto::encode(t, ch.columns.iter().map(|&i| row[i]), self.precision, &mut buf);
            let (id, seq) = (ch.id, ch.sequence);
            self.vehicles[v].channels[k].sequence = seq.wrapping_add(1);
            let r = self.write(id, seq, t, &buf);
            self.buf = buf;
            r?;
        }
        let state = &mut self.vehicles[v];
        if let Some([x, y, z]) = state.reference_cols
            && t + 1e-9 >= state.next_reference_s
            && state.reference.len() < MAX_REFERENCE_POINTS
        {
            let p = [row[x], row[y], row[z]];
            if p.iter().all(|c| c.is_finite()) {
                state.reference.push(p);
            }
            state.next_reference_s += REFERENCE_EVERY_S;
        }
        let due = (state.transforms_done as f64) * self.transform_every_s;
        if t + 1e-9 >= due {
            state.transforms_done = (t / self.transform_every_s + 1e-6).floor() as u64 + 1;
            self.transforms(v, plan.pose, t, row)?;
        }
        if v == 0 {
            self.out.time(nanos(t));
        }
        Ok(())
    }

    fn transforms(&mut self, v: usize, pose: Option<PoseColumns>, t: f64, row: &[f64]) -> Result2<()> {
        let state = &self.vehicles[v];
        let mut transforms = Vec::new();
        let tf = |child: String, p: [usize; 3], q: [usize; 4]| FrameTransform {
            timestamp: Some(scene::timestamp(t)),
            parent_frame_id: WORLD.into(),
            child_frame_id: child,
            translation: Some(Vector3 {
                x: row[p[0]],
                y: row[p[1]],
                z: row[p[2]],
            }),
            rotation: Some(Quaternion {
                w: row[q[0]],
                x: row[q[1]],
                y: row[q[2]],
                z: row[q[3]],
            }),
        };
        if let Some(pose) = pose {
            transforms.push(tf(state.topics.name.clone(), pose.position, pose.attitude));
        }
        for (name, c) in &state.obstacle_cols {
            transforms.push(tf(
                scene::obstacle_frame(name),
                [c[0], c[1], c[2]],
                [c[3], c[4], c[5], c[6]],
            ));
        }
        if transforms.is_empty() || !self.out.wanted(state.tf) {
            return Ok(());
        }
        let mut data = Vec::new();
        FrameTransforms { transforms }
            .encode(&mut data)
            .map_err(|e| e.to_string())?;
        let (id, seq) = (state.tf, state.tf_sequence);
        self.vehicles[v].tf_sequence = seq.wrapping_add(1);
        self.write(id, seq, t, &data)
    }

    /// A camera frame: its channels (made at its first frame, with the mount's transform),
    /// then the images the camera records and its calibration.
    fn image(&mut self, v: usize, img: CameraImage) -> Result2<()> {
        if self.vehicles[v].plan.is_none() {
            self.vehicles[v].early_images.push(img);
            return Ok(());
        }
        let name = self.vehicles[v].topics.name.clone();
        let frame = camera::frame_id(&name, &img.camera);
        let k = match self.vehicles[v].cameras.iter().position(|c| c.0 == img.camera) {
            Some(k) => k,
            None => {
                let raw = self.add_schema::<RawImage>()?;
                let cal = self.add_schema::<CameraCalibration>()?;
                let mut meta = BTreeMap::new();
                meta.insert("frame".to_string(), frame.clone());
                let mut ids = [0u16; 4];
                for (i, (what, schema, unit)) in [
                    ("image", raw, "rgb8"),
                    ("depth", raw, "m (32FC1, +inf: no return)"),
                    ("segmentation", raw, "label (16UC1, see camera_<name>.json)"),
                    ("calibration", cal, "px"),
                ]
                .into_iter()
                .enumerate()
                {
                    meta.insert("unit".to_string(), unit.to_string());
                    ids[i] =
                        self.out
                            .add_channel(schema, &camera::topic(&name, &img.camera, what), "protobuf", &meta)?;
                }
                let mut data = Vec::new();
                FrameTransforms {
                    transforms: vec![camera::mount_transform(&img, &name, &frame)],
                }
                .encode(&mut data)
                .map_err(|e| e.to_string())?;
                let (tf, seq) = (self.vehicles[v].tf, self.vehicles[v].tf_sequence);
                self.vehicles[v].tf_sequence = seq.wrapping_add(1);
                self.write(tf, seq, 0.0, &data)?;
                self.vehicles[v].cameras.push((img.camera.clone(), ids, [0; 4]));
                self.vehicles[v].cameras.len() - 1
            }
        };
        let (ids, seqs) = (self.vehicles[v].cameras[k].1, self.vehicles[v].cameras[k].2);
        let mut messages: Vec<(usize, Vec<u8>)> = Vec::new();
        let mut encode = |i: usize, m: &dyn Fn() -> RawImage| -> Result2<()> {
            let mut data = Vec::new();
            m().encode(&mut data).map_err(|e| e.to_string())?;
            messages.push((i, data));
            Ok(())
        };
        if let Some(rgb) = &img.rgb
            && self.out.wanted(ids[0])
        {
            encode(0, &|| camera::raw_image(&img, &frame, "rgb8", 3, rgb.clone()))?;
        }
        if let Some(d) = &img.depth_m
            && self.out.wanted(ids[1])
        {
            encode(1, &|| {
                camera::raw_image(&img, &frame, "32FC1", 4, camera::le_bytes(d, f32::to_le_bytes))
            })?;
        }
        if let Some(s) = &img.segmentation
            && self.out.wanted(ids[2])
        {
            encode(2, &|| {
                camera::raw_image(&img, &frame, "16UC1", 2, camera::le_bytes(s, u16::to_le_bytes))
            })?;
        }
        if self.out.wanted(ids[3]) {
            let mut data = Vec::new();
            camera::calibration(&img, &frame)
                .encode(&mut data)
                .map_err(|e| e.to_string())?;
            messages.push((3, data));
        }
        for (i, data) in messages {
            self.write(ids[i], seqs[i], img.t_s, &data)?;
            self.vehicles[v].cameras[k].2[i] = seqs[i].wrapping_add(1);
        }
        Ok(())
    }

    /// Each vehicle's reference path, as flown, in the scene at t = 0.
    fn references(&mut self) -> Result2<()> {
        let entities: Vec<SceneEntity> = self
            .vehicles
            .iter()
            .filter(|v| v.reference.len() >= 2)
            .map(|v| scene::reference_entity(&v.topics.name, &v.reference))
            .collect();
        if entities.is_empty() {
            return Ok(());
        }
        self.write_scene(entities, 0.0)
    }
}

/// A scalar channel's metadata: each field's unit (`unit.<name>`), the whole list with the
/// meanings (`columns`, JSON as in `log.columns.json`), each field's column in the CSV log
/// (`column_index`, JSON), the vehicle's frame.
fn channel_metadata(fields: &[ColumnInfo], index: &[usize], frame: &str) -> BTreeMap<String, String> {
    let mut meta = BTreeMap::new();
    meta.insert(
        COLUMN_INDEX_KEY.into(),
        serde_json::to_string(index).unwrap_or_default(),
    );
    for f in fields {
        meta.insert(format!("unit.{}", f.name), f.unit.clone());
    }
    meta.insert(COLUMNS_KEY.into(), serde_json::to_string(fields).unwrap_or_default());
    meta.insert("frame".into(), frame.into());
    meta
}
