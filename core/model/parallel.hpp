// Threads for one run (DESIGN.md "Parallelism and determinism"), with OpenMP: it comes with g++
// (libgomp), needs no new package, and a static loop over fixed chunks is all the hot loops
// want. oneTBB's work stealing would buy nothing here, since every chunk costs about the same.
//
// Determinism: work is cut into chunks of a fixed size (kChunkSize items) that do not depend on
// the thread count. A chunk is processed by one thread, in item order; whatever it sums goes to
// the chunk's own slot, and the caller combines the chunk slots in chunk order. So every sum is
// taken in the same order for any thread count, and results are bitwise identical. No atomics
// on doubles, no OpenMP reductions (their order depends on the schedule).
#pragma once

#include <cstddef>

namespace qusi::model {

/// Items per chunk of every threaded loop: large enough that a chunk's bookkeeping is noise
/// (a contact costs 50–300 ns, so a chunk 25–150 µs), small enough that 1e4 contacts give
/// twenty chunks to share out.
inline constexpr std::size_t kChunkSize = 512;

inline std::size_t chunk_count(std::size_t items) noexcept {
  return (items + kChunkSize - 1) / kChunkSize;
}

/// Threads the loops below use (≥ 1). Default: OpenMP's, which is every core unless
/// OMP_NUM_THREADS says otherwise.
int thread_count() noexcept;
/// Set the threads of every later loop; n ≥ 1 (callers check and refuse others).
void set_thread_count(int n) noexcept;
/// The calling thread's index in the current loop, 0 ≤ index < thread_count() (0 outside).
int thread_index() noexcept;

namespace detail {
/// Runs body(c) for c in [0, chunks) on the threads (static schedule). The first exception by
/// chunk index is rethrown once every chunk has run, so the error a run reports does not depend
/// on the thread count either.
void run_chunks(std::size_t chunks, void (*body)(void*, std::size_t), void* context);
}  // namespace detail

/// f(chunk, begin, end) for every chunk of [0, items), each on one thread.
template <class F>
void for_each_chunk(std::size_t items, F&& f) {
  struct Context {
    F* f;
    std::size_t items;
  } ctx{&f, items};
  detail::run_chunks(
      chunk_count(items),
      [](void* p, std::size_t c) {
        auto* x = static_cast<Context*>(p);
        const std::size_t begin = c * kChunkSize;
        const std::size_t end = begin + kChunkSize < x->items ? begin + kChunkSize : x->items;
        (*x->f)(c, begin, end);
      },
      &ctx);
}

}  // namespace qusi::model
