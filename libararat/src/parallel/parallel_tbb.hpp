#pragma once
/// \file
/// oneTBB implementations of the two parallelism hooks of the std-only public headers: the
/// accel::Executor concept (hierarchy builds) and integrator ParallelFor (render loops).
/// A private header of the library's adapters (target ararat::parallel, which links TBB::tbb),
/// for src/job, apps and tests: no header under libararat/include includes it.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/partitioner.h>

#include <cstddef>
#include <functional>

namespace ararat {

/// accel::Executor over oneTBB.
struct TbbExecutor {
    template <class F, class G>
    void parallel_invoke(F&& f, G&& g) const {
        tbb::parallel_invoke(f, g);
    }
    template <class F>
    void parallel_for(std::size_t n, F&& body) const {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n),
                          [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
    }
};

/// integrator ParallelFor over oneTBB: body(i) for every i in [0, n), one task per index
/// (render chunks are large and uneven, so no grain coarsening).
inline void tbb_parallel_for(std::size_t n, const std::function<void(std::size_t)>& body) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
                      },
                      tbb::simple_partitioner());
}

}  // namespace ararat
