#pragma once
// Thread settings of the numerical libraries. Measured on the 2-core development machine:
// torch 2 threads with OpenBLAS 1 thread trains fastest (docs/benchmarks.md).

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

/// Seeds torch's global generator, which network initialisation draws from.
void seed_torch(unsigned long long seed);

}  // namespace nuno::learner
