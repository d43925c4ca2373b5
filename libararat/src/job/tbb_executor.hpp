#pragma once
// oneTBB implementation of the accel::Executor concept (accel/executor.hpp) for the library's
// own .cpp files; headers stay std-only.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <cstddef>

namespace ararat {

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

}  // namespace ararat
