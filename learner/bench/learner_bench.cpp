// Training speed of the learner's networks at batch 32: steps per second of the GA-GAIL
// discriminator update (32 generated + 32 demonstration + 32 goal states, D_D and D_G on a
// shared trunk), the GAIL discriminator update (D_D only, 32 + 32) and the EDPN update of
// the P-network (32 transitions, 10 actions), for several thread settings; then the same
// networks and optimiser in PyTorch (pytorch_bench.py, run by Debian's python3) in the
// same run, and the ratio; and the GA-GAIL update with a gradient penalty (not the paper's,
// C++ only) against the plain one in the same round. Figures, not assertions.
//
// On a shared machine one measurement says more about the neighbours than about the code,
// so it takes --rounds rounds, each C++ then PyTorch, and reports the best round of each
// (the least disturbed one), with the load average before and after.
//
//   OPENBLAS_NUM_THREADS=1 build/bin/nuno_learner_bench [--steps 20] [--warmup 10] [--rounds 5] [--threads 1 2]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner/runtime.hpp"

using namespace nuno::learner;

namespace {

constexpr std::size_t kBatch = 32;
constexpr int kActions = 10;  // the twice-reaching task's 2 x 5

std::vector<Observation> random_images(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Observation> out(n);
  for (auto& image : out) {
    for (std::size_t i = 0; i < image.size(); i += 8) {
      const std::uint64_t bits = rng();
      for (std::size_t k = 0; k < 8 && i + k < image.size(); ++k) image[i + k] = static_cast<std::uint8_t>(bits >> (8 * k));
    }
  }
  return out;
}

std::vector<const Observation*> batch_of(const std::vector<Observation>& pool, std::mt19937_64& rng) {
  std::vector<const Observation*> out(kBatch);
  for (auto& p : out) p = &pool[rng() % pool.size()];
  return out;
}

template <typename Step>
double steps_per_second(int warmup, int steps, Step&& step) {
  for (int i = 0; i < warmup; ++i) step();
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) step();
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  return steps / elapsed.count();
}

struct Figures {
  double ga_gail_discriminator = 0, gail_discriminator = 0, edpn = 0;
  double ga_gail_discriminator_penalised = 0;  // C++ only: gradient_penalty = kBenchPenalty
};

constexpr double kBenchPenalty = 10;  // docs/results/twice-reaching-gradient-penalty.conf's weight

Figures measure_cpp(int warmup, int steps) {
  const auto pool = random_images(512, 1);
  std::mt19937_64 rng(2);
  Figures f;
  {
    Discriminators d({.random_seed = 1});
    f.ga_gail_discriminator = steps_per_second(warmup, steps, [&] {
      d.update(batch_of(pool, rng), batch_of(pool, rng), batch_of(pool, rng));
    });
  }
  {
    Discriminators d({.random_seed = 1, .gradient_penalty = kBenchPenalty});
    f.ga_gail_discriminator_penalised = steps_per_second(warmup, steps, [&] {
      d.update(batch_of(pool, rng), batch_of(pool, rng), batch_of(pool, rng));
    });
  }
  {
    Discriminators d({.goal = false, .random_seed = 1});
    f.gail_discriminator = steps_per_second(warmup, steps, [&] { d.update(batch_of(pool, rng), batch_of(pool, rng), {}); });
  }
  {
    EdpnGenerator g({.action_count = kActions, .random_seed = 1}, {0.25, 0.04});
    std::vector<int> actions(kBatch);
    std::vector<float> rewards(kBatch);
    f.edpn = steps_per_second(warmup, steps, [&] {
      const auto s = batch_of(pool, rng), s2 = batch_of(pool, rng);
      for (std::size_t i = 0; i < kBatch; ++i) {
        actions[i] = static_cast<int>(rng() % kActions);
        rewards[i] = static_cast<float>(rng() % 1000) / 1000.0f;
      }
      g.update({s, actions, s2, rewards, {}});
    });
  }
  return f;
}

// Runs pytorch_bench.py and reads its "name steps_per_second" lines.
bool measure_python(const std::string& python, int torch_threads, int warmup, int steps, Figures& out) {
  std::ostringstream cmd;
  // The allocator as reuse_freed_memory() sets it for the C++ side, so that only the code
  // differs: with glibc's defaults PyTorch's first timed update ran at half speed in some
  // processes (fresh pages of tensors mapped and unmapped anew).
  cmd << "OPENBLAS_NUM_THREADS=1 GLIBC_TUNABLES=glibc.malloc.mmap_threshold=" << kReusedBlock_bytes
      << ":glibc.malloc.trim_threshold=2147483647 " << python << " " << NUNO_LEARNER_PYTORCH_BENCH << " --threads " << torch_threads
      << " --warmup " << warmup << " --steps " << steps << " 2>&1";
  FILE* pipe = popen(cmd.str().c_str(), "r");
  if (!pipe) return false;
  std::map<std::string, double> values;
  char line[512];
  std::string all;
  while (std::fgets(line, sizeof line, pipe)) {
    all += line;
    std::istringstream in(line);
    std::string name;
    double value = 0;
    if (in >> name >> value) values[name] = value;
  }
  if (pclose(pipe) != 0 || !values.count("edpn")) {
    std::cerr << "PyTorch benchmark failed (" << cmd.str() << "):\n"
              << all
              << "(fix: install Debian's PyTorch, apt-get install python3-torch, and give its Python with --python "
                 "if it is not /usr/bin/python3; or pass --no-python for the C++ figures alone)\n";
    return false;
  }
  out = {values["ga_gail_discriminator"], values["gail_discriminator"], values["edpn"]};
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Training steps per second of the learner's networks at batch 32 (C++ libtorch vs PyTorch)"};
  int steps = 20, warmup = 10, rounds = 5;  // PyTorch's first update needs about 10 untimed steps
  std::string python = "/usr/bin/python3";
  bool no_python = false;
  std::vector<int> thread_counts = {2, 1};
  app.add_option("--steps", steps, "timed steps per figure")->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup, "untimed steps first")->check(CLI::NonNegativeNumber);
  app.add_option("--rounds", rounds, "rounds per thread count; the best round of each side is reported")
      ->check(CLI::PositiveNumber);
  app.add_option("--threads", thread_counts, "torch intra-op thread counts to measure (OpenBLAS stays at 1)");
  app.add_option("--python", python, "Python with torch (Debian's python3-torch)");
  app.add_flag("--no-python", no_python, "skip the PyTorch comparison");
  CLI11_PARSE(app, argc, argv);

  auto load = [] {
    double l[3] = {0, 0, 0};
    return getloadavg(l, 3) > 0 ? l[0] : -1.0;
  };
  std::printf("batch %zu; %d timed steps after %d warm-up, best of %d rounds; steps per second (higher is better)\n",
              kBatch, steps, warmup, rounds);
  std::printf("load average (1 min) at start: %.2f\n", load());
  std::printf("%-8s %-28s %10s %10s %8s\n", "threads", "update", "C++", "PyTorch", "C++/Py");
  auto best = [](Figures& into, const Figures& f) {
    into.ga_gail_discriminator = std::max(into.ga_gail_discriminator, f.ga_gail_discriminator);
    into.gail_discriminator = std::max(into.gail_discriminator, f.gail_discriminator);
    into.edpn = std::max(into.edpn, f.edpn);
    into.ga_gail_discriminator_penalised = std::max(into.ga_gail_discriminator_penalised, f.ga_gail_discriminator_penalised);
  };
  reuse_freed_memory();  // as every training entry point does (and measure_python for PyTorch)
  for (int threads : thread_counts) {
    const auto applied = set_compute_threads(threads, 1);
    Figures cpp, py;
    bool have_py = !no_python;
    for (int r = 0; r < rounds; ++r) {
      best(cpp, measure_cpp(warmup, steps));
      Figures round;
      if (have_py) have_py = measure_python(python, threads, warmup, steps, round);
      best(py, round);
    }
    auto print = [&](const char* name, double c, double p) {
      if (have_py) {
        std::printf("%-8d %-28s %10.2f %10.2f %8.2f\n", applied.torch_threads, name, c, p, c / p);
      } else {
        std::printf("%-8d %-28s %10.2f %10s %8s\n", applied.torch_threads, name, c, "-", "-");
      }
    };
    print("GA-GAIL discriminators", cpp.ga_gail_discriminator, py.ga_gail_discriminator);
    print("GAIL discriminator (D_D)", cpp.gail_discriminator, py.gail_discriminator);
    print("EDPN P-network", cpp.edpn, py.edpn);
    char penalised[32];
    std::snprintf(penalised, sizeof penalised, "GA-GAIL discr., penalty %g", kBenchPenalty);
    std::printf("%-8d %-28s %10.2f %10s %8s   (%.2f of the plain GA-GAIL update; not the paper's)\n", applied.torch_threads,
                penalised, cpp.ga_gail_discriminator_penalised, "-", "-",
                cpp.ga_gail_discriminator_penalised / cpp.ga_gail_discriminator);
    if (!applied.blas_set) std::printf("(BLAS is not OpenBLAS: its thread count was not set)\n");
    std::fflush(stdout);
  }
  std::printf("load average (1 min) at end: %.2f\n", load());
  return 0;
}
