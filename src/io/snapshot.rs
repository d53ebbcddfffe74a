//! Snapshot files of a measured run, written and read by the same code (species and masses kept).
//!
//! `<run>/snapshots/NNN_positions.npy` and `NNN_velocities.npy` (`(N, 2)` float64, particles in
//! id order), `NNN_species.npy` (`(N,)` uint32), for rough disks `NNN_omegas.npy` (`(N,)` float64 angular
//! velocities), `collisions_per_particle.npy` (one value per
//! snapshot) and `species.json` (`{"diameters": […], "masses": […]}` indexed by species).

use crate::error::{Error, Result};
use crate::io::npy;
use crate::model::particle::{Particle, Species};
use std::path::Path;

/// The snapshots' folder inside a run's output folder.
pub const FOLDER: &str = "snapshots";

/// Writes snapshot `k` of `particles` (id order) into `<run>/snapshots`.
pub fn write(run: &Path, k: usize, particles: &[Particle]) -> Result<()> {
    let dir = run.join(FOLDER);
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let n = particles.len();
    let pos: Vec<f64> = particles.iter().flat_map(|p| p.position).collect();
    let vel: Vec<f64> = particles.iter().flat_map(|p| p.velocity).collect();
    let spe: Vec<u32> = particles.iter().map(|p| p.species).collect();
    npy::write_f64(&dir.join(format!("{k:03}_positions.npy")), &[n, 2], &pos)?;
    npy::write_f64(&dir.join(format!("{k:03}_velocities.npy")), &[n, 2], &vel)?;
    npy::write_u32(&dir.join(format!("{k:03}_species.npy")), &[n], &spe)
}

/// Writes the spins of rough disks at snapshot `k` (id order) as `NNN_omegas.npy`, `(N,)`
/// float64 angular velocities (counter-clockwise positive).
pub fn write_spins(run: &Path, k: usize, spins: &[f64]) -> Result<()> {
    let dir = run.join(FOLDER);
    npy::write_f64(
        &dir.join(format!("{k:03}_omegas.npy")),
        &[spins.len()],
        spins,
    )
}

/// Writes the index of the snapshots: their collisions per particle and the species table.
pub fn write_index(run: &Path, collisions_per_particle: &[f64], species: &[Species]) -> Result<()> {
    let dir = run.join(FOLDER);
    npy::write_f64(
        &dir.join("collisions_per_particle.npy"),
        &[collisions_per_particle.len()],
        collisions_per_particle,
    )?;
    let table = serde_json::json!({
        "diameters": species.iter().map(|s| s.diameter).collect::<Vec<_>>(),
        "masses": species.iter().map(|s| s.mass).collect::<Vec<_>>(),
    });
    // Numbers in a literal: cannot fail.
    let text = serde_json::to_string_pretty(&table).expect("plain data");
    crate::io::write_atomic(&dir.join("species.json"), text.as_bytes())
}

/// A run's snapshots with the species they refer to.
#[derive(Clone, Debug)]
pub struct Snapshots {
    /// Per snapshot, the particles in id order.
    pub frames: Vec<Vec<Particle>>,
    /// The species table (diameters and masses).
    pub species: Vec<Species>,
}

impl Snapshots {
    /// Mass per species.
    pub fn masses(&self) -> Vec<f64> {
        self.species.iter().map(|s| s.mass).collect()
    }
}

/// Reads the snapshots of the run in `run`. Runs written before `species.json` existed read
/// as one species of unit mass when every particle is of species 0; otherwise their masses
/// are unknown and that is an error.
pub fn read(run: &Path) -> Result<Snapshots> {
    let dir = run.join(FOLDER);
    let mut frames = Vec::new();
    for k in 0.. {
        let pos = dir.join(format!("{k:03}_positions.npy"));
        if !pos.exists() {
            break;
        }
        let r = npy::read_pairs(&pos, "positions")?;
        let v = npy::read_pairs(&dir.join(format!("{k:03}_velocities.npy")), "velocities")?;
        let spe_path = dir.join(format!("{k:03}_species.npy"));
        let s = if spe_path.exists() {
            npy::read_u32(&spe_path)?
        } else {
            vec![0; r.len()]
        };
        if r.len() != v.len() || r.len() != s.len() {
            return Err(Error::Input(format!(
                "snapshot {k}: {} positions, {} velocities, {} species",
                r.len(),
                v.len(),
                s.len()
            )));
        }
        frames.push(
            r.into_iter()
                .zip(v)
                .zip(s)
                .map(|((position, velocity), species)| Particle {
                    position,
                    velocity,
                    species,
                })
                .collect::<Vec<_>>(),
        );
    }
    if frames.is_empty() {
        return Err(Error::Input(format!(
            "{}: no {FOLDER}/000_positions.npy",
            run.display()
        )));
    }
    let table = dir.join("species.json");
    let species = if table.exists() {
        let text = std::fs::read_to_string(&table).map_err(|e| Error::io(&table, e))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::Input(format!("{}: {e}", table.display())))?;
        let list = |key: &str| -> Vec<f64> {
            v[key]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default()
        };
        let (d, m) = (list("diameters"), list("masses"));
        if d.len() != m.len() || m.is_empty() {
            return Err(Error::Input(format!(
                "{}: diameters and masses of every species",
                table.display()
            )));
        }
        d.into_iter()
            .zip(m)
            .map(|(diameter, mass)| Species { diameter, mass })
            .collect()
    } else {
        vec![Species {
            diameter: f64::NAN,
            mass: 1.0,
        }]
    };
    let kinds = species.len() as u32;
    if let Some(p) = frames.iter().flatten().find(|p| p.species >= kinds) {
        return Err(Error::Input(format!(
            "{}: a particle of species {} but {kinds} species known ({})",
            dir.display(),
            p.species,
            if table.exists() {
                "species.json"
            } else {
                "no species.json: the masses are unknown"
            }
        )));
    }
    Ok(Snapshots { frames, species })
}
