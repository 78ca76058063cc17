//! Output of simulation results: ParaView meshes, SVG plots and result tables.
//!
//! * [`vtu`] writes VTK XML unstructured grids (`.vtu`) of resampled shell
//!   elements, plus `.pvd` collections for time series.
//! * [`plot`] writes SVG line plots (linear or logarithmic axes) for benchmark
//!   documents; it needs no system fonts.
//! * [`table`] builds Markdown and CSV tables and formats numbers for them.
//!
//! Nothing in this module panics on bad input: inconsistent data is reported
//! as an error naming the offending array, series or field.

pub mod plot;
pub mod table;
pub mod vtu;

/// Writes `path` atomically: the content goes to a temporary file beside it (buffered),
/// which is flushed, synced and renamed over `path`, so that `path` is either its old
/// content or the complete new one, never a torn file. Creates missing directories.
pub fn write_atomically(
    path: &std::path::Path,
    content: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    use std::io::Write as _;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "output".into());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        content(&mut w)?;
        w.flush()?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
