//! The clock the packet tracer's passes are timed by, which must be cheap to read: a batch
//! runs many short passes (a shading pass of a thousand rays takes microseconds), and
//! `Instant::now` (a call into the vDSO, about 33 ns on this project's virtual machine)
//! read twice a pass took about 3 % of scene 3's render. On x86-64 where the processor's
//! time-stamp counter ticks at a constant rate (an invariant TSC, as CPUID reports) it
//! reads that counter (`rdtsc`, about 11 ns); elsewhere, the nanoseconds of `Instant`.
//! Ticks become seconds at the rate measured over the render they timed ([`Rate`]), so
//! that no frequency needs to be known; `Laps` and `timed` time passes by it. An
//! invariant counter is not promised to agree between cores: a thread moved to another
//! core mid-pass may time that pass a little long or short (never below zero).

use std::sync::OnceLock;
use std::time::Instant;

use crate::stats::Pass;

/// A reading of the clock, in ticks of an unknown but constant rate.
#[inline(always)]
pub fn ticks() -> u64 {
    #[cfg(target_arch = "x86_64")]
    if invariant_tsc() {
        // SAFETY: `rdtsc` exists on every x86-64 processor.
        return unsafe { std::arch::x86_64::_rdtsc() };
    }
    let epoch = *EPOCH.get_or_init(Instant::now);
    epoch.elapsed().as_nanos() as u64
}

/// The start of the fallback clock's nanoseconds.
static EPOCH: OnceLock<Instant> = OnceLock::new();

/// Whether the time-stamp counter ticks at a constant rate whatever the processor's
/// frequency and sleep states: CPUID leaf 0x8000_0007, EDX bit 8 (Intel and AMD alike).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn invariant_tsc() -> bool {
    static INVARIANT: OnceLock<bool> = OnceLock::new();
    *INVARIANT.get_or_init(|| {
        use std::arch::x86_64::__cpuid;
        // SAFETY: `cpuid` exists on every x86-64 processor; a leaf beyond the highest
        // it reports is not asked. (Newer Rust has it safe, the minimum one does not.)
        #[allow(unused_unsafe)]
        unsafe {
            __cpuid(0x8000_0000).eax >= 0x8000_0007 && __cpuid(0x8000_0007).edx & 1 << 8 != 0
        }
    })
}

/// The rate of [`ticks`], measured between its start and the moment it is asked for
/// against `Instant`: over a render, the error is the two clocks' resolution (well under
/// a microsecond) against the render's length.
#[derive(Clone, Copy, Debug)]
pub struct Rate {
    instant: Instant,
    ticks: u64,
}

impl Rate {
    pub fn start() -> Rate {
        Rate {
            instant: Instant::now(),
            ticks: ticks(),
        }
    }

    /// Seconds per tick since the start; 0 if no tick has passed.
    pub fn seconds_per_tick(&self) -> f64 {
        let ticks = ticks().saturating_sub(self.ticks);
        let seconds = self.instant.elapsed().as_secs_f64();
        if ticks == 0 {
            0.0
        } else {
            seconds / ticks as f64
        }
    }
}

/// Times `f` into `pass`, which processed `rays` rays (the sampler's steps in
/// [`crate::render`] are timed so).
pub(crate) fn timed<T>(pass: &mut Pass, rays: usize, f: impl FnOnce() -> T) -> T {
    let mut laps = Laps::start();
    let out = f();
    laps.lap(pass, rays);
    out
}

/// A clock for passes that run one after another, read once between two: each reading
/// ends a pass and starts the next. A batch's passes are short (a shading pass of a
/// thousand rays takes some microseconds) and many, so the clock is [`ticks`],
/// read as seldom as this; what runs between two passes (a loop's step) counts to the
/// next.
pub(crate) struct Laps(u64);

impl Laps {
    #[inline(always)]
    pub fn start() -> Laps {
        Laps(ticks())
    }

    /// Adds the time since the last reading to `pass`, which processed `rays` rays.
    #[inline(always)]
    pub fn lap(&mut self, pass: &mut Pass, rays: usize) {
        let now = ticks();
        pass.ticks += now.saturating_sub(self.0);
        pass.rays += rays as u64;
        self.0 = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clock never runs backwards, and its rate turns ticks into the seconds that
    /// passed: a sleep of 20 ms measures between 20 ms and 20 ms plus a scheduler's
    /// delay, within the rate's error.
    #[test]
    fn ticks_measure_the_time_that_passed() {
        let rate = Rate::start();
        let before = ticks();
        std::thread::sleep(std::time::Duration::from_millis(20));
        let after = ticks();
        assert!(after > before);
        let seconds = (after - before) as f64 * rate.seconds_per_tick();
        assert!((0.0195..0.5).contains(&seconds), "{seconds} s");
    }
}
