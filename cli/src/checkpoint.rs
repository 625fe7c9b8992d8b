//! Checkpoints of a long `shearcell run`: the cell and its protocol as a kernel snapshot
//! (`checkpoint.snap`) and what the run loop keeps besides the cell (`checkpoint.txt`: how
//! many rows the CSV files had, the wall displacement at the start of shear, the VTK
//! snapshots written, the wall time spent), both written after an output row and renamed
//! into place, so that an interrupted run (a killed process, a batch system's wall-clock
//! limit, `--wall-limit-minutes`) continues from its last checkpoint when the same command
//! runs again. The continued run is the uninterrupted one bit for bit: the snapshot restores
//! the state exactly, the CSV files are cut back to the checkpoint's rows, and every value
//! the loop carries is stored exactly (f64 as its bits).

use shearcell_kernel::{Heap, ProtocolRun, ShearCell};
use std::path::{Path, PathBuf};

/// File of the snapshot in a run directory.
pub const SNAPSHOT_FILE: &str = "checkpoint.snap";
/// File of the loop state in a run directory.
pub const STATE_FILE: &str = "checkpoint.txt";

/// What the run loop carries besides the cell.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopState {
    /// Data rows of `series.csv` (and of `rose.csv`) written.
    pub rows: usize,
    /// Relative x displacement of the bottom and top walls at the start of shear, m.
    pub x_at_shear_start: Option<f64>,
    /// Times of the VTK snapshots written, s.
    pub vtk_times: Vec<f64>,
    /// Wall-clock seconds spent on the run before this invocation.
    pub wall_seconds: f64,
}

/// A checkpoint read back: the loop state and the protocol; the cell is restored in place.
pub struct Resumed {
    /// The loop state.
    pub state: LoopState,
    /// The protocol run at the checkpoint.
    pub protocol: ProtocolRun,
}

fn bits(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn from_bits(s: &str) -> Option<f64> {
    u64::from_str_radix(s, 16).ok().map(f64::from_bits)
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write checkpoint {}: {e}", path.display()))
}

/// Write the checkpoint of `cell` and `protocol` into `dir` (`identity` names the run and
/// its settings; a checkpoint of another identity is never resumed).
pub fn save(
    dir: &Path,
    identity: &str,
    cell: &ShearCell<Heap>,
    protocol: &ProtocolRun,
    state: &LoopState,
) -> Result<(), String> {
    let mut bytes = vec![0u8; cell.snapshot_size_with_protocol(Some(protocol))];
    cell.write_snapshot_with_protocol(Some(protocol), &mut bytes)
        .map_err(|e| format!("cannot snapshot the cell: {e}"))?;
    // The snapshot first: the state file names it by hash, so a crash between the two
    // renames leaves a pair that does not match and is not resumed.
    write_atomically(&dir.join(SNAPSHOT_FILE), &bytes)?;
    let vtk: Vec<String> = state.vtk_times.iter().map(|t| bits(*t)).collect();
    let text = format!(
        "identity={identity}\nstate_hash={:016x}\nrows={}\nx_at_shear_start={}\nvtk_times={}\nwall_seconds={}\n",
        cell.state_hash(),
        state.rows,
        state.x_at_shear_start.map_or_else(String::new, bits),
        vtk.join(","),
        bits(state.wall_seconds),
    );
    write_atomically(&dir.join(STATE_FILE), text.as_bytes())
}

/// The checkpoint in `dir` for `identity`, restored into `cell` (a freshly populated sample
/// of the same definition). `Ok(None)`: no checkpoint of this run; an error: one exists but
/// cannot be used (the message says why; delete the two files to start over).
pub fn load(
    dir: &Path,
    identity: &str,
    cell: &mut ShearCell<Heap>,
) -> Result<Option<Resumed>, String> {
    let Ok(text) = std::fs::read_to_string(dir.join(STATE_FILE)) else {
        return Ok(None);
    };
    let value = |key: &str| shearcell_cli::summary::summary_value(&text, key);
    if value("identity") != Some(identity) {
        return Ok(None);
    }
    let bad = |what: &str| {
        format!(
            "checkpoint in {} cannot be resumed ({what}); delete {SNAPSHOT_FILE} and \
             {STATE_FILE} to start the run over",
            dir.display()
        )
    };
    let bytes = std::fs::read(dir.join(SNAPSHOT_FILE)).map_err(|e| bad(&e.to_string()))?;
    let protocol = cell
        .restore_snapshot(&bytes)
        .map_err(|e| bad(&e.to_string()))?
        .ok_or_else(|| bad("the snapshot holds no protocol"))?;
    if value("state_hash") != Some(format!("{:016x}", cell.state_hash()).as_str()) {
        return Err(bad("the snapshot is not the one the state file names"));
    }
    let rows = value("rows")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| bad("rows"))?;
    let x_at_shear_start = match value("x_at_shear_start") {
        Some("") => None,
        Some(v) => Some(from_bits(v).ok_or_else(|| bad("x_at_shear_start"))?),
        None => return Err(bad("x_at_shear_start")),
    };
    let vtk_times = match value("vtk_times") {
        Some("") => Vec::new(),
        Some(v) => v
            .split(',')
            .map(from_bits)
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| bad("vtk_times"))?,
        None => return Err(bad("vtk_times")),
    };
    let wall_seconds = value("wall_seconds")
        .and_then(from_bits)
        .ok_or_else(|| bad("wall_seconds"))?;
    Ok(Some(Resumed {
        state: LoopState {
            rows,
            x_at_shear_start,
            vtk_times,
            wall_seconds,
        },
        protocol,
    }))
}

/// Remove the checkpoint of a finished run.
pub fn remove(dir: &Path) {
    for f in [SNAPSHOT_FILE, STATE_FILE] {
        let _ = std::fs::remove_file(dir.join(f));
    }
}

/// Cut the CSV file `path` back to its header and first `rows` data rows; the path to append to.
pub fn truncate_csv(path: &Path, rows: usize) -> Result<PathBuf, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot resume {}: {e}", path.display()))?;
    let kept: Vec<&str> = text.split_inclusive('\n').take(rows + 1).collect();
    if kept.len() != rows + 1 || !kept.last().is_some_and(|l| l.ends_with('\n')) {
        return Err(format!(
            "cannot resume {}: it has fewer rows than the checkpoint ({rows})",
            path.display()
        ));
    }
    std::fs::write(path, kept.concat())
        .map_err(|e| format!("cannot resume {}: {e}", path.display()))?;
    Ok(path.to_path_buf())
}
