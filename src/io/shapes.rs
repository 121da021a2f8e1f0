//! The beams' deflected shapes a run stores when asked (`slewlab run --save-shapes DT`, issue
//! 28), for `slewlab animate`: every node's deflection `w` in its beam's frame and the hub
//! angle, every `DT` seconds, beside the layout of the beams (`mesh/beam_nodes`,
//! `mesh/root_angle`).

use crate::sim::{RunInfo, Snapshot};

const CHUNK: usize = 64;

/// The shape datasets of a run file, and their buffers.
pub(super) struct ShapeSets {
    every: u64,
    /// Each node's `w` in the state vector ([`RunInfo::shape_dofs`]).
    dofs: Vec<usize>,
    nodes: usize,
    time: hdf5::Dataset,
    theta: hdf5::Dataset,
    w: hdf5::Dataset,
    buf_t: Vec<f64>,
    buf_theta: Vec<f64>,
    buf_w: Vec<f64>,
    written: usize,
    /// A free hub's position at each shape.
    hub: Option<HubTrack>,
}

/// Where a free hub's `hub/x` and `hub/y` sit in the model's signals, their shape datasets
/// and buffers.
type HubTrack = ([usize; 2], [hdf5::Dataset; 2], [Vec<f64>; 2]);

impl ShapeSets {
    /// Creates `shapes/{time, theta, w}` and the beams' layout, for a shape every `every`
    /// steps; returns also each dataset with its `units` and `description`, which the
    /// writer attaches as it does its own.
    #[allow(clippy::type_complexity)]
    pub(super) fn create(
        f: &hdf5::File,
        info: &RunInfo,
        every: u64,
    ) -> hdf5::Result<(Self, Vec<(hdf5::Dataset, &'static str, &'static str)>)> {
        let mut attrs = Vec::new();
        let nodes = info.node_x.len();
        let mesh = f.group("mesh")?;
        let bn: Vec<u64> = info.beam_nodes.iter().map(|&n| n as u64).collect();
        let ds = mesh
            .new_dataset::<u64>()
            .shape(bn.len())
            .create("beam_nodes")?;
        ds.write(&bn)?;
        attrs.push((
            ds,
            "1",
            "each beam's nodes in mesh/x and shapes/w, beam 1's first",
        ));
        let ds = mesh
            .new_dataset::<f64>()
            .shape(info.root_angles.len())
            .create("root_angle")?;
        ds.write(&info.root_angles)?;
        attrs.push((ds, "rad", "each beam's root angle in the hub frame"));
        let g = f.create_group("shapes")?;
        let series = |name: &str| g.new_dataset::<f64>().chunk(CHUNK).shape(0..).create(name);
        let time = series("time")?;
        attrs.push((time.clone(), "s", "time of each stored shape"));
        let theta = series("theta")?;
        attrs.push((theta.clone(), "rad", "hub angle at each stored shape"));
        let w = g
            .new_dataset::<f64>()
            .chunk((CHUNK, nodes.max(1)))
            .shape((0.., nodes))
            .create("w")?;
        attrs.push((w.clone(), "m", "deflection w at every node (mesh/x), one row per stored shape, each beam in its own frame (counterclockwise)"));
        let at = |path: &str| info.model_signals.iter().position(|m| m.0 == path);
        let hub = match (at("hub/x"), at("hub/y")) {
            (Some(ix), Some(iy)) => {
                let (hx, hy) = (series("hub_x")?, series("hub_y")?);
                attrs.push((
                    hx.clone(),
                    "m",
                    "a free hub centre's inertial x at each stored shape",
                ));
                attrs.push((
                    hy.clone(),
                    "m",
                    "a free hub centre's inertial y at each stored shape",
                ));
                Some(([ix, iy], [hx, hy], [Vec::new(), Vec::new()]))
            }
            _ => None,
        };
        let sets = Self {
            every,
            dofs: info.shape_dofs.clone(),
            nodes,
            time,
            theta,
            w,
            buf_t: Vec::new(),
            buf_theta: Vec::new(),
            buf_w: Vec::new(),
            written: 0,
            hub,
        };
        Ok((sets, attrs))
    }

    /// Keeps the shape of a step that falls on the interval.
    pub(super) fn push(&mut self, s: &Snapshot) -> hdf5::Result<()> {
        if !s.step.is_multiple_of(self.every) {
            return Ok(());
        }
        self.buf_t.push(s.time);
        self.buf_theta.push(s.theta);
        self.buf_w.extend(self.dofs.iter().map(|&i| s.q[i]));
        if let Some((at, _, bufs)) = &mut self.hub {
            for (b, &i) in bufs.iter_mut().zip(at.iter()) {
                b.push(s.model_signals[i]);
            }
        }
        if self.buf_t.len() >= CHUNK {
            self.flush()?;
        }
        Ok(())
    }

    pub(super) fn flush(&mut self) -> hdf5::Result<()> {
        let n = self.buf_t.len();
        if n == 0 {
            return Ok(());
        }
        let (a, b) = (self.written, self.written + n);
        for (ds, buf) in [(&self.time, &self.buf_t), (&self.theta, &self.buf_theta)] {
            ds.resize(b)?;
            ds.write_slice(&buf[..], a..b)?;
        }
        if let Some((_, sets, bufs)) = &mut self.hub {
            for (ds, buf) in sets.iter().zip(bufs.iter_mut()) {
                ds.resize(b)?;
                ds.write_slice(&buf[..], a..b)?;
                buf.clear();
            }
        }
        self.w.resize((b, self.nodes))?;
        let arr = ndarray::ArrayView2::from_shape((n, self.nodes), &self.buf_w[..])
            .expect("rows x nodes");
        self.w.write_slice(arr, (a..b, 0..self.nodes))?;
        self.buf_t.clear();
        self.buf_theta.clear();
        self.buf_w.clear();
        self.written = b;
        Ok(())
    }
}

/// The stored shapes of a run file, as `slewlab animate` reads them.
#[derive(Debug, Clone)]
pub struct Shapes {
    pub time: Vec<f64>,
    pub theta: Vec<f64>,
    /// One row of every node's `w` per stored shape.
    pub w: Vec<Vec<f64>>,
    /// Node positions from the hub centre along each beam.
    pub x: Vec<f64>,
    pub beam_nodes: Vec<usize>,
    pub root_angle: Vec<f64>,
    /// A free hub centre's inertial position at each shape (`shapes/hub_x`, `hub_y`).
    pub hub: Option<(Vec<f64>, Vec<f64>)>,
}

impl Shapes {
    /// Reads the shapes of the run file `path`; the error says what is missing.
    pub fn read(path: &std::path::Path) -> Result<Self, String> {
        let f =
            hdf5::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
        if f.group("shapes").is_err() {
            return Err(format!(
                "{} has no stored shapes (`shapes/`): run the scenario with --save-shapes DT",
                path.display()
            ));
        }
        let get = |name: &str| -> Result<Vec<f64>, String> {
            f.dataset(name)
                .and_then(|d| d.read_raw::<f64>())
                .map_err(|e| format!("{}: {name}: {e}", path.display()))
        };
        let (time, theta, x) = (get("shapes/time")?, get("shapes/theta")?, get("mesh/x")?);
        let w2 = f
            .dataset("shapes/w")
            .and_then(|d| d.read_2d::<f64>())
            .map_err(|e| format!("{}: shapes/w: {e}", path.display()))?;
        let beam_nodes: Vec<usize> = f
            .dataset("mesh/beam_nodes")
            .and_then(|d| d.read_raw::<u64>())
            .map_err(|e| format!("{}: mesh/beam_nodes: {e}", path.display()))?
            .into_iter()
            .map(|n| n as usize)
            .collect();
        let root_angle = get("mesh/root_angle")?;
        let w: Vec<Vec<f64>> = w2.rows().into_iter().map(|r| r.to_vec()).collect();
        let hub = match f.link_exists("shapes/hub_x") {
            true => Some((get("shapes/hub_x")?, get("shapes/hub_y")?)),
            false => None,
        };
        let hub_ok = hub.as_ref().is_none_or(|(hx, hy)| {
            hx.len() == time.len()
                && hy.len() == time.len()
                && hx.iter().chain(hy).all(|v| v.is_finite())
        });
        if !hub_ok
            || w.len() != time.len()
            || theta.len() != time.len()
            || time.is_empty()
            || w.first().is_some_and(|r| r.len() != x.len())
            || beam_nodes.iter().sum::<usize>() != x.len()
            || beam_nodes.len() != root_angle.len()
            || beam_nodes.iter().any(|&n| n < 2)
            || !time
                .iter()
                .chain(&theta)
                .chain(&x)
                .chain(&root_angle)
                .chain(w.iter().flatten())
                .all(|v| v.is_finite())
        {
            return Err(format!(
                "{}: shapes/ and mesh/ do not agree in size, a beam has fewer than 2 nodes, or a value is not finite",
                path.display()
            ));
        }
        Ok(Self {
            hub,
            time,
            theta,
            w,
            x,
            beam_nodes,
            root_angle,
        })
    }
}
