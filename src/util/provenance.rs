//! Where a result comes from: the command line, the commit the binary was built from (and
//! whether its tree had changes), the platform and the CPU features that floating-point
//! results can depend on. `train` writes it into `run.json`, so a shipped run says how to
//! reproduce it and on what kind of machine it is bit-for-bit reproducible.

use serde::{Deserialize, Serialize};

/// The provenance of one run (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The command line, program name first.
    pub command: Vec<String>,
    /// The crate version.
    pub version: String,
    /// The git commit the binary was built from ("unknown" outside a checkout).
    pub commit: String,
    /// Whether the built tree had uncommitted changes to tracked files ("true", "false" or
    /// "unknown").
    pub dirty: String,
    /// Target architecture and operating system.
    pub platform: String,
    /// The SIMD features the CPU offers, of those the float kernels may use.
    pub cpu_features: Vec<String>,
}

impl Provenance {
    /// The provenance of this process.
    pub fn current() -> Self {
        Self {
            command: std::env::args().collect(),
            version: env!("CARGO_PKG_VERSION").into(),
            commit: env!("ENDONAV_COMMIT").into(),
            dirty: env!("ENDONAV_DIRTY").into(),
            platform: format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS),
            cpu_features: cpu_features(),
        }
    }

    /// What differs from `other` among what bit-for-bit reproduction depends on (commit,
    /// platform, CPU features), one line each; empty when nothing does.
    pub fn differences(&self, other: &Provenance) -> Vec<String> {
        let mut out = Vec::new();
        if self.commit != other.commit {
            out.push(format!(
                "commit {} here, {} there",
                self.commit, other.commit
            ));
        }
        if self.platform != other.platform {
            out.push(format!(
                "platform {} here, {} there",
                self.platform, other.platform
            ));
        }
        if self.cpu_features != other.cpu_features {
            out.push(format!(
                "CPU features [{}] here, [{}] there",
                self.cpu_features.join(" "),
                other.cpu_features.join(" ")
            ));
        }
        out
    }
}

/// The CPU's SIMD features among those the compiler and the linear algebra dispatch on.
fn cpu_features() -> Vec<String> {
    #[allow(unused_mut)]
    let mut out: Vec<&str> = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! detect {
            ($($f:tt),*) => {$(if std::arch::is_x86_feature_detected!($f) { out.push($f); })*};
        }
        detect!("sse4.2", "avx", "avx2", "fma", "avx512f");
    }
    #[cfg(target_arch = "aarch64")]
    {
        if std::arch::is_aarch64_feature_detected!("neon") {
            out.push("neon");
        }
    }
    out.into_iter().map(String::from).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_differs_from_itself_in_nothing_and_names_what_changed() {
        let here = Provenance::current();
        assert!(here.differences(&here).is_empty());
        let there = Provenance {
            commit: "0000000".into(),
            cpu_features: vec![],
            ..here.clone()
        };
        let d = here.differences(&there);
        assert_eq!(d.len(), 1 + usize::from(!here.cpu_features.is_empty()));
        assert!(d[0].contains("0000000"), "{d:?}");
    }
}
