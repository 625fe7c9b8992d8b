//! `summary.txt` of a run directory: `key=value` lines that `shearcell run` writes when the
//! run ends, and the run's name read back from them, so that a figure drawn later (`figure`,
//! `continuum --dem`, `fit`) is titled by the run (scenario, particles, seed), never by the
//! path it was read from.

use shearcell_kernel::SampleDef;
use std::path::Path;

/// File name of the summary in a run directory.
pub const SUMMARY_FILE: &str = "summary.txt";

/// What names a run: its scenario, particle count and seed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunName {
    /// Scenario name (`spheres-dense`, …).
    pub scenario: String,
    /// Number of particles.
    pub particles: usize,
    /// Seed of the random sample.
    pub seed: u64,
}

impl RunName {
    /// The name of a run of `def`.
    pub fn of(def: &SampleDef) -> Self {
        RunName {
            scenario: def.scenario.name().to_owned(),
            particles: def.particles,
            seed: def.seed,
        }
    }

    /// `spheres-dense, 5000 particles, seed 1`.
    pub fn label(&self) -> String {
        format!(
            "{}, {} particles, seed {}",
            self.scenario, self.particles, self.seed
        )
    }

    /// The name in the text of a `summary.txt`; `None` if a key is missing or malformed.
    pub fn parse(summary: &str) -> Option<Self> {
        let value = |key: &str| summary_value(summary, key);
        Some(RunName {
            scenario: value("scenario").filter(|s| !s.is_empty())?.to_owned(),
            particles: value("particles")?.parse().ok()?,
            seed: value("seed")?.parse().ok()?,
        })
    }

    /// The name in `dir/summary.txt`, if there is one.
    pub fn read(dir: &Path) -> Option<Self> {
        std::fs::read_to_string(dir.join(SUMMARY_FILE))
            .ok()
            .and_then(|text| RunName::parse(&text))
    }
}

/// The value of `key` in the text of a `summary.txt` (`key=value` lines), trimmed.
pub fn summary_value<'a>(summary: &'a str, key: &str) -> Option<&'a str> {
    summary
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix('='))
        .map(str::trim)
}

/// How figures name the series in `path`: the [`RunName::label`] of the `summary.txt` beside
/// it, or else the file's stem (`series`), never its directory.
pub fn series_label(path: &Path) -> String {
    path.parent()
        .and_then(RunName::read)
        .map(|name| name.label())
        .unwrap_or_else(|| {
            path.file_stem()
                .map_or("series".into(), |s| s.to_string_lossy().into_owned())
        })
}

/// Everything `summary.txt` records about a finished run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// The run's name.
    pub name: RunName,
    /// End time of the run, s.
    pub t_end: f64,
    /// The protocol's reading: the settings that differ from the defaults
    /// (`side_wall_friction=0 manifold=single`…), or `default`.
    pub reading: String,
    /// Cell side, m.
    pub cell_length: f64,
    /// Time step, s.
    pub time_step: f64,
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list builds.
    pub neighbour_builds: u64,
    /// K0 recorded at shear start, if shear started.
    pub k0: Option<f64>,
    /// Wall-clock time of the run, s.
    pub wall_seconds: f64,
    /// Particles × steps per wall-clock second.
    pub particle_steps_per_s: f64,
    /// Threads of the parallel step.
    pub threads: usize,
    /// The kernel's state hash at the end.
    pub state_hash: u64,
}

impl RunSummary {
    /// The text of `summary.txt`.
    pub fn text(&self) -> String {
        format!(
            "scenario={}\nparticles={}\nseed={}\nt_end_s={}\nreading={}\ncell_length_m={}\n\
             time_step_s={:e}\nsteps={}\n\
             neighbour_builds={}\nk0={}\nwall_seconds={:.1}\nparticle_steps_per_s={:.4e}\n\
             threads={}\nstate_hash={:016x}\n",
            self.name.scenario,
            self.name.particles,
            self.name.seed,
            self.t_end,
            self.reading,
            self.cell_length,
            self.time_step,
            self.steps,
            self.neighbour_builds,
            self.k0
                .map_or("undefined".to_string(), |k| format!("{k:.4}")),
            self.wall_seconds,
            self.particle_steps_per_s,
            self.threads,
            self.state_hash
        )
    }

    /// Write `dir/summary.txt`.
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        std::fs::write(dir.join(SUMMARY_FILE), self.text())
            .map_err(|e| format!("cannot write summary: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shearcell_kernel::Scenario;

    #[test]
    fn the_name_round_trips_through_the_summary() {
        let mut def = SampleDef::scaled(Scenario::MixLoose, 2000);
        def.seed = 7;
        let summary = RunSummary {
            name: RunName::of(&def),
            t_end: 6.0,
            reading: "side_wall_friction=0".into(),
            cell_length: def.cell_length,
            time_step: 5.4e-6,
            steps: 1_103_769,
            neighbour_builds: 4321,
            k0: Some(0.514),
            wall_seconds: 2442.0,
            particle_steps_per_s: 9.0e5,
            threads: 2,
            state_hash: 0xde1b_0836_b1d6_e651,
        };
        let text = summary.text();
        assert!(text.starts_with(
            "scenario=mix-loose\nparticles=2000\nseed=7\nt_end_s=6\nreading=side_wall_friction=0\n"
        ));
        assert_eq!(summary_value(&text, "t_end_s"), Some("6"));
        assert_eq!(summary_value(&text, "steps"), Some("1103769"));
        assert_eq!(summary_value(&text, "nope"), None);
        assert!(text.contains("\nk0=0.5140\n") && text.ends_with("state_hash=de1b0836b1d6e651\n"));
        let name = RunName::parse(&text).unwrap();
        assert_eq!(name, summary.name);
        assert_eq!(name.label(), "mix-loose, 2000 particles, seed 7");
        for broken in [
            "",
            "scenario=\nparticles=1\nseed=1",
            "scenario=a\nparticles=x\nseed=1",
        ] {
            assert_eq!(RunName::parse(broken), None, "{broken:?}");
        }

        let dir = std::env::temp_dir().join(format!("shearcell-summary-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("bare")).unwrap();
        summary.write(&dir).unwrap();
        assert_eq!(series_label(&dir.join("series.csv")), name.label());
        // Without a summary: the file's stem, not the directory's name.
        assert_eq!(series_label(&dir.join("bare/series.csv")), "series");
        assert_eq!(series_label(Path::new("dem.csv")), "dem");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
