//! `coaxsim.Fleet`: n vehicles stepped in one call from a (n, 4) array, in parallel, with no
//! Python object per vehicle.

use coaxsim::model::batch::{self, Width};
use coaxsim::model::{Command, Params};
use coaxsim::sim::plant::{ModelKind, Plant};
use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::convert::{self, command_of, state_row, value_error, STATE_WIDTH};
use crate::vehicle::{check_turbulence, Weather};

/// One member: its plant and weather.
pub struct Member {
    pub plant: Plant,
    pub weather: Weather,
}

/// n vehicles of the same parameters, each with its own state and disturbances.
///
/// `Fleet(n, params=None, model="6dof", actuators="realistic", seed=0, threads=None, lanes=4)`:
/// vehicle i's turbulence is seeded with `seed + i`; `threads` workers step them (default: one
/// per core), `lanes` at a time (1, 2 or 4: the batched plant's width). The same seed gives the
/// same bits for any number of threads and lanes: each vehicle gets the bits it would get
/// stepped by itself, in fixed steps.
#[pyclass(module = "coaxsim._core")]
pub struct Fleet {
    pub members: Vec<Member>,
    pub params: Params,
    pub kind: ModelKind,
    seed: u64,
    pool: rayon::ThreadPool,
    width: Width,
}

/// Below this many vehicles a step runs on the calling thread.
const PARALLEL_FROM: usize = 64;

/// Vehicles a worker steps together (a multiple of every lane width).
const CHUNK: usize = 32;

impl Fleet {
    fn member(&self, i: usize) -> Member {
        let dt = self.params.simulation.dt;
        Member {
            plant: Plant::new(self.kind, self.params.clone()),
            weather: Weather::calm(self.seed.wrapping_add(i as u64), dt),
        }
    }

    /// Runs `f` on runs of members with the index of the first, in parallel when the fleet is
    /// large.
    pub fn each_run(&mut self, f: impl Fn(usize, &mut [Member]) + Sync + Send) {
        if self.members.len() < PARALLEL_FROM {
            f(0, &mut self.members);
        } else {
            let members = &mut self.members;
            self.pool.install(|| {
                members
                    .par_chunks_mut(CHUNK)
                    .enumerate()
                    .for_each(|(k, run)| f(k * CHUNK, run))
            });
        }
    }
}

/// Reads a (n, w) float64 array as rows, checking its shape.
pub fn rows<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    n: usize,
    w: usize,
    what: &str,
) -> PyResult<&'a [f64]> {
    let shape = a.shape();
    if shape != [n, w] {
        return Err(value_error(format!(
            "{what}: expected shape ({n}, {w}), got {shape:?}"
        )));
    }
    a.as_slice()
        .map_err(|_| value_error(format!("{what}: expected a C-contiguous float64 array")))
}

/// [`rows`], refusing a non-finite value with its row.
pub fn finite_rows<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    n: usize,
    w: usize,
    what: &str,
) -> PyResult<&'a [f64]> {
    let r = rows(a, n, w, what)?;
    if let Some(k) = r.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!("{what}[{}]: not finite", k / w)));
    }
    Ok(r)
}

#[pymethods]
impl Fleet {
    #[new]
    #[pyo3(signature = (n, params=None, model="6dof", actuators="realistic", seed=0, threads=None, lanes=4))]
    fn new(
        n: usize,
        params: Option<&Bound<'_, PyAny>>,
        model: &str,
        actuators: &str,
        seed: u64,
        threads: Option<usize>,
        lanes: usize,
    ) -> PyResult<Self> {
        let width = Width::of(lanes)
            .ok_or_else(|| value_error(format!("lanes {lanes}: expected 1, 2 or 4")))?;
        if !(1..=1_000_000).contains(&n) {
            return Err(value_error(format!(
                "n {n}: expected 1 to 1000000 vehicles"
            )));
        }
        let kind = convert::model(model)?;
        let p = convert::params(params, actuators)?;
        let threads =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |c| c.get()));
        if !(1..=256).contains(&threads) {
            return Err(value_error(format!("threads {threads}: expected 1 to 256")));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("coaxsim-fleet-{i}"))
            .build()
            .map_err(value_error)?;
        let mut f = Fleet {
            members: Vec::new(),
            params: p,
            kind,
            seed,
            pool,
            width,
        };
        f.members = (0..n).map(|i| f.member(i)).collect();
        Ok(f)
    }

    /// Number of vehicles.
    fn __len__(&self) -> usize {
        self.members.len()
    }

    /// Advances every vehicle `steps` steps of `dt` s, vehicle i holding row i of `u`, a
    /// (n, 4) float64 array of [thrust N, gimbal roll rad, gimbal pitch rad, yaw torque N·m].
    /// A non-finite value is refused (nothing is stepped) naming its row.
    #[pyo3(signature = (u, steps=1))]
    fn step(&mut self, py: Python<'_>, u: PyReadonlyArray2<'_, f64>, steps: u64) -> PyResult<()> {
        let n = self.members.len();
        let data = rows(&u, n, 4, "u")?;
        let cmds: Vec<Command> = data
            .chunks_exact(4)
            .enumerate()
            .map(|(i, r)| command_of(r, || format!("u[{i}]")))
            .collect::<PyResult<_>>()?;
        let width = self.width;
        py.detach(|| {
            self.each_run(|first, run| {
                let cmds = &cmds[first..];
                for _ in 0..steps {
                    // The 6-DOF airframes step together in the batched plant, `width` at a time.
                    let mut i = 0;
                    batch::step_all(run, width, |m| {
                        let (cmd, d) = (cmds[i], m.weather.next());
                        i += 1;
                        match &mut m.plant {
                            Plant::SixDof(v) => Some((&mut **v, cmd, d)),
                            planar => {
                                planar.step(&cmd, &d);
                                None
                            }
                        }
                    });
                }
            })
        });
        Ok(())
    }

    /// Every vehicle's state vector, a (n, 25) float64 array laid out as
    /// `coaxsim.STATE_FIELDS`.
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.members.len();
        let mut out = vec![0.0; n * STATE_WIDTH];
        for (m, row) in self.members.iter().zip(out.chunks_exact_mut(STATE_WIDTH)) {
            state_row(&m.plant.snapshot(), row);
        }
        Array2::from_shape_vec((n, STATE_WIDTH), out)
            .expect("shape")
            .into_pyarray(py)
    }

    /// Puts the vehicles whose `mask` entry is true (all when None) back at home at rest, or at
    /// row i of `positions` (NED m, (n, 3)) and `velocities` (NED m/s); Euler angles and body
    /// rates likewise. Turbulence restarts from `seed + i + reseed` (reseed, default 0, lets
    /// each episode of an environment differ).
    #[pyo3(signature = (mask=None, positions=None, velocities=None, euler=None, body_rates=None, reseed=0))]
    #[allow(clippy::too_many_arguments)]
    fn reset(
        &mut self,
        mask: Option<PyReadonlyArray1<'_, bool>>,
        positions: Option<PyReadonlyArray2<'_, f64>>,
        velocities: Option<PyReadonlyArray2<'_, f64>>,
        euler: Option<PyReadonlyArray2<'_, f64>>,
        body_rates: Option<PyReadonlyArray2<'_, f64>>,
        reseed: u64,
    ) -> PyResult<()> {
        let n = self.members.len();
        let mask = match &mask {
            None => None,
            Some(m) => {
                if m.shape() != [n] {
                    return Err(value_error(format!(
                        "mask: expected shape ({n},), got {:?}",
                        m.shape()
                    )));
                }
                Some(m.as_slice().map_err(value_error)?.to_vec())
            }
        };
        let get =
            |a: &Option<PyReadonlyArray2<'_, f64>>, what: &str| -> PyResult<Option<Vec<f64>>> {
                match a {
                    None => Ok(None),
                    Some(a) => {
                        let r = rows(a, n, 3, what)?;
                        if let Some(k) = r.iter().position(|v| !v.is_finite()) {
                            return Err(value_error(format!("{what}[{}]: not finite", k / 3)));
                        }
                        Ok(Some(r.to_vec()))
                    }
                }
            };
        let (p, v, e, w) = (
            get(&positions, "positions")?,
            get(&velocities, "velocities")?,
            get(&euler, "euler")?,
            get(&body_rates, "body_rates")?,
        );
        let dt = self.params.simulation.dt;
        let row = |a: &Option<Vec<f64>>, i: usize| {
            a.as_ref()
                .map_or([0.0; 3], |a| [a[3 * i], a[3 * i + 1], a[3 * i + 2]])
        };
        let given = p.is_some() || v.is_some() || e.is_some() || w.is_some();
        for i in 0..n {
            if mask.as_ref().is_some_and(|m| !m[i]) {
                continue;
            }
            let seed = self.seed.wrapping_add(i as u64).wrapping_add(reseed);
            let mut m = self.member(i);
            let own = self.seed.wrapping_add(i as u64);
            m.weather = self.members[i].weather.restarted(seed, dt);
            m.weather.seed = own;
            if given {
                m.plant
                    .set_state(row(&p, i), row(&v, i), row(&e, i), row(&w, i));
            }
            self.members[i] = m;
        }
        Ok(())
    }

    /// Sets each vehicle's disturbances from (n, 3) arrays (None leaves one as it is): force
    /// (NED, N), torque (body FRD, N·m), wind (NED, m/s); `turbulence` m/s for all.
    #[pyo3(signature = (force_ned=None, torque_body=None, wind_ned=None, turbulence=None))]
    fn set_disturbance(
        &mut self,
        force_ned: Option<PyReadonlyArray2<'_, f64>>,
        torque_body: Option<PyReadonlyArray2<'_, f64>>,
        wind_ned: Option<PyReadonlyArray2<'_, f64>>,
        turbulence: Option<f64>,
    ) -> PyResult<()> {
        let n = self.members.len();
        let dt = self.params.simulation.dt;
        for (a, what, k) in [
            (&force_ned, "force_ned", 0),
            (&torque_body, "torque_body", 1),
            (&wind_ned, "wind_ned", 2),
        ] {
            let Some(a) = a else { continue };
            let r = finite_rows(a, n, 3, what)?;
            for (m, v) in self.members.iter_mut().zip(r.chunks_exact(3)) {
                let v = Vector3::new(v[0], v[1], v[2]);
                match k {
                    0 => m.weather.base.force_n = v,
                    1 => m.weather.base.torque_b = v,
                    _ => m.weather.base.wind_n = v,
                }
            }
        }
        if let Some(s) = turbulence {
            check_turbulence(s)?;
            for m in &mut self.members {
                m.weather.set_turbulence(s, dt)?;
            }
        }
        Ok(())
    }

    /// Changes a parameter of every vehicle mid-flight (a fault, say: see `Vehicle.set_param`),
    /// refused out of its range with the CLI's message.
    fn set_param(&mut self, name: &str, value: f64) -> PyResult<()> {
        self.params.set(name, value).map_err(value_error)?;
        let p = self.params.clone();
        for m in &mut self.members {
            m.plant.set_params(p.clone());
        }
        Ok(())
    }

    /// The integration step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.params.simulation.dt
    }

    /// Number of worker threads.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// How many vehicles the batched plant steps together (1, 2 or 4).
    #[getter]
    fn lanes(&self) -> usize {
        self.width.lanes()
    }
}
