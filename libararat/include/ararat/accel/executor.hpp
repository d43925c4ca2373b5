#pragma once
/// \file
/// The parallelism the hierarchy builders need, injected by the caller so that accel/ stays
/// std-only. An executor runs two callables, possibly concurrently, and a loop over index
/// ranges. The oneTBB one is ararat::TbbExecutor in libararat/src/parallel/parallel_tbb.hpp, a
/// private header (target ararat::parallel) of the adapters, apps and tests; in short:
///
///     struct TbbExecutor {
///         template <class F, class G> void parallel_invoke(F&& f, G&& g) const {
///             tbb::parallel_invoke(f, g); }
///         template <class F> void parallel_for(std::size_t n, F&& f) const {
///             tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n),
///                               [&](const auto& r) { f(r.begin(), r.end()); }); }
///     };
#include <concepts>
#include <cstddef>

namespace ararat::accel {

/// `e.parallel_invoke(f, g)` runs f() and g() and returns when both have returned;
/// `e.parallel_for(n, body)` calls body(begin, end) over disjoint ranges covering [0, n).
/// Callables must not throw (builders never do).
template <class E>
concept Executor = requires(const E& e, void (*f)(), void (*body)(std::size_t, std::size_t)) {
    e.parallel_invoke(f, f);
    e.parallel_for(std::size_t{}, body);
};

/// Runs everything on the calling thread, in order.
struct SerialExecutor {
    template <class F, class G>
    void parallel_invoke(F&& f, G&& g) const {
        f();
        g();
    }
    template <class F>
    void parallel_for(std::size_t n, F&& body) const {
        if (n > 0) body(std::size_t{0}, n);
    }
};
static_assert(Executor<SerialExecutor>);

}  // namespace ararat::accel
