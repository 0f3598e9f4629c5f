#pragma once
// Process settings for training: the numerical libraries' threads and the allocator. Measured
// on the 2-core development machine: torch 2 threads with OpenBLAS 1 thread trains fastest
// (docs/benchmarks.md).

namespace nuno::learner {

/// What set_compute_threads() could apply.
struct ComputeThreads {
  int torch_threads = 0;   // intra-op threads torch now uses
  bool blas_set = false;   // false when the BLAS in use is not OpenBLAS (no openblas_set_num_threads)
};

/// Sets torch's intra-op thread count and, when libblas is OpenBLAS, its thread count
/// (as OPENBLAS_NUM_THREADS would at start-up). Process-wide; call before training.
/// Throws std::invalid_argument for counts < 1.
ComputeThreads set_compute_threads(int torch_threads, int blas_threads);

/// Keeps the memory freed by tensors of up to kReusedBlock_bytes for the next tensors instead
/// of handing it back to the system (glibc's mmap and trim thresholds; elsewhere nothing).
/// Each minibatch's and each reward chunk's tensors are megabytes, which glibc maps and unmaps
/// anew every time, and every fresh page faults: with glibc's defaults a table iteration took
/// up to 15 % longer, a run's first up to 80 % (docs/benchmarks.md). Process-wide; call
/// before training.
void reuse_freed_memory();
inline constexpr int kReusedBlock_bytes = 32 << 20;  // glibc's own upper bound for the mmap threshold

/// Seeds torch's global generator, which network initialisation draws from.
void seed_torch(unsigned long long seed);

}  // namespace nuno::learner
