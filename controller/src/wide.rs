//! Element-wise float loops compiled for 256-bit vectors where the CPU has AVX2 (detected once
//! at run time, cached), else as the baseline build's 128-bit SSE: the policy's forward pass
//! here, the trainer's batched loops beside it. Only AVX2 is enabled — no fused multiply-add —
//! so every element sees the same float operations in the same order either way, and both
//! paths give the same bits. No allocation, no lock: the tick may call it.

/// Runs `f`, with the loops inlined into it compiled for AVX2 where the CPU has it.
#[inline(always)]
pub fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU was just seen to support AVX2.
            return unsafe { avx2(f) };
        }
    }
    f()
}
