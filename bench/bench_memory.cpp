// What first-touch page faults cost on this machine, the reason the executables allocate with
// jemalloc on 2 MiB pages (apps/allocator/large_pages.cpp): a fresh 40 MiB anonymous mapping
// touched once per 4 KiB, in 4 KiB pages (Arg 0) and with MADV_HUGEPAGE (Arg 1, what the kernel's
// "madvise" mode of transparent huge pages needs). Items are bytes (bytes_per_second).
//
//   ./build/bench/bench_memory --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#if defined(__linux__)
#include <sys/mman.h>

#include <cstddef>

namespace {

constexpr size_t kBytes = size_t{40} << 20;

void BM_TouchFreshMapping(benchmark::State& state) {
  const bool huge = state.range(0) != 0;
  for (auto _ : state) {
    void* raw = ::mmap(nullptr, kBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) {
      state.SkipWithError("mmap failed");
      break;
    }
    if (huge) ::madvise(raw, kBytes, MADV_HUGEPAGE);
    volatile char* p = static_cast<char*>(raw);
    for (size_t i = 0; i < kBytes; i += 4096) p[i] = 1;
    ::munmap(raw, kBytes);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * kBytes));
  state.SetLabel(huge ? "MADV_HUGEPAGE" : "4 KiB pages");
}
BENCHMARK(BM_TouchFreshMapping)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
#endif

BENCHMARK_MAIN();
