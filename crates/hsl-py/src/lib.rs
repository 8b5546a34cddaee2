//! `hsl._hsl`: the Python extension module of hsl, a thin binding over `hsl-kin`, `hsl-sim` and `hsl-motion`.
//!
//! Users import `hsl` (python/hsl/__init__.py), which re-exports what is public here. No algorithm lives
//! in this crate: each function converts numpy arrays to the core crates' slices and back, releases the
//! GIL around the work, and maps core errors to Python exceptions (`errors.rs`).
#![warn(missing_docs)]

use pyo3::prelude::*;

mod bus;
mod errors;
mod kin;
mod motion;
mod servo;
mod sim;
mod vecsim;
mod view;

/// The extension module.
#[pymodule]
fn _hsl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<kin::PyKinematics>()?;
    m.add_class::<sim::PySim>()?;
    m.add_class::<bus::PyBus>()?;
    m.add_class::<sim::PyJoint>()?;
    m.add_class::<servo::PyServo>()?;
    m.add_function(wrap_pyfunction!(sim::_sim_from_pickle, m)?)?;
    m.add_class::<sim::PyRecorder>()?;
    m.add_class::<vecsim::PyVecSim>()?;
    m.add_function(wrap_pyfunction!(vecsim::_vecsim_from_pickle, m)?)?;
    m.add_class::<motion::PyWalkParams>()?;
    m.add_class::<motion::PyWalker>()?;
    m.add_class::<motion::PyWalkOutput>()?;
    m.add_function(wrap_pyfunction!(motion::_builtin_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(motion::_builtin_robot_toml, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_error_samples, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_error_variants, m)?)?;
    Ok(())
}
