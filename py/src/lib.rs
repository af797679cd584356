//! `acego._acego`: a mixture opened once per process, split into blocks of episodes, each
//! block scanned into statistics rows (the statistics table's Parquet, which `acego` hands
//! to Python as Arrow record batches), and the parts merged into the table every
//! acego-view surface opens.

use std::path::Path;

use acego_loaders::mixture::{self, Mixture as Opened};
use acego_loaders::output::{ensure_outside_sources, write_file_atomic};
use acego_loaders::scan::{ScanOptions, episode_count, scan_part};
use acego_loaders::stats_file::{self, STATS_FILE};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

fn error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn options(video: bool) -> ScanOptions {
    // The cluster runs the tasks in parallel; each task scans on one thread.
    ScanOptions { video_sync: video, threads: Some(1), ..ScanOptions::default() }
}

/// A LeRobot folder or mixture TOML, opened (metadata only).
#[pyclass(frozen, module = "acego._acego")]
struct Mixture {
    opened: Opened,
}

#[pymethods]
impl Mixture {
    #[new]
    fn new(path: &str) -> PyResult<Self> {
        Ok(Self { opened: mixture::open_path(Path::new(path)).map_err(error)? })
    }

    /// Source names, in the mixture's order.
    fn sources(&self) -> Vec<String> {
        self.opened.sources.iter().map(|s| s.config.name.clone()).collect()
    }

    /// The mixture's episodes as `(source, start, end)` blocks of at most `size` positions,
    /// in the order the table lists them (a source that did not open is one block of 1).
    #[pyo3(signature = (size = 16))]
    fn blocks(&self, size: usize) -> Vec<(usize, usize, usize)> {
        let size = size.max(1);
        let all = ScanOptions::default();
        let mut out = Vec::new();
        for (s, source) in self.opened.sources.iter().enumerate() {
            let n = episode_count(source, &all);
            out.extend((0..n).step_by(size).map(|a| (s, a, (a + size).min(n))));
        }
        out
    }

    /// Statistics rows of positions `start..end` of source `source`, as the statistics
    /// table's Parquet bytes.
    #[pyo3(signature = (source, start, end, video = true))]
    fn scan<'py>(
        &self,
        py: Python<'py>,
        source: usize,
        start: usize,
        end: usize,
        video: bool,
    ) -> PyResult<Bound<'py, PyBytes>> {
        if source >= self.opened.sources.len() {
            return Err(PyIndexError::new_err(format!("no source {source}")));
        }
        let opts = options(video);
        let bytes = py.detach(|| {
            let part = scan_part(&self.opened, &opts, source, start..end);
            stats_file::encode(&self.opened, &opts, &part)
        });
        Ok(PyBytes::new(py, &bytes.map_err(error)?))
    }

    /// Refuse a table folder inside one of the mixture's datasets (checked again on write).
    fn check_out(&self, out: &str) -> PyResult<()> {
        ensure_outside_sources(&self.opened, &Path::new(out).join(STATS_FILE)).map_err(error)
    }

    /// Merge parts (in the table's order) into `out/stats.parquet`, atomically and never
    /// inside a dataset; returns the path written.
    #[pyo3(signature = (parts, out, video = true))]
    fn write_table(&self, py: Python<'_>, parts: Vec<Vec<u8>>, out: &str, video: bool) -> PyResult<String> {
        let file = Path::new(out).join(STATS_FILE);
        ensure_outside_sources(&self.opened, &file).map_err(error)?;
        let parts: Vec<bytes::Bytes> = parts.into_iter().map(Into::into).collect();
        py.detach(|| {
            let merged = stats_file::merge(&self.opened, &options(video), &parts)?;
            write_file_atomic(&file, &merged)
        })
        .map_err(error)?;
        Ok(file.display().to_string())
    }
}

#[pymodule]
fn _acego(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Mixture>()?;
    m.add("STATS_FILE", STATS_FILE)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
