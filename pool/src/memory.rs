//! What the machine has, checked before a host allocates a cell: a capacity the machine
//! cannot hold is refused with one line instead of being killed by the operating system's
//! out-of-memory killer half-way through touching its pages (an overcommitting kernel
//! grants any reservation, so `try_reserve` alone does not catch it).

/// The machine's memory as the operating system reports it, bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MachineMemory {
    /// Memory available to a new allocation without swapping (Linux: `MemAvailable`).
    pub available: u64,
    /// Physical memory (Linux: `MemTotal`).
    pub total: u64,
}

/// The machine's memory, or `None` where it is not known (no `/proc/meminfo`: not Linux).
pub fn machine_memory() -> Option<MachineMemory> {
    parse_meminfo(&std::fs::read_to_string("/proc/meminfo").ok()?)
}

/// `MemAvailable` and `MemTotal` of a `/proc/meminfo` text (values in kB).
fn parse_meminfo(text: &str) -> Option<MachineMemory> {
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kb: u64 = line[name.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        kb.checked_mul(1024)
    };
    Some(MachineMemory {
        available: field("MemAvailable:")?,
        total: field("MemTotal:")?,
    })
}

/// `bytes` in decimal gigabytes with two significant decimals, e.g. "24.31 GB".
fn gigabytes(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}

/// Refuse to allocate `bytes` (`None`: more than the address space) for `what` when the
/// machine does not have them available: `Err` is one line naming the need and what the
/// machine has. Where the machine's memory is unknown only an overflow is refused.
pub fn check_fits(bytes: Option<usize>, what: &str) -> Result<(), String> {
    let Some(bytes) = bytes.filter(|b| *b <= isize::MAX as usize) else {
        return Err(format!(
            "{what} needs more memory than the address space holds"
        ));
    };
    check_fits_in(bytes as u64, what, machine_memory())
}

fn check_fits_in(bytes: u64, what: &str, memory: Option<MachineMemory>) -> Result<(), String> {
    match memory {
        Some(m) if bytes > m.available => Err(format!(
            "{what} needs {} ({bytes} bytes); this machine has {} available ({} in all)",
            gigabytes(bytes),
            gigabytes(m.available),
            gigabytes(m.total)
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_is_read_in_kilobytes() {
        let text = "MemTotal:       16303920 kB\nMemFree:  100 kB\nMemAvailable:    8000000 kB\n";
        assert_eq!(
            parse_meminfo(text),
            Some(MachineMemory {
                available: 8_000_000 * 1024,
                total: 16_303_920 * 1024
            })
        );
        assert_eq!(parse_meminfo("MemTotal: 5 kB\n"), None);
    }

    #[test]
    fn a_need_beyond_what_is_available_is_one_line_naming_both() {
        let m = Some(MachineMemory {
            available: 8_000_000_000,
            total: 16_000_000_000,
        });
        assert_eq!(check_fits_in(7_999_999_999, "a cell", m), Ok(()));
        let e = check_fits_in(24_310_000_000, "a cell of 100000000 particles", m).unwrap_err();
        assert_eq!(
            e,
            "a cell of 100000000 particles needs 24.31 GB (24310000000 bytes); this machine \
             has 8.00 GB available (16.00 GB in all)"
        );
        assert_eq!(check_fits_in(u64::MAX, "x", None), Ok(()));
        assert!(check_fits(None, "x").unwrap_err().contains("address space"));
        assert!(check_fits(Some(usize::MAX), "x").is_err());
    }

    #[test]
    fn this_machine_reports_its_memory() {
        if cfg!(target_os = "linux") {
            let m = machine_memory().expect("/proc/meminfo");
            assert!(m.available > 0 && m.available <= m.total, "{m:?}");
        }
    }
}
