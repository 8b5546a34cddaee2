//! The builds of the SIMD kernels, and which one the running CPU gets.

/// A build of the kernels (FK, leg, arm and head IK): chosen once, when a solver is made, from the running CPU's
/// features, unless an environment variable asks for a slower one: `HSL_KIN_PORTABLE` forces the portable build,
/// `HSL_KIN_NO_AVX512` at most the AVX2 one (e.g. to test them or to compare the builds). Every build gives the
/// same results within rounding (FMA); the tests compare them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Build {
    /// Plain Rust: any CPU.
    Portable,
    /// AVX2 and FMA (x86-64).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    Avx2,
    /// AVX-512F and AVX-512VL besides AVX2 and FMA (x86-64).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    Avx512,
}

impl Build {
    /// The fastest build the running CPU supports (and the environment allows).
    pub(crate) fn detect() -> Build {
        #[cfg(target_arch = "x86_64")]
        {
            let var = |name| std::env::var_os(name).is_some();
            let avx2 =
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
            let avx512 = std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512vl");
            if var("HSL_KIN_PORTABLE") || !avx2 {
                Build::Portable
            } else if var("HSL_KIN_NO_AVX512") || !avx512 {
                Build::Avx2
            } else {
                Build::Avx512
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Build::Portable
        }
    }

    /// Whether the build may use AVX2 and FMA (so the CPU has them).
    pub(crate) fn avx2(self) -> bool {
        self >= Build::Avx2
    }

    /// Whether the build may use AVX-512F and VL besides AVX2 and FMA (so the CPU has them).
    pub(crate) fn avx512(self) -> bool {
        self == Build::Avx512
    }

    /// The builds the running CPU can run (and the environment allows), fastest first: for the tests that
    /// compare them.
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Build> {
        let best = Build::detect();
        [Build::Avx512, Build::Avx2, Build::Portable]
            .into_iter()
            .filter(|b| *b <= best)
            .collect()
    }
}
