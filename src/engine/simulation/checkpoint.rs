//! Checkpoints: the complete state as bytes, restored bit-identically.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// The complete state as bytes: a simulation restored from them with [`Self::restore`]
    /// continues bit-identically (the calendar is rebuilt; its order is a function of the
    /// pending times alone).
    pub fn checkpoint(&self) -> Vec<u8> {
        let n = self.flights.len();
        let slide_times: Vec<f64> = (0..self.global_slots())
            .map(|r| self.calendar.get(n + r))
            .collect();
        postcard::to_allocvec(&(STATE_FORMAT, self, slide_times))
            .expect("in-memory serialization cannot fail")
    }

    /// A simulation from [`Self::checkpoint`] bytes; corrupt or foreign bytes are an error.
    pub fn restore(bytes: &[u8]) -> Result<Self>
    where
        C: Default,
    {
        let bad = |m: String| {
            Error::InvalidState(format!("not a checkpoint of this kind of simulation ({m})"))
        };
        let (format, mut sim, slide_times): (u32, Self, Vec<f64>) =
            postcard::from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
        if format != STATE_FORMAT {
            return Err(bad(format!(
                "format {format}, this build reads {STATE_FORMAT}"
            )));
        }
        let n = sim.flights.len();
        let consistent = sim.entries.len() == n
            && sim.ids.len() == n
            && slide_times.len() == sim.global_slots()
            && sim.lists.fits(sim.grid.cell_count(), n)
            && sim
                .spins
                .as_ref()
                .is_none_or(|s| s.fits(n, sim.species.len()));
        if !consistent {
            return Err(bad("arrays do not agree in length".into()));
        }
        // The arrays as deserialized lie wherever the decoder put them: onto huge pages.
        pages::renew(&mut sim.flights);
        pages::renew(&mut sim.entries);
        pages::renew(&mut sim.ids);
        sim.lists.renew();
        if let Some(t) = sim.tags().find(|t| t.species as usize >= sim.species.len()) {
            return Err(bad(format!("unknown species {}", t.species)));
        }
        sim.set_radii();
        sim.prefetch = prefetch_by_default(n);
        sim.calendar = C::with_slots(n + sim.global_slots());
        sim.calendar.set_prefetch(sim.prefetch);
        sim.schedule_particles();
        for (r, &t) in slide_times.iter().enumerate() {
            sim.calendar.set(n + r, t);
        }
        Ok(sim)
    }
}
