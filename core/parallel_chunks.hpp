#pragma once
// The loops over particles split in equal index ranges, one per OpenMP thread (the
// integrator, the wall pass): a fixed split, so results are bitwise reproducible for a fixed
// thread count.
#include <omp.h>

#include <cstddef>

namespace forceline::core {

// f(thread, begin, end) on each thread's range of [0, n); one thread calls f(0, 0, n).
template <class F>
void parallel_chunks(int threads, std::size_t n, F&& f) {
  if (threads <= 1) {
    f(0, std::size_t{0}, n);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    f(t, n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt),
      n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt));
  }
}

}  // namespace forceline::core
