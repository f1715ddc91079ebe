//! The run log's files in a run folder beyond the CSV the core writes (`log.format`): the
//! MCAP file of a run or a fleet ([`ExtraLogs`]), and reading back whichever log a folder
//! has ([`read_run_log`]).

use std::path::{Path, PathBuf};

use crate::error::{Error, SimError};
use crate::log::Recording;
use crate::output::RunDir;
use crate::runner::RowSink;
use crate::scenario::{LogFormat, LogMode, Scenario};
use crate::scene::SceneDescription;

/// Refuses a format this build cannot write (before the folder is touched).
pub fn check_formats(sc: &Scenario) -> Result<(), Error> {
    for (format, built, feature) in [
        (LogFormat::Mcap, cfg!(feature = "mcap"), "mcap"),
        (LogFormat::Parquet, cfg!(feature = "parquet"), "parquet"),
    ] {
        if !built && sc.log.format.has(format) {
            return Err(Error::Option {
                option: format!("log.format = \"{feature}\""),
                reason: format!("this quadsim was built without the `{feature}` feature"),
            });
        }
    }
    Ok(())
}

/// The onboard cameras of a vehicle ([`crate::cameras::CameraRig`]), a
/// [`crate::runner::CameraSource`] the run renders at its control instants.
#[cfg(feature = "render")]
pub type CameraSink = Box<crate::cameras::CameraRig>;
/// The onboard cameras of a vehicle (without the `render` feature, never made).
#[cfg(not(feature = "render"))]
pub type CameraSink = Box<dyn crate::runner::CameraSource>;

/// The camera rig of vehicle `vehicle` (index and name) flying `sc` (a one-vehicle scenario or
/// a fleet vehicle's view, whose cameras see the fleet's other vehicles `peers`), writing into
/// `dir`; `None` without `[[sensors.camera]]`. The
/// renderers are opened here: call it before the folder is touched, so that a machine without
/// an adapter (or a build without the `render` feature) fails first.
pub fn open_cameras(
    sc: &Scenario,
    (scene, peers): (&SceneDescription, &[crate::scene::Peer<'_>]),
    vehicle: (u16, &str),
    dir: &Path,
) -> Result<Option<CameraSink>, Error> {
    #[cfg(feature = "render")]
    {
        Ok(crate::cameras::open_rig(sc, (scene, peers), vehicle, dir)?.map(Box::new))
    }
    #[cfg(not(feature = "render"))]
    {
        let _ = (scene, peers, vehicle, dir);
        if sc.sensors.camera.is_empty() {
            Ok(None)
        } else {
            Err(Error::Option {
                option: "sensors.camera".into(),
                reason: "this quadsim was built without rendering (the `render` feature)".into(),
            })
        }
    }
}

/// The camera rig of a vehicle flying `sc` (with `controller` on the plant named `plant`) for
/// a caller that wants the frames and no files (the Python bindings): rendered at the control
/// instants and shown to the controller, nothing written. `None` without `[[sensors.camera]]`.
///
/// # Errors
///
/// [`SimError::Camera`] (naming the scenario) when the cameras cannot be rendered here: no
/// software adapter, a mesh that cannot be read, or a build without the `render` feature.
pub fn open_camera_frames(sc: &Scenario, controller: &str, plant: &str) -> Result<Option<CameraSink>, SimError> {
    if sc.sensors.camera.is_empty() {
        return Ok(None);
    }
    let scene = SceneDescription::of(sc, controller, plant).map_err(|e| camera_error(sc, e))?;
    frames_only(sc, (&scene, &[]), (0, "vehicle"))
}

/// [`open_camera_frames`] for every vehicle of a fleet (`views`, named `names`, on the rigid
/// plant): entry `i` is vehicle `i`'s rig, whose cameras see the other vehicles, or `None`
/// when it has no camera.
///
/// # Errors
///
/// As [`open_camera_frames`].
pub fn open_fleet_camera_frames(views: &[Scenario], names: &[String]) -> Result<Vec<Option<CameraSink>>, SimError> {
    if views.iter().all(|v| v.sensors.camera.is_empty()) {
        return Ok(views.iter().map(|_| None).collect());
    }
    let scenes = views
        .iter()
        .map(|v| SceneDescription::of(v, "python", "rigid").map_err(|e| camera_error(v, e)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rigs = Vec::with_capacity(views.len());
    for (i, view) in views.iter().enumerate() {
        if view.sensors.camera.is_empty() {
            rigs.push(None);
            continue;
        }
        let peers: Vec<crate::scene::Peer<'_>> = (0..views.len())
            .filter(|j| *j != i)
            .map(|j| crate::scene::Peer {
                vehicle: j as u16,
                scene: &scenes[j],
                name: names.get(j).map_or("", String::as_str),
            })
            .collect();
        let name = names.get(i).map_or("vehicle", String::as_str);
        rigs.push(frames_only(view, (&scenes[i], &peers), (i as u16, name))?);
    }
    Ok(rigs)
}

/// The cameras' failure to open, as the scenario's error.
fn camera_error(sc: &Scenario, e: Error) -> SimError {
    SimError::Camera {
        path: sc.source.clone(),
        message: e.to_string(),
    }
}

/// The rig of `sc`'s cameras writing no files.
fn frames_only(
    sc: &Scenario,
    scene: (&SceneDescription, &[crate::scene::Peer<'_>]),
    vehicle: (u16, &str),
) -> Result<Option<CameraSink>, SimError> {
    let dir = sc.source.parent().unwrap_or(Path::new(""));
    let rig = open_cameras(sc, scene, vehicle, dir).map_err(|e| camera_error(sc, e))?;
    #[cfg(feature = "render")]
    let rig = rig.map(|r| Box::new(r.without_files()));
    Ok(rig)
}

/// The live view a run is served to (`quadsim run --live`; feature `live`: without it a type
/// without values, so `Option<&LiveView>` is always `None`).
#[cfg(feature = "live")]
pub type LiveView = crate::live::Live;
/// The live view a run is served to (`quadsim run --live`; feature `live`: without it a type
/// without values, so `Option<&LiveView>` is always `None`).
#[cfg(not(feature = "live"))]
pub type LiveView = std::convert::Infallible;

/// The log files of a run other than the CSV, open while it flies, and its live view.
#[derive(Debug, Default)]
pub struct ExtraLogs {
    #[cfg(feature = "mcap")]
    mcap: Option<crate::mcap_log::McapFile>,
    /// Each vehicle's `log.parquet` path, opened when its sinks are asked for.
    parquet: Vec<PathBuf>,
    /// The live view's pacer, given to the first vehicle's sinks.
    #[cfg(feature = "live")]
    pacer: std::cell::RefCell<Option<crate::live::LivePacer>>,
}

/// A vehicle of [`ExtraLogs::open`].
#[derive(Debug, Clone, Copy)]
pub struct LogVehicle<'a> {
    /// Its name in a fleet (`None`: the one vehicle of a run).
    pub name: Option<&'a str>,
    /// Its scene (airframe visuals and rotors).
    pub scene: &'a SceneDescription,
    /// Its run folder (its own files: `log.parquet`).
    pub dir: &'a Path,
}

impl ExtraLogs {
    /// Opens `log.mcap` in `dir` (one file of every vehicle) when the scenario asks for it and
    /// logs rows, and notes each vehicle's `log.parquet`; `world` gives the ground and
    /// obstacles. With `live`, the same messages as the MCAP's also go to the live view
    /// (whether or not the file is written), and the first vehicle's sinks pace the run.
    pub fn open(
        sc: &Scenario,
        dir: &RunDir,
        world: &SceneDescription,
        vehicles: &[LogVehicle<'_>],
        live: Option<&LiveView>,
    ) -> Result<ExtraLogs, Error> {
        let logging = sc.log.mode != LogMode::Summary;
        let parquet = if logging && sc.log.format.has(LogFormat::Parquet) {
            vehicles
                .iter()
                .map(|v| v.dir.join(LogFormat::Parquet.file_name()))
                .collect()
        } else {
            Vec::new()
        };
        let wanted = logging && sc.log.format.has(LogFormat::Mcap);
        #[cfg(feature = "mcap")]
        {
            use crate::mcap_log::{McapFile, SINGLE_VEHICLE, VehicleTopics};
            #[cfg(feature = "live")]
            let hub = live.map(crate::live::Live::hub);
            #[cfg(not(feature = "live"))]
            let hub: Option<crate::mcap_log::LiveHub> = live.map(|l| match *l {});
            let mcap = if wanted || hub.is_some() {
                let topics = vehicles
                    .iter()
                    .enumerate()
                    .map(|(i, v)| VehicleTopics {
                        name: v.name.unwrap_or(SINGLE_VEHICLE).to_string(),
                        scene: v.scene.clone(),
                        obstacles: i == 0,
                    })
                    .collect();
                let file = wanted.then(|| dir.file("log.mcap"));
                Some(McapFile::create_with(
                    file.as_deref(),
                    &sc.log.mcap,
                    world,
                    topics,
                    hub,
                )?)
            } else {
                None
            };
            Ok(ExtraLogs {
                mcap,
                parquet,
                #[cfg(feature = "live")]
                pacer: std::cell::RefCell::new(live.and_then(crate::live::Live::pacer)),
            })
        }
        #[cfg(not(feature = "mcap"))]
        {
            let _ = (dir, world, live);
            if wanted {
                check_formats(sc)?;
            }
            Ok(ExtraLogs { parquet })
        }
    }

    /// The sinks of vehicle `i` (none when no extra log is open); its `log.parquet` is
    /// created here.
    pub fn sinks(&self, i: usize) -> Result<Vec<Box<dyn RowSink>>, Error> {
        #[cfg_attr(not(any(feature = "mcap", feature = "parquet")), allow(unused_mut))]
        let mut out: Vec<Box<dyn RowSink>> = Vec::new();
        #[cfg(feature = "mcap")]
        if let Some(m) = &self.mcap {
            out.push(Box::new(m.vehicle(i)));
        }
        #[cfg(feature = "parquet")]
        if let Some(p) = self.parquet.get(i) {
            out.push(Box::new(crate::parquet_log::ParquetLog::create(p)?));
        }
        #[cfg(not(feature = "parquet"))]
        let _ = (i, &self.parquet);
        #[cfg(feature = "live")]
        if i == 0
            && let Some(p) = self.pacer.borrow_mut().take()
        {
            // Last: the other sinks have the row when the pacer holds it back.
            out.push(Box::new(p));
        }
        Ok(out)
    }

    /// Sends the frames of vehicle `i`'s cameras to `log.mcap` and the live view too, when
    /// either is open.
    pub fn attach_cameras(&self, i: usize, cameras: Option<&mut CameraSink>) {
        #[cfg(all(feature = "render", feature = "mcap"))]
        if let (Some(m), Some(c)) = (&self.mcap, cameras) {
            c.attach_mcap(m.camera_feed(i));
        }
        #[cfg(not(all(feature = "render", feature = "mcap")))]
        let _ = (i, cameras);
    }

    /// Runs `f` with `sinks` and vehicle `i`'s extra sinks, then closes the files. `f`'s error
    /// comes first; a file that could not be finished is an error after a good run.
    pub fn around<T>(
        self,
        sinks: &mut [&mut dyn RowSink],
        i: usize,
        f: impl FnOnce(&mut [&mut dyn RowSink]) -> Result<T, SimError>,
    ) -> Result<T, Error> {
        let mut mine = self.sinks(i)?;
        let mut all: Vec<&mut dyn RowSink> = Vec::with_capacity(sinks.len() + mine.len());
        for s in sinks.iter_mut() {
            all.push(&mut **s);
        }
        for s in mine.iter_mut() {
            all.push(s.as_mut());
        }
        let result = f(&mut all);
        drop(all);
        drop(mine);
        let value = result?;
        self.finish()?;
        Ok(value)
    }

    /// Closes the files (every sink of [`ExtraLogs::sinks`] must be dropped first).
    pub fn finish(self) -> Result<(), Error> {
        #[cfg(feature = "mcap")]
        if let Some(m) = self.mcap {
            m.finish()?;
        }
        Ok(())
    }
}

/// The log of the run folder `dir`: `log.csv` when there is one, else `log.mcap` (the
/// vehicle `vehicle`'s rows: `vehicle` for a one-vehicle run; a fleet vehicle's folder reads
/// its rows from the fleet's file two levels up). Returns the rows, whether a cut last line
/// was dropped, and the file read.
pub fn read_run_log(dir: &Path) -> Result<(Recording, bool, PathBuf), Error> {
    let csv = dir.join("log.csv");
    #[cfg(feature = "mcap")]
    if !csv.exists() {
        let (file, vehicle) = mcap_of(dir);
        if file.exists() {
            let mut all = crate::mcap_log::read_mcap(&file)?;
            let rec = all.remove(&vehicle).ok_or_else(|| SimError::RunFile {
                path: file.clone(),
                what: "MCAP log",
                message: format!("no rows of vehicle `{vehicle}` in it"),
            })?;
            return Ok((rec, false, file));
        }
    }
    // Neither file: the CSV's error names what is missing.
    let (rec, cut) = crate::log::read_csv_partial(&csv)?;
    Ok((rec, cut, csv))
}

/// The MCAP file holding the rows of the run folder `dir`, and the vehicle's topic prefix.
#[cfg(feature = "mcap")]
pub(crate) fn mcap_of(dir: &Path) -> (PathBuf, String) {
    let own = dir.join("log.mcap");
    if own.exists() {
        return (own, crate::mcap_log::SINGLE_VEHICLE.into());
    }
    // vehicles/<name> of a fleet folder.
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned());
    let fleet = dir
        .parent()
        .filter(|p| p.file_name().is_some_and(|n| n == "vehicles"))
        .and_then(Path::parent);
    match (fleet, name) {
        (Some(f), Some(n)) => (f.join("log.mcap"), n),
        _ => (own, crate::mcap_log::SINGLE_VEHICLE.into()),
    }
}
