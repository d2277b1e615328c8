#include "core/model/parallel.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <cstdint>
#include <limits>
#include <mutex>

namespace qusi::model {

#ifdef _OPENMP
int thread_count() noexcept {
  return omp_get_max_threads();
}

void set_thread_count(int n) noexcept {
  omp_set_num_threads(n < 1 ? 1 : n);
}

int thread_index() noexcept {
  return omp_get_thread_num();
}
#else
// Built without OpenMP (the fuzz preset): one thread, and the pragma below is ignored.
int thread_count() noexcept {
  return 1;
}

void set_thread_count(int /*n*/) noexcept {}

int thread_index() noexcept {
  return 0;
}
#endif

namespace detail {

void run_chunks(std::size_t chunks, void (*body)(void*, std::size_t), void* context) {
  if (chunks == 0) return;
  std::exception_ptr first_error;
  std::size_t first_chunk = std::numeric_limits<std::size_t>::max();
  std::mutex error_mutex;
  const auto n = static_cast<std::int64_t>(chunks);
  // One chunk runs no thread team: small worlds (the idealised cases) pay nothing for threads.
  if (chunks == 1) {
    body(context, 0);
    return;
  }
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < n; ++c) {
    // An exception must not leave an OpenMP region; keep the one of the lowest chunk.
    try {
      body(context, static_cast<std::size_t>(c));
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (static_cast<std::size_t>(c) < first_chunk) {
        first_chunk = static_cast<std::size_t>(c);
        first_error = std::current_exception();
      }
    }
  }
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace detail

}  // namespace qusi::model
